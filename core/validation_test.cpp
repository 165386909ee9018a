// The validation measurements against direct computation and analytic answers: the FFT against
// a direct DFT, the windowed-FFT bandwidth of pure tones, the cross-spectrum bandwidth of noisy
// copies against the clean image's, rank correlation on hand-worked examples, the brute-force
// occlusion and lens variance at a half-plane's defocused edge, and common random numbers
// against independent streams on a uniformly lit plane.
#include "core/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/sampling.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

using testing::make_emitter;
using testing::make_facing_rect;
using testing::make_origin_camera;

constexpr double kPi = 3.14159265358979323846;

std::vector<std::complex<double>> direct_dft(const std::vector<std::complex<double>>& x, bool inverse) {
  const size_t n = x.size();
  std::vector<std::complex<double>> out(n);
  const double sign = inverse ? 1.0 : -1.0;
  for (size_t k = 0; k < n; ++k) {
    std::complex<double> s = 0.0;
    for (size_t j = 0; j < n; ++j) s += x[j] * std::polar(1.0, sign * 2.0 * kPi * double((k * j) % n) / double(n));
    out[k] = inverse ? s / double(n) : s;
  }
  return out;
}

std::vector<std::complex<double>> random_complex(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::complex<double>> v(n);
  for (auto& c : v) c = {u(rng), u(rng)};
  return v;
}

TEST(Validation, FftMatchesTheDirectDft) {
  for (size_t n : {1u, 2u, 4u, 8u, 64u, 256u}) {
    const auto x = random_complex(n, uint32_t(n));
    for (bool inverse : {false, true}) {
      auto y = x;
      fft(y, inverse);
      const auto ref = direct_dft(x, inverse);
      double err = 0.0;
      for (size_t k = 0; k < n; ++k) err = std::max(err, std::abs(y[k] - ref[k]));
      EXPECT_LT(err, 1e-11 * double(n)) << "n = " << n << (inverse ? " inverse" : "");
    }
  }
  std::vector<std::complex<double>> bad(12);
  EXPECT_THROW(fft(bad), std::invalid_argument);
}

TEST(Validation, Fft2dMatchesTheDirect2dDftAndInverts) {
  const int w = 16, h = 8;
  const auto x = random_complex(size_t(w * h), 7);
  auto y = x;
  fft2d(y, w, h);
  double err = 0.0;
  for (int ky = 0; ky < h; ++ky)
    for (int kx = 0; kx < w; ++kx) {
      std::complex<double> s = 0.0;
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
          s += x[size_t(j * w + i)] * std::polar(1.0, -2.0 * kPi * (double(kx * i) / w + double(ky * j) / h));
      err = std::max(err, std::abs(y[size_t(ky * w + kx)] - s));
    }
  EXPECT_LT(err, 1e-10);
  fft2d(y, w, h, true);
  double back = 0.0;
  for (size_t i = 0; i < x.size(); ++i) back = std::max(back, std::abs(y[i] - x[i]));
  EXPECT_LT(back, 1e-12);
}

// An image of f(x, y) at pixel centres.
template <class F>
Image make_image(int w, int h, F&& f) {
  Image img(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at(x, y, 0) = float(f(x + 0.5, y + 0.5));
  return img;
}

// The periodic Hann window's transform has three non-zero bins, amplitudes (1/4, 1/2, 1/4), so a
// tone on bin (k, 0) spreads its power over bins (k + {-1, 0, 1}, {-1, 0, 1}) with weights
// (1/6, 2/3, 1/6) along each axis. Only the two corner bins (k + 1, +-1), 1/18 of the power,
// lie beyond bin (k + 1, 0), so the 98% radius is |(k + 1, 1)| / 64 exactly: 1.06 bins above
// the tone. Along a diagonal (k, k) it is |(k + 1, k + 1)| / 64, one bin along each axis.
double tone_on_bin_measure(double kx, double ky) { return std::hypot(kx + 1.0, ky + 1.0) / kBandwidthWindow; }

TEST(Validation, BandwidthOfAPureToneIsItsFrequencyWithinOneBinPerAxis) {
  const double bin = 1.0 / kBandwidthWindow;
  for (double f : {0.125, 0.25}) {
    const double k = f * kBandwidthWindow;
    const Image hor = make_image(96, 96, [&](double x, double) { return 0.5 + 0.4 * std::cos(2.0 * kPi * f * x + 0.3); });
    const Image ver = make_image(96, 96, [&](double, double y) { return 0.5 + 0.4 * std::cos(2.0 * kPi * f * y + 1.1); });
    const float mh = measure_bandwidth(hor, 48, 48), mv = measure_bandwidth(ver, 40, 50);
    std::printf("tone %.4f cycles/pixel: horizontal %.4f, vertical %.4f (+%.3f bins)\n", f, mh, mv, (mh - f) / bin);
    EXPECT_NEAR(mh, tone_on_bin_measure(k, 0.0), 1e-6);
    EXPECT_NEAR(mv, tone_on_bin_measure(k, 0.0), 1e-6);
    // Diagonal on the bin (k, k), frequency k sqrt(2) / 64.
    const Image diag = make_image(96, 96, [&](double x, double y) { return 0.5 + 0.4 * std::cos(2.0 * kPi * f * (x + y)); });
    const float md = measure_bandwidth(diag, 48, 48);
    const double fd = std::sqrt(2.0) * f;
    std::printf("diagonal tone (%g, %g) bins, %.4f cycles/pixel: %.4f (+%.3f bins)\n", k, k, fd, md, (md - fd) / bin);
    EXPECT_NEAR(md, tone_on_bin_measure(k, k), 1e-6);
    // Diagonal of magnitude f, between the bins: leakage no longer follows the bins exactly,
    // but the measurement still lies within one bin along each axis above the tone.
    const double c = f / std::sqrt(2.0);
    const Image diag2 = make_image(96, 96, [&](double x, double y) { return 0.5 + 0.4 * std::cos(2.0 * kPi * c * (x + y)); });
    const float md2 = measure_bandwidth(diag2, 48, 48);
    std::printf("diagonal tone of magnitude %.4f cycles/pixel (off the bins): %.4f (+%.3f bins)\n", f, md2, (md2 - f) / bin);
    EXPECT_GE(md2, f);
    EXPECT_LE(md2, f + std::sqrt(2.0) * bin);
    // A tone half a bin off the grid (k + 1/2 along x): also at most one bin per axis above.
    const double fo = f + 0.5 * bin;
    const Image off = make_image(96, 96, [&](double x, double) { return 0.5 + 0.4 * std::cos(2.0 * kPi * fo * x); });
    const float mo = measure_bandwidth(off, 48, 48);
    std::printf("tone %.4f cycles/pixel (half a bin off): %.4f (+%.3f bins)\n", fo, mo, (mo - fo) / bin);
    EXPECT_GE(mo, fo);
    EXPECT_LE(mo, fo + std::sqrt(2.0) * bin);
  }
}

TEST(Validation, BandwidthOfAConstantOrBlackImageIsZero) {
  const Image grey = make_image(80, 70, [](double, double) { return 0.7; });
  const Image black = make_image(80, 70, [](double, double) { return 0.0; });
  EXPECT_EQ(measure_bandwidth(grey, 40, 35), 0.0f);
  EXPECT_EQ(measure_bandwidth(black, 32, 37), 0.0f);
  // A ripple of relative amplitude 1e-5 (energy 5e-11 of the mean square): negligible. One of
  // 1e-3 is not.
  const Image faint = make_image(80, 70, [](double x, double) { return 1.0 + 1e-5 * std::cos(2.0 * kPi * x / 8); });
  const Image visible = make_image(80, 70, [](double x, double) { return 1.0 + 1e-3 * std::cos(2.0 * kPi * x / 8); });
  EXPECT_EQ(measure_bandwidth(faint, 40, 35), 0.0f);
  EXPECT_NEAR(measure_bandwidth(visible, 40, 35), tone_on_bin_measure(8, 0), 1e-6);
}

TEST(Validation, BandwidthEqualsThePercentileOfTheFull2dSpectrum) {
  // Brute force: the full 64x64 spectrum from fft2d, every non-DC bin sorted by radius.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Image img(70, 66, 1);
  for (float& v : img.pixels) v = float(u(rng));
  // Some structure too, so that the energy is not spread evenly.
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.at(x, y, 0) += 3.0f * float(std::cos(0.3 * x + 0.1 * y));
  for (auto [cx, cy] : {std::pair{32, 32}, std::pair{37, 33}, std::pair{35, 33}}) {
    const int n = kBandwidthWindow;
    std::vector<double> w(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) w[size_t(i)] = 0.5 * (1.0 - std::cos(2.0 * kPi * i / n));
    double sw = 0.0, swl = 0.0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        sw += w[size_t(i)] * w[size_t(j)];
        swl += w[size_t(i)] * w[size_t(j)] * img.at(cx - 32 + i, cy - 32 + j, 0);
      }
    std::vector<std::complex<double>> d(size_t(n * n));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        d[size_t(j * n + i)] = w[size_t(i)] * w[size_t(j)] * (img.at(cx - 32 + i, cy - 32 + j, 0) - swl / sw);
    fft2d(d, n, n);
    std::vector<std::pair<double, double>> bins;  // (radius, power)
    double total = 0.0;
    for (int ky = 0; ky < n; ++ky)
      for (int kx = 0; kx < n; ++kx) {
        if (kx == 0 && ky == 0) continue;
        const int sx = kx >= n / 2 ? kx - n : kx, sy = ky >= n / 2 ? ky - n : ky;
        bins.push_back({std::sqrt(double(sx * sx + sy * sy)) / n, std::norm(d[size_t(ky * n + kx)])});
        total += bins.back().second;
      }
    std::sort(bins.begin(), bins.end());
    double cum = 0.0, expected = 0.0;
    for (const auto& [r, p] : bins) {
      cum += p;
      if (cum >= 0.98 * total) {
        expected = r;
        break;
      }
    }
    EXPECT_NEAR(measure_bandwidth(img, cx, cy), expected, 1e-6) << cx << "," << cy;
  }
}

// Gaussian white noise of standard deviation sigma added to a copy of `img`.
Image add_noise(const Image& img, double sigma, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  Image out = img;
  for (float& v : out.pixels) v = float(v + g(rng));
  return out;
}

TEST(Validation, CrossBandwidthOfTwoNoisyCopiesOfAToneIsTheCleanTones) {
  for (double f : {0.125, 0.25}) {
    const double k = f * kBandwidthWindow;
    const Image clean = make_image(96, 96, [&](double x, double) { return 0.5 + 0.4 * std::cos(2.0 * kPi * f * x + 0.3); });
    // sigma 0.05: the noise holds 3% of one noisy copy's windowed energy, enough to push its
    // single-image 98% radius far into the noise (above the tone).
    const Image a = add_noise(clean, 0.05, 11), b = add_noise(clean, 0.05, 12);
    for (auto [x, y] : {std::pair{48, 48}, std::pair{40, 56}, std::pair{60, 33}}) {
      const float clean_bw = measure_bandwidth(clean, x, y);
      const float single = measure_bandwidth(a, x, y);
      const float cross = measure_cross_bandwidth(a, b, x, y);
      std::printf("tone %.3f at (%d, %d): clean %.4f, one noisy copy %.4f, cross of two %.4f\n", f, x, y, clean_bw,
                  single, cross);
      EXPECT_NEAR(clean_bw, tone_on_bin_measure(k, 0.0), 1e-6);
      EXPECT_NEAR(cross, clean_bw, 1e-6) << x << "," << y;
      EXPECT_GT(single, clean_bw + 0.05);  // the failure the cross spectrum removes
    }
  }
}

TEST(Validation, CrossBandwidthOfIndependentNoiseIsZero) {
  // A flat grey image plus independent noise in each copy: no common signal at all. Its cross
  // power is symmetric, positive and negative sums equal within the fluctuation of ~2000 bins.
  const Image grey = make_image(128, 128, [](double, double) { return 0.5; });
  for (double sigma : {0.01, 0.1}) {
    const Image a = add_noise(grey, sigma, 21), b = add_noise(grey, sigma, 22);
    int windows = 0;
    for (int y = 32; y <= 95; y += 9)
      for (int x = 32; x <= 95; x += 9) {
        const CrossBandwidth c = measure_cross_bandwidth_detail(a, b, x, y);
        EXPECT_EQ(c.bandwidth, 0.0f) << x << "," << y;
        EXPECT_NEAR(c.positive / c.negative, 1.0, 0.5) << x << "," << y;
        EXPECT_EQ(measure_cross_bandwidth(a, b, x, y), 0.0f);
        EXPECT_GT(measure_bandwidth(a, x, y), 0.5f);  // a single noisy image reads as white detail
        ++windows;
      }
    EXPECT_EQ(windows, 64);
  }
  // The same noise in both images is common signal: white, so the 98% radius is high.
  const Image a = add_noise(grey, 0.1, 23);
  EXPECT_GT(measure_cross_bandwidth(a, a, 64, 64), 0.5f);
}

TEST(Validation, CrossBandwidthOfAnImageWithItselfIsItsBandwidth) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Image img(70, 66, 1);
  for (float& v : img.pixels) v = float(u(rng));
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.at(x, y, 0) += 3.0f * float(std::cos(0.3 * x + 0.1 * y));
  for (auto [cx, cy] : {std::pair{32, 32}, std::pair{37, 33}, std::pair{35, 33}}) {
    const CrossBandwidth c = measure_cross_bandwidth_detail(img, img, cx, cy);
    EXPECT_NEAR(c.bandwidth, measure_bandwidth(img, cx, cy), 1e-6);
    EXPECT_EQ(c.negative, 0.0);
  }
  const Image grey = make_image(80, 70, [](double, double) { return 0.7; });
  EXPECT_EQ(measure_cross_bandwidth(grey, grey, 40, 35), 0.0f);
  EXPECT_THROW(measure_cross_bandwidth(grey, grey, 31, 35), std::invalid_argument);
  EXPECT_THROW(measure_cross_bandwidth(grey, Image(80, 71, 1), 40, 35), std::invalid_argument);
  // The map: every strided interior pixel, the tone's value.
  const Image tone = make_image(70, 67, [](double x, double) { return std::cos(2.0 * kPi * x / 8); });
  const BandwidthMap m = measure_cross_bandwidth_map(tone, add_noise(tone, 0.02, 3), 2, 1);
  EXPECT_EQ(m.measured, 6u);
  for (int y = 32; y <= 34; y += 2)
    for (int x = 32; x <= 37; x += 2) EXPECT_NEAR(m.bandwidth.at(x, y, 0), tone_on_bin_measure(8, 0), 1e-6);
  EXPECT_EQ(m.bandwidth.at(33, 32, 0), -1.0f);
}

TEST(Validation, BandwidthMapMeasuresOnlyInteriorPixelsOnTheStride) {
  EXPECT_THROW(measure_bandwidth(Image(96, 96, 1), 31, 40), std::invalid_argument);
  EXPECT_THROW(measure_bandwidth(Image(96, 96, 1), 40, 64), std::invalid_argument);
  EXPECT_NO_THROW(measure_bandwidth(Image(96, 96, 1), 63, 32));
  const Image tone = make_image(70, 67, [](double x, double) { return std::cos(2.0 * kPi * x / 8); });
  const BandwidthMap m = measure_bandwidth_map(tone, 2, 1);
  // x in 32..37, y in 32..34: strided x 32, 34, 36; y 32, 34.
  EXPECT_EQ(m.measured, 6u);
  size_t seen = 0;
  for (int y = 0; y < tone.height; ++y)
    for (int x = 0; x < tone.width; ++x) {
      const float v = m.bandwidth.at(x, y, 0);
      const bool expect = x >= 32 && x <= 37 && y >= 32 && y <= 34 && x % 2 == 0 && y % 2 == 0;
      if (expect) {
        ++seen;
        EXPECT_NEAR(v, tone_on_bin_measure(8, 0), 1e-6);
      } else {
        EXPECT_EQ(v, -1.0f) << x << "," << y;
      }
    }
  EXPECT_EQ(seen, 6u);
  EXPECT_EQ(auto_bandwidth_stride(640, 480, 262144), 1);  // 576 x 416 = 239616 windows
  EXPECT_EQ(auto_bandwidth_stride(640, 480, 65536), 2);   // 288 x 208 = 59904
  EXPECT_EQ(auto_bandwidth_stride(640, 480, 59903), 3);
  EXPECT_EQ(auto_bandwidth_stride(65, 65, 1), 1);          // one interior pixel
  EXPECT_EQ(auto_bandwidth_stride(32, 32, 10), 1);        // nothing interior
}

TEST(Validation, BandwidthComparisonCountsOnlyMeasuredPixels) {
  Image measured(3, 2, 1, -1.0f), predicted(3, 2, 1, 0.0f);
  measured.at(0, 0, 0) = 0.1f, predicted.at(0, 0, 0) = 0.2f;   // ratio 2, conservative
  measured.at(1, 0, 0) = 0.2f, predicted.at(1, 0, 0) = 0.1f;   // ratio 0.5
  measured.at(2, 0, 0) = 0.0f, predicted.at(2, 0, 0) = 0.0f;   // conservative, no ratio
  measured.at(0, 1, 0) = 0.4f, predicted.at(0, 1, 0) = 0.4f;   // ratio 1, conservative
  predicted.at(1, 1, 0) = 5.0f;                                // not measured
  const BandwidthComparison c = compare_bandwidth(measured, predicted);
  EXPECT_EQ(c.pixels, 4u);
  EXPECT_EQ(c.positive, 3u);
  EXPECT_DOUBLE_EQ(c.conservative_fraction, 0.75);
  EXPECT_NEAR(c.median_ratio, 1.0, 1e-6);
  measured.at(2, 1, 0) = 0.1f, predicted.at(2, 1, 0) = 0.4f;   // ratio 4: median of 0.5 1 2 4 = 1.5
  EXPECT_NEAR(compare_bandwidth(measured, predicted).median_ratio, 1.5, 1e-6);
}

TEST(Validation, SpearmanOfMonotoneReversedAndTiedData) {
  std::vector<double> a = {0.3, -2.0, 5.0, 1.0, 1.5, 100.0, 7.0};
  std::vector<double> mono, rev;
  for (double v : a) mono.push_back(std::exp(v / 10.0) * 3.0 + 1.0);
  for (double v : a) rev.push_back(-v * v * v);
  EXPECT_DOUBLE_EQ(spearman(a, mono), 1.0);
  EXPECT_DOUBLE_EQ(spearman(a, rev), -1.0);
  const std::vector<double> t = {10, 20, 20, 30}, u = {1, 2, 3, 4};
  const std::vector<double> ranks = average_ranks(t);
  EXPECT_EQ(ranks, (std::vector<double>{1.0, 2.5, 2.5, 4.0}));
  // Ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4): 4.5 / sqrt(4.5 * 5) = sqrt(0.9).
  EXPECT_NEAR(spearman(t, u), std::sqrt(0.9), 1e-12);
  // Three-way tie and a reversal: ranks (2, 2, 2, 4) vs (4, 3, 2, 1): cov -3, var 3 and 5.
  const std::vector<double> v = {0, 0, 0, 1}, r = {4, 3, 2, 1};
  EXPECT_EQ(average_ranks(v), (std::vector<double>{2.0, 2.0, 2.0, 4.0}));
  EXPECT_NEAR(spearman(v, r), -3.0 / std::sqrt(3.0 * 5.0), 1e-12);
  EXPECT_TRUE(std::isnan(spearman(std::vector<double>{1, 1, 1}, std::vector<double>{1, 2, 3})));
}

// An emissive half-plane x < 0 at 2 m (radiance 1) in front of a background at 6 m (radiance
// 0.25), focus on the background, 240 pixels per radian (as in the renderer's edge test). The
// ray of lens point l toward the focal point F crosses z = -2 at x = F_x / 3 + 2 l_x / 3: it
// is blocked when l_x < -F_x / 2. The edge's circle of confusion is A * 4 / 12 * 240 = 4.8
// pixels, so exactly the pixels whose centre is within 2.4 pixels of the image centre column
// (x = 48) see both surfaces: pixels 46 to 49 (centres 2.5 pixels away are outside).
struct HalfPlane {
  static constexpr float aperture = 0.06f, z_front = 2.0f, z_back = 6.0f;
  static constexpr int w = 96, h = 8;
  Scene scene;
  std::unique_ptr<SceneContext> context;
  Camera camera;
  explicit HalfPlane(float aperture_m = aperture) {
    scene.materials.push_back(make_emitter(glm::vec3(1.0f)));
    scene.materials.push_back(make_emitter(glm::vec3(0.25f)));
    scene.meshes.push_back(make_facing_rect(-50.0f, 0.0f, -50.0f, 50.0f, z_front, 0));
    scene.meshes.push_back(make_facing_rect(-100.0f, 100.0f, -100.0f, 100.0f, z_back, 1));
    finalize_scene(scene);
    context = make_scene_context(scene);
    const float tan_half_y = 0.5f * float(h) / 240.0f;
    camera = make_camera(make_origin_camera(2.0f * std::atan(tan_half_y)), w, h, LensSettings{z_back, aperture_m, 0, 0.0f});
  }
  // F_x of the focal point of film x, and the fraction of the lens disk blocked.
  double blocked_fraction(double film_x) const {
    const double tan_x = double(camera.tan_half_x);
    const double fx = (2.0 * film_x / w - 1.0) * tan_x * z_back;
    const double R = 0.5 * aperture, c = -fx / 2.0;
    if (c <= -R) return 0.0;
    if (c >= R) return 1.0;
    return 1.0 - (R * R * std::acos(c / R) - c * std::sqrt(R * R - c * c)) / (kPi * R * R);
  }
};

TEST(Validation, OcclusionTruthIsTheBandWithinTheEdgesCircleOfConfusion) {
  const HalfPlane hp;
  const float coc = coc_diameter_pixels(hp.camera, HalfPlane::z_front);
  ASSERT_NEAR(coc, 4.8f, 1e-3f);
  int marked = 0;
  for (int y = 0; y < HalfPlane::h; ++y)
    for (int x = 0; x < HalfPlane::w; ++x) {
      const std::vector<glm::vec2> lens = lens_points(64, lens_pixel_seed(1, x, y));
      const bool truth = occlusion_truth(*hp.context, hp.camera, glm::vec2(x + 0.5f, y + 0.5f), lens);
      const bool analytic = std::abs(x + 0.5 - 0.5 * HalfPlane::w) < 0.5 * coc;
      EXPECT_EQ(truth, analytic) << "pixel " << x << "," << y;
      marked += truth;
    }
  EXPECT_EQ(marked, 4 * HalfPlane::h);
  // A pinhole sees one surface per pixel.
  const HalfPlane pinhole(0.0f);
  const std::vector<glm::vec2> lens = lens_points(64, 5);
  for (int x = 40; x < 56; ++x) EXPECT_FALSE(occlusion_truth(*pinhole.context, pinhole.camera, glm::vec2(x + 0.5f, 4.5f), lens));
}

TEST(Validation, LensVarianceAtTheEdgeIsTheTwoLevelVarianceOfTheBlockedFraction) {
  // Radiance 1 on a blocked fraction p of the lens and 0.25 elsewhere: variance p (1 - p) 0.75^2.
  const HalfPlane hp;
  const TraceSettings direct{0};
  for (int x : {44, 46, 47, 48, 49, 52}) {
    const uint64_t seed = lens_pixel_seed(9, x, 3);
    const std::vector<glm::vec2> lens = lens_points(256, seed);
    const LensPixel p =
        measure_lens_pixel(*hp.context, hp.camera, direct, glm::vec2(x + 0.5f, 3.5f), lens, seed, LensRandom::common, 1);
    const double b = hp.blocked_fraction(x + 0.5);
    const double var = b * (1.0 - b) * 0.75 * 0.75;
    const double mean = b * 1.0 + (1.0 - b) * 0.25;
    std::printf("pixel %d: blocked %.3f, variance %.5f (analytic %.5f), mean %.4f (analytic %.4f)\n", x, b, p.variance,
                var, p.mean, mean);
    EXPECT_EQ(p.count, 256);
    // 256 stratified points estimate the blocked fraction of a disk cut by a line to about 0.01.
    EXPECT_NEAR(p.mean, mean, 0.01);
    EXPECT_NEAR(p.variance, var, 0.005);
    // Two-level data: the unbiased sample variance is n / (n - 1) q (1 - q) 0.75^2 exactly, q the
    // fraction of the samples that were blocked.
    const double q = (p.mean - 0.25) / 0.75;
    EXPECT_NEAR(p.variance, 256.0 / 255.0 * q * (1.0 - q) * 0.5625, 1e-6);
    EXPECT_EQ(p.occluded, b > 0.0 && b < 1.0);
    // Split over 4 streams of 64 (each block a stratified net): the pooled variance still
    // estimates p (1 - p) 0.75^2, a little less precisely.
    const LensPixel p4 =
        measure_lens_pixel(*hp.context, hp.camera, direct, glm::vec2(x + 0.5f, 3.5f), lens, seed, LensRandom::common, 4);
    EXPECT_EQ(p4.streams, 4);
    EXPECT_DOUBLE_EQ(p4.mean, p.mean);  // emitters: the random numbers change nothing
    EXPECT_NEAR(p4.variance, var, 0.01);
  }
  EXPECT_DOUBLE_EQ(relative_lens_variance(0.5, 1.0), 0.5 / 1.01);
  EXPECT_DOUBLE_EQ(relative_lens_variance(0.5, 0.0), 50.0);
}

TEST(Validation, LensMapsAgreeWithThePerPixelMeasurement) {
  const HalfPlane hp;
  const Image ref(HalfPlane::w, HalfPlane::h, 1, 0.5f);
  LensMeasureParams params;
  params.samples = 32;
  params.seed = 4;
  params.threads = 2;
  params.streams = 4;
  const LensMaps maps = measure_lens_maps(*hp.context, hp.camera, TraceSettings{0}, ref, params);
  EXPECT_EQ(maps.samples, 32);
  for (int y = 0; y < HalfPlane::h; ++y)
    for (int x = 0; x < HalfPlane::w; ++x) {
      const bool band = std::abs(x + 0.5 - 48.0) < 2.4;
      EXPECT_EQ(maps.occluded.at(x, y, 0), band ? 1.0f : 0.0f) << x << "," << y;
      if (!band) {
        EXPECT_LT(maps.variance.at(x, y, 0), 1e-6f) << x << "," << y;
      }
    }
  const uint64_t seed = lens_pixel_seed(4, 47, 2);
  const LensPixel p = measure_lens_pixel(*hp.context, hp.camera, TraceSettings{0}, glm::vec2(47.5f, 2.5f),
                                         lens_points(32, seed), seed, LensRandom::common, 4);
  EXPECT_FLOAT_EQ(maps.variance.at(47, 2, 0), float(p.variance / (0.25 + 0.01)));
  EXPECT_GT(maps.variance.at(47, 2, 0), 0.1f);
  // One camera ray per path; the truth test traces the centre ray and at most 32 lens rays, all
  // 33 where nothing is occluded (92 of the 96 columns).
  EXPECT_EQ(maps.streams, 4);
  EXPECT_EQ(maps.rays.camera, uint64_t(HalfPlane::w * HalfPlane::h) * 32);
  EXPECT_GE(maps.occlusion_rays, uint64_t(92 * HalfPlane::h) * 33);
  EXPECT_LE(maps.occlusion_rays, uint64_t(HalfPlane::w * HalfPlane::h) * 33);
}

// An infinite Lambertian plane at 3 m under the uniform default environment: its radiance is
// the same from every lens point, so the lens variation is exactly 0; all the variance across
// independent streams is the light-sampling noise.
struct UniformPlane {
  Scene scene;
  std::unique_ptr<SceneContext> context;
  UniformPlane() {
    Material m;
    m.base_color = glm::vec3(0.5f);
    m.model = MaterialModel::specular_glossy;
    scene.materials.push_back(m);
    scene.meshes.push_back(make_facing_rect(-1e4f, 1e4f, -1e4f, 1e4f, 3.0f, 0));
    finalize_scene(scene);
    context = make_scene_context(scene);
  }
};

TEST(Validation, CommonRandomNumbersRemoveThePathTracersNoiseFromTheLensVariance) {
  const UniformPlane plane;
  ASSERT_TRUE(plane.scene.default_environment);
  // In focus (focus 3 m): every lens ray reaches the same point, and with one path stream all
  // of them trace the same path. Defocused (focus 1 m): the points differ but the Lambertian
  // plane's every light-sampling choice gives the same radiance for the same random numbers.
  for (float focus : {3.0f, 1.0f}) {
    const Camera camera = make_camera(make_origin_camera(0.5f), 16, 12, LensSettings{focus, 0.05f, 0, 0.0f});
    double common = 0.0, independent = 0.0, common_mean = 0.0;
    for (int x = 4; x < 12; ++x)
      for (int y : {5, 6}) {
        const uint64_t seed = lens_pixel_seed(2, x, y);
        const glm::vec2 film(x + 0.5f, y + 0.5f);
        const std::vector<glm::vec2> lens = lens_points(256, seed);
        const LensPixel c = measure_lens_pixel(*plane.context, camera, TraceSettings{0}, film, lens, seed, LensRandom::common, 4);
        const LensPixel i =
            measure_lens_pixel(*plane.context, camera, TraceSettings{0}, film, lens, seed, LensRandom::independent, 4);
        EXPECT_FALSE(c.occluded);
        // The mean radiance of a Lambertian albedo-0.5 plane under a unit environment is 0.5
        // (one path's standard deviation 0.125: 256 independent paths give it to 0.008).
        EXPECT_NEAR(i.mean, 0.5, 0.03);
        common_mean += c.mean;
        common += c.variance;
        independent += i.variance;
      }
    std::printf("uniform plane, focus %.0f m: lens variance with common numbers %.3g, independent streams %.3g\n", focus,
                common / 16, independent / 16);
    // With common numbers a pixel's mean is that of 4 independent paths: over 16 pixels, 64.
    EXPECT_NEAR(common_mean / 16, 0.5, 0.06);
    EXPECT_GT(independent / 16, 1e-3);  // the light-sampling noise
    EXPECT_LT(common / 16, 1e-9);
  }
}

// LensRandom::direct measures the radiance over the lens itself. On the uniform plane it is the
// same from every lens point (variance exactly 0, in focus or not); across a step in albedo under
// a point light, through a film point on the step, half the lens sees each side: the variance is
// f (1 - f) (L2 - L1)^2 with f = 1/2, L = albedo / pi (the irradiance is 1 at the centre, and
// within 0.2% of it over the 0.1 m the blur covers).
TEST(Validation, DirectLightLensVarianceIsTheRadiancesOwn) {
  const UniformPlane plane;
  for (float focus : {3.0f, 1.0f}) {
    const Camera camera = make_camera(make_origin_camera(0.5f), 16, 12, LensSettings{focus, 0.05f, 0, 0.0f});
    const uint64_t seed = lens_pixel_seed(4, 8, 6);
    const LensPixel p = measure_lens_pixel(*plane.context, camera, TraceSettings{0}, glm::vec2(8.5f, 6.5f),
                                           lens_points(256, seed), seed, LensRandom::direct);
    EXPECT_NEAR(p.mean, 0.5, 0.05);  // 16 stratified samples of the environment
    EXPECT_LT(p.variance, 1e-12);
  }
  Scene step;
  for (float albedo : {0.2f, 0.8f}) {
    Material m;
    m.model = MaterialModel::specular_glossy;
    m.base_color = glm::vec3(albedo);
    m.specular_color = glm::vec3(0.0f);
    step.materials.push_back(m);
  }
  step.meshes.push_back(make_facing_rect(-5.0f, 0.0f, -5.0f, 5.0f, 3.0f, 0));
  step.meshes.push_back(make_facing_rect(0.0f, 5.0f, -5.0f, 5.0f, 3.0f, 1));
  PunctualLight light;
  light.intensity = 9.0f;
  step.lights.push_back(light);
  finalize_scene(step);
  const auto context = make_scene_context(step);
  // Focus 1 m: the lens rays through the image centre cover a disk of 0.05 * (3 - 1) / 1 = 0.1 m on the plane.
  const Camera camera = make_camera(make_origin_camera(0.5f), 16, 12, LensSettings{1.0f, 0.05f, 0, 0.0f});
  const uint64_t seed = lens_pixel_seed(4, 8, 6);
  const LensPixel p = measure_lens_pixel(*context, camera, TraceSettings{0}, glm::vec2(8.0f, 6.0f), lens_points(256, seed),
                                         seed, LensRandom::direct);
  const double dl = 0.6 / 3.14159265358979;
  EXPECT_NEAR(p.variance, 0.25 * dl * dl * 256.0 / 255.0, 0.05 * 0.25 * dl * dl);
  EXPECT_NEAR(p.mean, 0.5 / 3.14159265358979, 0.01);
  EXPECT_EQ(p.rays.shadow, 256u);  // one shadow ray per lens point: the point light, exactly
}

TEST(Validation, LensVarianceAndOcclusionComparisons) {
  Image m(2, 2, 1), p(2, 2, 1);
  m.pixels = {0.0f, 1.0f, 2.0f, 3.0f};
  p.pixels = {0.5f, 0.9f, 2.5f, 3.0f};  // same order; 3 of 4 conservative
  const LensVarianceComparison lc = compare_lens_variance(m, p);
  EXPECT_EQ(lc.pixels, 4u);
  EXPECT_DOUBLE_EQ(lc.spearman, 1.0);
  EXPECT_DOUBLE_EQ(lc.conservative_fraction, 0.75);
  Image truth(3, 2, 1), pred(3, 2, 1);
  truth.pixels = {1, 1, 0, 1, 0, 0};
  pred.pixels = {2, 0, 1, 1, 0, 0};  // TP 2 of 3 true, 2 of 3 predicted
  const OcclusionComparison oc = compare_occlusion(truth, pred);
  EXPECT_EQ(oc.truth, 3u);
  EXPECT_EQ(oc.predicted, 3u);
  EXPECT_EQ(oc.true_positive, 2u);
  EXPECT_DOUBLE_EQ(oc.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(oc.precision, 2.0 / 3.0);
  const OcclusionComparison none = compare_occlusion(Image(3, 2, 1), Image(3, 2, 1));
  EXPECT_EQ(none.recall, 1.0);  // conventions: nothing to find, nothing wrongly claimed
  EXPECT_EQ(none.precision, 1.0);
}

}  // namespace
}  // namespace fdof
