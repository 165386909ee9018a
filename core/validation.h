// Measurements that check the analysis' predictions against the rendered image, as in the
// paper's Figs. 6 and 7 (Soler et al. 2009, Sec. 4.1) plus an occlusion ground truth:
// - image bandwidth: the radial 98th percentile of the energy of a 64x64 Hann-windowed FFT of
//   the reference luminance around each pixel, in cycles per pixel;
// - lens variance: the sample variance of the luminance over stratified lens samples through the
//   pixel centre, relative (divided by L^2 + 0.01, the relMSE normalisation);
// - partial occlusion: the same lens rays do not all reach the same surface.
// Plus the statistics that compare each measurement with its prediction.
#pragma once
#include <complex>
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/integrator.h"
#include "core/render.h"

namespace fdof {

// ---- FFT --------------------------------------------------------------------------------------

// In-place radix-2 DFT, X_k = sum_n x_n exp(-2 pi i k n / N) (inverse: +i and divided by N).
// data.size() must be a power of two (std::invalid_argument otherwise).
void fft(std::span<std::complex<double>> data, bool inverse = false);
// 2D DFT of a row-major width x height array (both powers of two): rows, then columns.
void fft2d(std::span<std::complex<double>> data, int width, int height, bool inverse = false);

// ---- image bandwidth (Fig. 6) -----------------------------------------------------------------

constexpr int kBandwidthWindow = 64;            // pixels; FFT bin k is k / 64 cycles per pixel
constexpr double kBandwidthPercentile = 0.98;   // fraction of the non-DC energy below the radius
constexpr double kNegligibleEnergy = 1e-8;      // relative to the mean squared luminance

// Luminance (Rec. 709 weights, core/material.h) of the first three channels.
Image luminance_image(const Image& rgb);

// Pixels at least this far from every border: a window fits in the image. The window of pixel x
// covers [x - 32, x + 32), so interior means 32 <= x <= width - 33 (same for y).
bool bandwidth_interior(const Image& luminance, int x, int y);

// Image-space bandwidth at interior pixel (x, y) of a one-channel image, in cycles per pixel:
// the window's luminance minus its Hann-weighted mean, times the (periodic) Hann window centred
// on the pixel, transformed; the radius sqrt(kx^2 + ky^2) / 64 of the non-DC bins (signed bin
// indices) below which kBandwidthPercentile of the power lies. 0 when the window's non-DC energy
// is below kNegligibleEnergy times its mean squared luminance (both Hann^2-weighted).
// The Hann window spreads a pure tone over its bin and the two neighbours along each axis, a
// third of the energy in the neighbours, so a tone on bin k measures (k + 1) / 64 along an axis.
// Throws std::invalid_argument for a non-interior pixel.
float measure_bandwidth(const Image& luminance, int x, int y);

struct BandwidthMap {
  Image bandwidth;   // bandwidth.Y: cycles per pixel where measured; -1 elsewhere
  int stride = 1;    // pixels between measured windows along each axis
  size_t measured = 0;  // pixels measured
};
// measure_bandwidth at every interior pixel (x, y) with (x - 32) and (y - 32) multiples of
// `stride_pixels`. Parallel over rows; `threads` 0 = all cores.
BandwidthMap measure_bandwidth_map(const Image& luminance, int stride_pixels, int threads = 0);
// The smallest stride that measures at most `max_windows` windows (1 for small images).
int auto_bandwidth_stride(int width, int height, size_t max_windows);

struct BandwidthComparison {
  size_t pixels = 0;            // measured interior pixels compared
  size_t positive = 0;          // of those, measured > 0
  double conservative_fraction = 0.0;  // fraction with predicted >= measured (NaN if pixels == 0)
  double median_ratio = 0.0;    // median of predicted / measured where measured > 0 (NaN if none)
};
// measured: a BandwidthMap's image (-1 = not measured); predicted: cycles per pixel, same size.
BandwidthComparison compare_bandwidth(const Image& measured, const Image& predicted);

// ---- lens variance (Fig. 7) -------------------------------------------------------------------

// Lens points of the unit square: Owen-scrambled Sobol dimensions 2 and 3 with `seed`, points
// 0..count-1 (any power-of-two prefix is a (0,2)-net: stratified).
std::vector<glm::vec2> lens_points(int count, uint64_t seed);
// The seed of pixel (x, y)'s lens points, distinct from the stratified render's pixel seeds.
uint64_t lens_pixel_seed(uint64_t seed, int x, int y);

struct LensPixel {
  double mean = 0.0;       // mean luminance of the samples
  double variance = 0.0;   // unbiased sample variance of one sample's luminance (0 if < 2 samples)
  int count = 0;
  bool occluded = false;   // occlusion_truth of the same lens rays
  RayCounts rays;          // the paths' rays
  uint64_t occlusion_rays = 0;  // first-hit rays of the truth test (it stops at the first other surface)
};

// Luminance of one path per lens point, all through film point `film_pixels` (continuous pixel
// coordinates; a pixel centre is x + 0.5), path random numbers keyed by (rng_key, index) as in
// estimate_radiance. The variance includes the path tracer's own noise (light sampling,
// bounces), as the paper's measurement over "the rays converging to each pixel" does.
LensPixel measure_lens_pixel(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                             glm::vec2 film_pixels, std::span<const glm::vec2> lens, uint64_t rng_key);

// The prediction's units: variance / (L^2 + 0.01), L the pixel's reference luminance.
double relative_lens_variance(double variance, double reference_luminance);

// Partial occlusion by brute force: the first hits of the lens rays through `film_pixels` are
// not all on one surface, i.e. some ray hits another mesh than the ray through the lens centre,
// or misses while it hits (or hits while it misses), or hits at a view depth that differs from
// the centre ray's by more than `depth_tolerance` times it. Pinhole cameras: always false.
// A tilted surface that spans more than 10% in depth within the ray cone counts as occluded.
bool occlusion_truth(const SceneContext& context, const Camera& camera, glm::vec2 film_pixels,
                     std::span<const glm::vec2> lens, float depth_tolerance = 0.1f, RayCounts* rays = nullptr);

// The variance of the path tracer alone at a pixel: `samples` paths through the pixel centre
// and the lens centre (a pinhole camera), keyed by a stream distinct from measure_lens_pixel's.
// measured - noise floor estimates the variance due to the lens alone (the noise at the lens
// centre standing for its mean over the lens). Exactly 0 where only emitters are seen directly.
double noise_floor_variance(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                            glm::vec2 film_pixels, int samples, uint64_t rng_key, RayCounts* rays = nullptr);

struct LensMeasureParams {
  int samples = 256;         // lens samples per pixel
  uint64_t seed = 0;         // per-pixel seeds: lens_pixel_seed(seed, x, y)
  int threads = 0;           // 0 = all cores
  bool noise_floor = false;  // also measure noise_floor_variance (doubles the paths)
};

struct LensMaps {
  Image variance;       // variance.Y: relative measured variance, as relative_lens_variance
  Image occluded;       // occluded.Y: 1 = partially occluded, 0 = not
  Image noise_floor;    // noise_floor.Y: relative noise_floor_variance; empty unless asked for
  int samples = 0;      // lens samples per pixel
  RayCounts rays;       // the paths' rays (noise floor included)
  uint64_t occlusion_rays = 0;
};
// Both measurements at every pixel centre with lens points seeded by lens_pixel_seed.
// reference_luminance: one channel, the camera's size. `progress` gets the fraction of rows done.
LensMaps measure_lens_maps(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                           const Image& reference_luminance, const LensMeasureParams& params,
                           const ProgressFn& progress = {});

// ---- comparisons ------------------------------------------------------------------------------

// Ranks 1..n, ties sharing the mean of the ranks they span.
std::vector<double> average_ranks(std::span<const double> values);
// Spearman's rank correlation: Pearson's correlation of the average ranks. NaN when either side
// is constant (its ranks have no variance) or the sizes differ or are < 2.
double spearman(std::span<const double> a, std::span<const double> b);

struct LensVarianceComparison {
  size_t pixels = 0;
  double spearman = 0.0;
  double conservative_fraction = 0.0;  // fraction with predicted >= measured
};
LensVarianceComparison compare_lens_variance(const Image& measured, const Image& predicted);

struct OcclusionComparison {
  size_t pixels = 0;
  size_t truth = 0;           // truly partially occluded pixels
  size_t predicted = 0;       // pixels with prediction > 0
  size_t true_positive = 0;
  double recall = 1.0;        // true_positive / truth; 1 by convention when truth == 0
  double precision = 1.0;     // true_positive / predicted; 1 by convention when predicted == 0
};
// truth: 1 = occluded; predicted: the analysis' occluder count (> 0 = occluded).
OcclusionComparison compare_occlusion(const Image& truth, const Image& predicted);

}  // namespace fdof
