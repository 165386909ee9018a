// The analysis at interactive speed: the whole analysis (depth map included) at 1280x720 on the
// kitchen, against a one-sample-per-pixel pinhole render of the same scene, in one run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>
#include <cstdio>
#include <string>

#include "core/analysis.h"
#include "core/setup.h"

namespace fdof::bench {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

void bench_analysis(const std::string& scene_path, int grid);

void bench_analysis(const std::string& scene_path) {
  bench_analysis(scene_path, 4);
  bench_analysis(scene_path, 8);
}

void bench_analysis(const std::string& scene_path, int grid) {
  const Scene scene = load_scene(scene_path);
  const auto context = make_scene_context(scene);
  CameraSettings settings;
  settings.width = 1280;
  settings.height = 720;
  const ResolvedCamera cam = resolve_camera(scene, *context, settings);
  AnalysisParams params;
  params.grid = grid;
  AnalysisCache cache;
  const auto t_cold = Clock::now();
  AnalysisMaps maps = analyze(*context, cam.camera, params, cache);
  const double cold = since(t_cold);
  std::vector<double> warm;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    maps = analyze(*context, cam.camera, params, cache);
    warm.push_back(since(t0));
  }
  std::vector<double> pinhole;
  Camera pin = cam.camera;
  pin.aperture_radius = 0.0f;
  RenderParams rp;
  rp.width = 1280;
  rp.height = 720;
  rp.spp = 1;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = Clock::now();
    StratifiedRender r(*context, pin, rp);
    r.add_samples(1);
    pinhole.push_back(since(t0));
  }
  const double px = 1280.0 * 720.0;
  const double maps_bytes = double(analysis_layers(maps).size()) * 4.0;  // float per pixel per layer
  const double cells = std::ceil(1280.0 / params.grid) * std::ceil(720.0 / params.grid);
  // Transient per cell: the visible point (~96 B), occlusion grid (~40 B), spectra outputs (8 B),
  // splat outputs (16 B).
  const double transient = cells * (96.0 + 40.0 + 8.0 + 16.0) / px;
  std::printf("analysis, %s at 1280x720, grid %d, %d spectrum samples, all cores:\n", scene_path.c_str(), params.grid,
              params.spectrum_samples);
  std::printf("  first call (texture pyramids built): %.1f ms; later calls (median of 5): %.1f ms (target 33 ms)\n",
              cold * 1e3, median(warm) * 1e3);
  std::printf("  stages of the last call:");
  for (const StageTime& s : maps.stages) std::printf(" %s %.1f ms", s.name.c_str(), s.seconds * 1e3);
  std::printf("\n  one-sample-per-pixel pinhole render (median of 3): %.1f ms; analysis / render = %.2f (target <= 1)\n",
              median(pinhole) * 1e3, median(warm) / median(pinhole));
  std::printf("  memory: maps %.0f B/pixel (7 float layers), transient grid data about %.1f B/pixel (budget 64)\n", maps_bytes,
              transient);
}

}  // namespace fdof::bench
