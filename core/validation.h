// Measurements that check the analysis' predictions against the rendered image, as in the
// paper's Figs. 6 and 7 (Soler et al. 2009, Sec. 4.1) plus an occlusion ground truth:
// - image bandwidth: the radial 98th percentile of the energy of a 64x64 Hann-windowed FFT of
//   the reference luminance around each pixel, in cycles per pixel. On a rendered reference the
//   cross-power spectrum of two independent renders is used: the residual Monte Carlo noise is
//   white, so in one image's power spectrum it reads as high-frequency detail everywhere, while
//   Re(X1 conj X2) has the signal's power as its expectation and independent noise averages out;
// - lens variance: the sample variance of the luminance over stratified lens samples through the
//   pixel centre, relative (divided by L^2 + 0.01, the relMSE normalisation), with common random
//   numbers: every lens sample replays the same path random stream, so the path tracer's light
//   sampling is the same across the lens and the variance is the lens' own;
// - partial occlusion: some lens ray's first hit is more than 10% nearer or farther in view depth
//   than the centre ray's (a blocker, or a view past an edge).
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
constexpr double kNegligibleCrossEnergy = 1e-6; // positive cross power, relative to the mean squared luminance
// The positive cross power must exceed the negative part's magnitude by this factor: pure
// independent noise has a symmetric cross power, so its positive and negative sums are equal on
// average (within about 10% over a 64x64 window), and a signal must stand clearly above that.
constexpr double kCrossNoiseFactor = 2.0;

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

// Bandwidth of the signal common to two images with independent noise (two renders of one
// image with different seeds), at interior pixel (x, y), cycles per pixel: both windows as in
// measure_bandwidth, the cross power Re(X1 conj X2) per non-DC bin, its negative bins clamped
// to 0 (noise: the signal's power is >= 0), and the radius below which kBandwidthPercentile of
// the positive cross power lies. 0 when the positive sum is below kNegligibleCrossEnergy times
// the mean squared luminance (Hann^2-weighted, in the bins' units) or not above
// kCrossNoiseFactor times the sum of |negative bins| (the noise's share, as its cross power is
// symmetric). On two identical images it equals measure_bandwidth unless that is between 0 and
// the 1e-6 threshold. Throws std::invalid_argument for a non-interior pixel or unequal sizes.
float measure_cross_bandwidth(const Image& a, const Image& b, int x, int y);
struct CrossBandwidth {
  float bandwidth = 0.0f;   // measure_cross_bandwidth
  double positive = 0.0;    // sum of the positive cross power (both half-spectra), |X|^2 units
  double negative = 0.0;    // sum of |negative cross power|
  double mean_square = 0.0; // Hann^2-weighted squared luminance, mean of the two, in the same units
};
CrossBandwidth measure_cross_bandwidth_detail(const Image& a, const Image& b, int x, int y);

struct BandwidthMap {
  Image bandwidth;   // bandwidth.Y: cycles per pixel where measured; -1 elsewhere
  int stride = 1;    // pixels between measured windows along each axis
  size_t measured = 0;  // pixels measured
};
// measure_bandwidth at every interior pixel (x, y) with (x - 32) and (y - 32) multiples of
// `stride_pixels`. Parallel over rows; `threads` 0 = all cores.
BandwidthMap measure_bandwidth_map(const Image& luminance, int stride_pixels, int threads = 0);
// The same with measure_cross_bandwidth of two images of one size.
BandwidthMap measure_cross_bandwidth_map(const Image& a, const Image& b, int stride_pixels, int threads = 0);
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
// The largest value within `radius` pixels (a square), per pixel: the prediction over the part of
// a measurement window that carries its weight, since the windowed FFT cannot say where in the
// window a frequency lies. The radius used is the standard deviation of the 64-sample Hann
// window's weight, 64 * sqrt(1/12 - 1/(2 pi^2)) = 11.6 pixels, rounded up.
Image window_max(const Image& map, int radius);
constexpr int kBandwidthWindowRadius = 12;

// ---- lens variance (Fig. 7) -------------------------------------------------------------------

// Lens points of the unit square: Owen-scrambled Sobol dimensions 2 and 3 with `seed`, points
// 0..count-1 (any power-of-two prefix is a (0,2)-net: stratified).
std::vector<glm::vec2> lens_points(int count, uint64_t seed);
// The seed of pixel (x, y)'s lens points, distinct from the stratified render's pixel seeds.
uint64_t lens_pixel_seed(uint64_t seed, int x, int y);

struct LensPixel {
  double mean = 0.0;       // mean luminance of the samples
  double variance = 0.0;   // unbiased sample variance of one sample's luminance within a stream,
                           // pooled over the streams (0 if no stream has 2 samples)
  int count = 0;
  int streams = 1;
  bool occluded = false;   // occlusion_truth of the same lens rays
  RayCounts rays;          // the paths' rays
  uint64_t occlusion_rays = 0;  // first-hit rays of the truth test (it stops at the first occluded ray)
};

// How the path random numbers of a pixel's lens samples relate.
enum class LensRandom {
  // Common random numbers: all lens samples of a stream replay one path random stream, so
  // the light-sampling (and bounce) choices are the same for every lens point and the
  // variance across them is the lens variation; what remains of the path tracer's noise is
  // only how its error changes with the shading point.
  common,
  // Each lens sample its own stream (rng_key, index): the variance includes the path
  // tracer's noise, as the paper's measurement over "the rays converging to each pixel".
  independent,
  // Direct light only (the bounces are ignored): trace_direct_light at every lens point, each
  // punctual light exactly and the emitters by kDirectLightSamples stratified samples common to
  // the pixel's lens points. What remains of the noise is only how those samples' error changes
  // with the shading point; with `common`, one light choice per stream decides a stream's whole
  // variance (a pixel lit by a light of small selection probability measured 0 in most streams).
  direct,
};
constexpr int kDirectLightSamples = 16;

// Luminance of one path per lens point, all through film point `film_pixels` (continuous pixel
// coordinates; a pixel centre is x + 0.5). The lens points are split into `streams`
// consecutive blocks of (nearly) equal size; with LensRandom::common block s traces every
// sample with the stream (hash_keys(rng_key, s, ...), index 0), and the variance is pooled over
// the blocks (sum of squared deviations from each block's mean / sum of (block size - 1)),
// which averages the residual of the common stream over independent streams. Consecutive
// power-of-two blocks of lens_points are (0,2)-nets themselves: each is stratified.
// LensRandom::independent keys sample i by (rng_key, i) (the streams only split the pooling).
LensPixel measure_lens_pixel(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                             glm::vec2 film_pixels, std::span<const glm::vec2> lens, uint64_t rng_key,
                             LensRandom random = LensRandom::common, int streams = 1);

// The prediction's units: variance / (L^2 + 0.01), L the pixel's reference luminance.
double relative_lens_variance(double variance, double reference_luminance);

// Partial occlusion by brute force: some lens ray through `film_pixels` sees a blocker (its
// first hit's view depth is more than `depth_tolerance` times the centre ray's nearer than the
// centre ray's, or it hits where the centre ray misses) or sees past the centre ray's point (a
// view depth more than `depth_tolerance` times the centre's farther, or a miss where the centre
// hits). Which mesh is hit is irrelevant: meshes in contact meet at one depth. Pinhole
// cameras: always false. A tilted surface spanning more than 10% in depth within the ray cone
// still counts as occluded.
bool occlusion_truth(const SceneContext& context, const Camera& camera, glm::vec2 film_pixels,
                     std::span<const glm::vec2> lens, float depth_tolerance = 0.1f, RayCounts* rays = nullptr);

struct LensMeasureParams {
  int samples = 256;         // lens samples per pixel (all of them for the occlusion truth)
  int streams = 4;           // independent path streams the samples are split over
  LensRandom random = LensRandom::direct;
  uint64_t seed = 0;         // per-pixel seeds: lens_pixel_seed(seed, x, y)
  int threads = 0;           // 0 = all cores
};

struct LensMaps {
  Image variance;       // variance.Y: relative measured variance, as relative_lens_variance
  Image occluded;       // occluded.Y: 1 = partially occluded, 0 = not
  int samples = 0;      // lens samples per pixel
  int streams = 0;
  RayCounts rays;       // the paths' rays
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
