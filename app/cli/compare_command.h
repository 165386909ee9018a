// `fdof compare`: every method run progressively within the same time budget, all through the
// shared radiance estimator, measured against one reference at every pass; written as a CSV, two
// gnuplot plots (scripts/plot_errors.sh), crops where the methods differ most and a summary.
// See docs/compare.md.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/integrator.h"
#include "core/render.h"
#include "core/render_output.h"

namespace fdof::cli {

struct CompareOptions;

// The columns of errors.csv and of `fdof render --report`.
inline constexpr const char* kErrorCsvHeader = "method,seconds,primary_rays,relmse,rmse,psnr,ssim";

struct ImageErrors {
  double relmse = 0.0;  // mean over pixels and channels of (x - y)^2 / (y^2 + 0.01)
  double rmse = 0.0;
  double psnr = 0.0;    // dB, peak 1, clamped values
  double ssim = 0.0;    // fdof::ssim: clamped, sRGB-encoded, per channel, averaged
};
// `rgb` and `reference`: linear RGB images of the same size.
ImageErrors measure_errors(const Image& rgb, const Image& reference);
// One CSV row (with its newline) in kErrorCsvHeader's columns.
std::string error_csv_row(const std::string& method, double seconds, uint64_t primary_rays, const ImageErrors& errors);

struct Checkpoint {
  double seconds = 0.0;  // the method's own render time since it started
  uint64_t primary_rays = 0;
  ImageErrors errors;
};
struct MethodCurve {
  std::string method;
  std::vector<Checkpoint> checkpoints;  // in the order they were taken, seconds increasing
};

// The relMSE of the last checkpoint taken at or before `seconds`: what stopping the render
// then would have shown. NaN before the first checkpoint.
double relmse_at_time(const MethodCurve& curve, double seconds);
// The time of the first checkpoint whose relMSE is at most `relmse`; NaN if none is.
double time_to_relmse(const MethodCurve& curve, double relmse);

// Square windows of `size` pixels where the images' relMSE against the reference spreads most
// (largest minus smallest over the images), best first, not overlapping one another.
struct CropRegion {
  int x = 0, y = 0, size = 0;
  double spread = 0.0;
};
std::vector<CropRegion> regions_of_disagreement(const Image& reference, const std::vector<const Image*>& images, int size,
                                                int count);

// One method run progressively within options.time_budget seconds of its own render time,
// with a checkpoint after every pass; `final` is the last pass's image, `layers` its extra EXR
// layers. Passes: stratified and blur 1, 1, 2, 4, ... samples per pixel (the last one cut to
// what the budget holds); adaptive-lens and fourier their schedules of halving E. Each stops
// after the last pass predicted to fit (the first always runs).
struct MethodRun {
  MethodCurve curve;
  RenderResult final;
  std::vector<ExtraLayer> layers;
};
MethodRun run_method_within_budget(const std::string& method, const CompareOptions& options, const SceneContext& context,
                                   const Camera& camera, const Image& reference);

// scripts/plot_errors.sh: $FDOF_PLOT_SCRIPT, else scripts/ beside or above the executable's
// folder, else ./scripts; empty if none exists.
std::string find_plot_script();

// `fdof compare SCENE [flags] -o DIR`; the process exit code.
int run_compare(const std::vector<std::string>& args);

}  // namespace fdof::cli
