#include "core/reconstruction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/sample_placement.h"
#include "core/sampling.h"

namespace fdof {
namespace {

// The positions of blue-noise samples placed by `density` (samples per pixel).
std::vector<glm::vec2> samples_of(const Image& density, uint64_t seed) {
  std::vector<glm::vec2> pos;
  for (const PlacedSample& s : place_image_samples(Image(), density, seed)) pos.push_back(s.film);
  return pos;
}

std::vector<glm::vec2> blue_noise(int w, int h, float density, uint64_t seed) {
  return samples_of(Image(w, h, 1, density), seed);
}

// Blue-noise samples of a density rising exponentially across the image, from `lowest` samples
// per pixel at the left edge to `lowest` x `ratio` at the right.
std::vector<glm::vec2> density_ramp_samples(int w, int h, float lowest, float ratio, uint64_t seed) {
  Image density(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) density.at(x, y, 0) = lowest * std::pow(ratio, float(x) / float(w - 1));
  return samples_of(density, seed);
}

// The brute-force k smallest squared distances from q.
std::vector<float> brute_nearest(const std::vector<glm::vec2>& pts, glm::vec2 q, int k) {
  std::vector<float> d2;
  d2.reserve(pts.size());
  for (const glm::vec2& p : pts) {
    const glm::vec2 d = p - q;
    d2.push_back(glm::dot(d, d));
  }
  k = std::min<int>(k, int(d2.size()));
  std::partial_sort(d2.begin(), d2.begin() + k, d2.end());
  d2.resize(size_t(k));
  return d2;
}

TEST(SampleIndex, NearestMatchesBruteForceOnUnevenDensity) {
  // A cluster of 20000 samples in 3 x 3 pixels (2200 per pixel) plus 500 over the whole image
  // (0.04 per pixel): five decades apart, which picks very different levels of the grid.
  const int w = 128, h = 96;
  std::vector<glm::vec2> pts;
  Rng rng(1, 2);
  for (int i = 0; i < 20000; ++i) pts.push_back({40.0f + 3.0f * rng.next_float(), 30.0f + 3.0f * rng.next_float()});
  for (int i = 0; i < 500; ++i) pts.push_back({rng.next_float() * w, rng.next_float() * h});
  const SampleIndex index(pts, w, h);
  ASSERT_EQ(index.size(), pts.size());

  std::vector<glm::vec2> queries;
  for (int i = 0; i < 600; ++i) queries.push_back({rng.next_float() * w, rng.next_float() * h});
  for (int i = 0; i < 200; ++i) queries.push_back({36.0f + 11.0f * rng.next_float(), 26.0f + 11.0f * rng.next_float()});
  for (int i = 0; i < 100; ++i) queries.push_back(pts[size_t(rng.next_u32() % pts.size())]);  // on a sample
  for (int i = 0; i < 100; ++i) queries.push_back({float(rng.next_u32() % (w + 1)), float(rng.next_u32() % (h + 1))});  // cell corners
  // Outside the image (the header does not forbid it).
  for (int i = 0; i < 100; ++i) queries.push_back({-20.0f + rng.next_float() * (w + 40), -20.0f + rng.next_float() * (h + 40)});

  std::vector<uint32_t> idx;
  std::vector<float> d2;
  // 1 to 16 take the branch-free insertion (13: a partly used SSE slot group), 17 and 40 the sorted one.
  for (int k : {1, 12, 13, 16, 17, 40}) {
    for (const glm::vec2& q : queries) {
      index.nearest(q, k, idx, d2);
      const std::vector<float> want = brute_nearest(pts, q, k);
      ASSERT_EQ(idx.size(), size_t(k));
      ASSERT_EQ(d2.size(), size_t(k));
      for (int j = 0; j < k; ++j) {
        ASSERT_EQ(d2[size_t(j)], want[size_t(j)]) << "q " << q.x << "," << q.y << " k " << k << " j " << j;
        const glm::vec2 d = pts[idx[size_t(j)]] - q;
        ASSERT_EQ(glm::dot(d, d), d2[size_t(j)]) << "index does not match its distance";
      }
      std::vector<uint32_t> sorted = idx;
      std::sort(sorted.begin(), sorted.end());
      ASSERT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "a sample returned twice";
    }
  }
  // Fewer samples than k: all of them.
  const std::vector<glm::vec2> three = {{1, 1}, {5, 5}, {2, 7}};
  const SampleIndex small(three, 8, 8);
  small.nearest({0, 0}, 12, idx, d2);
  ASSERT_EQ(idx.size(), 3u);
  EXPECT_EQ(idx[0], 0u);
  EXPECT_EQ(idx[1], 1u);
  EXPECT_EQ(idx[2], 2u);
  EXPECT_FLOAT_EQ(d2[1], 50.0f);
  EXPECT_FLOAT_EQ(d2[2], 53.0f);
  SampleIndex().nearest({0, 0}, 5, idx, d2);
  EXPECT_TRUE(idx.empty());
}

// Few samples, so that every row of cells a query reads ends within a group of four: the lanes
// past a row's end (the next cell's samples, or past the last sample, the padding) must not
// count. Every k up to one more than the samples, queries over the image and past its edges.
TEST(SampleIndex, NearestMatchesBruteForceWhereRowsEndInsideAGroup) {
  Rng rng(11, 12);
  for (int n = 1; n <= 9; ++n) {
    const int w = 3 + int(rng.next_u32() % 30), h = 3 + int(rng.next_u32() % 30);
    std::vector<glm::vec2> pts;
    for (int i = 0; i < n; ++i) pts.push_back({rng.next_float() * float(w), rng.next_float() * float(h)});
    const SampleIndex index(pts, w, h);
    std::vector<uint32_t> idx;
    std::vector<float> d2;
    for (int k = 1; k <= n + 1; ++k)
      for (int i = 0; i < 200; ++i) {
        const glm::vec2 q(-2.0f + rng.next_float() * float(w + 4), -2.0f + rng.next_float() * float(h + 4));
        index.nearest(q, k, idx, d2);
        const std::vector<float> want = brute_nearest(pts, q, k);
        ASSERT_EQ(d2.size(), want.size()) << "n " << n << " k " << k;
        for (size_t j = 0; j < want.size(); ++j) {
          ASSERT_LT(idx[j], pts.size()) << "n " << n << " k " << k;
          ASSERT_EQ(d2[j], want[j]) << "n " << n << " k " << k << " j " << j;
          const glm::vec2 d = pts[idx[j]] - q;
          ASSERT_EQ(glm::dot(d, d), d2[j]) << "index does not match its distance";
        }
      }
  }
}

TEST(SampleIndex, CountInPixelMatchesBruteForce) {
  const int w = 40, h = 30;
  std::vector<glm::vec2> pts;
  Rng rng(5, 6);
  for (int i = 0; i < 3000; ++i) pts.push_back({rng.next_float() * 10.0f, rng.next_float() * h});
  for (int i = 0; i < 300; ++i) pts.push_back({rng.next_float() * w, rng.next_float() * h});
  const SampleIndex index(pts, w, h);
  std::vector<int> count(size_t(w) * h, 0);
  for (const glm::vec2& p : pts) ++count[size_t(int(p.y)) * w + int(p.x)];
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_EQ(index.count_in_pixel(x, y), count[size_t(y) * w + x]) << x << "," << y;
  EXPECT_EQ(index.count_in_pixel(-1, 0), 0);
  EXPECT_EQ(index.count_in_pixel(w, 0), 0);
}

// The ramp offset + 0.03 x - 0.02 y sampled at pos and reconstructed; worst: its largest
// relative error at the pixel centres inside the margin.
struct RampFit {
  std::vector<float> values;
  Image out;
  double worst = 0.0;
};
RampFit fit_ramp(const std::vector<glm::vec2>& pos, int w, int h, int margin, float offset) {
  RampFit fit;
  const SampleIndex index(pos, w, h);
  for (const glm::vec2& p : pos) fit.values.push_back(offset + 0.03f * p.x - 0.02f * p.y);
  fit.out = reconstruct_image(index, fit.values, 1, {});
  for (int y = margin; y < h - margin; ++y)
    for (int x = margin; x < w - margin; ++x) {
      const double f = double(offset) + 0.03 * (x + 0.5) - 0.02 * (y + 0.5);
      fit.worst = std::max(fit.worst, std::abs(double(fit.out.at(x, y, 0)) - f) / f);
    }
  return fit;
}

TEST(Reconstruction, ConstantIsExact) {
  const int w = 48, h = 32;
  for (float rho : {0.1f, 1.0f, 8.0f}) {
    const std::vector<glm::vec2> pos = blue_noise(w, h, rho, 2);
    const SampleIndex index(pos, w, h);
    const std::vector<float> values(pos.size(), 0.37f);
    const Image out = reconstruct_image(index, values, 1, {});
    for (float v : out.pixels) ASSERT_FLOAT_EQ(v, 0.37f) << "rho " << rho;
  }
}

TEST(Reconstruction, LinearRampIsExactAwayFromBorders) {
  // Measured (seed 3, 96 x 64, 8-px margin): worst relative error 1.4e-7 (rho 0.25), 1.4e-7 (1),
  // 1.1e-7 (4), 8.6e-8 (16). At the border, where the fit extrapolates and is clamped, it reaches
  // 3% at rho 0.25, so the border is excluded.
  const int w = 96, h = 64, margin = 8;
  for (float rho : {0.25f, 1.0f, 4.0f, 16.0f}) {
    EXPECT_LT(fit_ramp(blue_noise(w, h, rho, 3), w, h, margin, 2.0f).worst, 1e-5) << "rho " << rho;
  }
}

TEST(Reconstruction, LinearRampIsExactAcrossTilesOfDifferentStrides) {
  // A density changing smoothly by 600 times across the image (a jump puts a pixel's K nearest
  // all on the dense side, where the fit extrapolates and is clamped): spacings from 0.4 to 10
  // px, so that tiles side by side evaluate the fit every 1, 2, 4 or 8 pixels, in an image whose
  // size is no multiple of the 16-px tile. Falling to the bottom right, then rising: coarser
  // tiles right of and below finer ones, then left of and above them. Each interpolated pixel
  // reads lattice nodes of the tiles right of and below it, which they evaluate at the finer of
  // the two strides (a node left out reads as 0), and is blended by its place in its lattice
  // cell, the last cells closed by the image's edge.
  // Measured: worst relative error 3.2e-7 (falling) and 2.2e-7 (rising) inside a 2-px margin.
  const int w = 150, h = 118, margin = 2;
  for (const bool rising : {false, true}) {
    Image density(w, h, 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float t = float(rising ? (w - 1 - x) + (h - 1 - y) : x + y) / float(w + h);
        density.at(x, y, 0) = 6.0f * std::exp(-t * std::log(600.0f));
      }
    const std::vector<glm::vec2> pos = samples_of(density, 11);
    const RampFit fit = fit_ramp(pos, w, h, margin, 3.0f);
    EXPECT_LT(fit.worst, 1e-5) << (rising ? "rising" : "falling");
    // Everywhere, borders included: within the samples' range (which excludes 0).
    const auto [lo, hi] = std::minmax_element(fit.values.begin(), fit.values.end());
    ASSERT_GT(*lo, 0.5f);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        ASSERT_GE(fit.out.at(x, y, 0), *lo) << x << "," << y;
        ASSERT_LE(fit.out.at(x, y, 0), *hi) << x << "," << y;
      }
  }
}

// A refined highlight: a patch of 4 samples per pixel, 3 or 5 pixels wide, inside a
// 16-pixel tile whose centre is sparse (0.15 per pixel, the K nearest there 2 or more pixels
// apart, so the centre alone would have the tile's fit evaluated every 2 pixels and
// interpolated). One sample of the patch reads 1000 and every other 1. In the patch every pixel
// must be the fit itself: interpolated, the pixels between lattice nodes took half a node's
// glint (the default scene at 160x120 read 50-107 against a reference of 0.004-0.3 beside a
// glint). Before a block cut by the image's edge counted its own area, the 3-pixel patch was
// still interpolated (a review: 99 times the fit). A 2-pixel patch is (17.9 times): smaller
// blocks, which find it, cost snooker 9.8% (docs/adaptive.md).
TEST(Reconstruction, ADenseClusterInASparseTileIsFitAtEveryPixel) {
  const int w = 64, h = 32;
  for (const int side : {5, 3}) {
    SCOPED_TRACE(side);
    const int px0 = 17, py0 = 1, px1 = px0 + side, py1 = py0 + side;  // the patch, in tile (16..31, 0..15)
    Image density(w, h, 1, 0.15f);
    for (int y = py0; y < py1; ++y)
      for (int x = px0; x < px1; ++x) density.at(x, y, 0) = 4.0f;
    const std::vector<glm::vec2> pos = samples_of(density, 5);
    const SampleIndex index(pos, w, h);
    const ReconstructionParams params;
    // The premise: at the tile's centre the samples are 2 or more pixels apart.
    std::vector<uint32_t> ids;
    std::vector<float> dist2;
    index.nearest(glm::vec2(24.0f, 8.0f), params.neighbours, ids, dist2);
    ASSERT_GE(std::sqrt(3.14159265f * dist2.back() / float(dist2.size())), 2.0f);
    // The glint: the patch's sample nearest its middle.
    const glm::vec2 middle(0.5f * float(px0 + px1), 0.5f * float(py0 + py1));
    size_t glint = 0;
    for (size_t i = 0; i < pos.size(); ++i)
      if (glm::length(pos[i] - middle) < glm::length(pos[glint] - middle)) glint = i;
    std::vector<float> values(pos.size(), 1.0f);
    values[glint] = 1000.0f;
    const Image out = reconstruct_image(index, values, 1, params);
    PixelFilter filter;
    std::vector<float> scratch;
    float worst = 0.0f;
    for (int y = py0; y < py1; ++y)
      for (int x = px0; x < px1; ++x) {
        reconstruction_filter(index, x, y, params, filter, scratch);
        double fit = 0.0;
        for (size_t i = 0; i < filter.samples.size(); ++i) fit += double(filter.weights[i]) * values[filter.samples[i]];
        fit = std::clamp(fit, 1.0, 1000.0);
        worst = std::max(worst, std::abs(out.at(x, y, 0) - float(fit)));
        EXPECT_NEAR(out.at(x, y, 0), fit, 1e-3 * fit) << x << "," << y;
      }
    std::printf("a patch %d pixels wide: largest difference from the fit %.3g\n", side, worst);
  }
}

TEST(Reconstruction, IntoLayersEqualsTheOneImageSplitByChannel) {
  // Values into layers of 2, 1 and 2 channels, and of 4, 3 and 3 (the fourier render's beauty,
  // normal and albedo), at densities with sparse and dense tiles on either side (the
  // interpolated pixels blend every layer; a sparse tile right of a dense one takes its left
  // column at the dense one's stride): each layer holds its channels of the one image, bit for
  // bit, every pixel written (the layers start at -1). Layers of the wrong size, or whose
  // channels do not add up, are refused.
  const int w = 70, h = 45;
  for (const bool sparse_left : {true, false}) {
    Image density(w, h, 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) density.at(x, y, 0) = (x < 35) == sparse_left ? 0.05f : 3.0f;
    const std::vector<glm::vec2> pos = samples_of(density, 4);
    const SampleIndex index(pos, w, h);
    for (const std::vector<int>& widths : {std::vector<int>{2, 1, 2}, std::vector<int>{4, 3, 3}}) {
      int channels = 0;
      for (int c : widths) channels += c;
      std::vector<float> values;
      Rng rng(5, uint64_t(channels));
      for (size_t i = 0; i < pos.size() * size_t(channels); ++i) values.push_back(rng.next_float());
      ReconstructionParams params;
      params.radiance_channels = 3;
      const Image all = reconstruct_image(index, values, channels, params);
      std::vector<Image> layers;
      for (int c : widths) layers.emplace_back(w, h, c, -1.0f);
      std::vector<Image*> targets;
      for (Image& layer : layers) targets.push_back(&layer);
      reconstruct_into(index, values, channels, params, targets);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          int c0 = 0;
          for (const Image& layer : layers) {
            for (int c = 0; c < layer.channels; ++c)
              ASSERT_EQ(layer.at(x, y, c), all.at(x, y, c0 + c))
                  << x << "," << y << " channel " << c0 + c << (sparse_left ? " sparse left" : " sparse right");
            c0 += layer.channels;
          }
        }
      if (widths[0] != 2) continue;
      Image small(w - 1, h, 2);
      Image* const wrong_size[3] = {&small, targets[1], targets[2]};
      EXPECT_THROW(reconstruct_into(index, values, channels, params, wrong_size), std::invalid_argument);
      Image* const too_few[2] = {targets[0], targets[1]};
      EXPECT_THROW(reconstruct_into(index, values, channels, params, too_few), std::invalid_argument);
      const std::vector<float> short_witness(index.size() - 1, 1.0f);
      EXPECT_THROW(reconstruct_into(index, values, channels, params, targets, short_witness), std::invalid_argument);
    }
  }
}

TEST(Reconstruction, FilterWeightsSumToOneAndReproduceLinear) {
  // Uneven: a density ramp of 1/64 to 16 per pixel across the image plus a dense blob.
  const int w = 80, h = 48;
  std::vector<glm::vec2> pos = density_ramp_samples(w, h, 1.0f / 64.0f, 1024.0f, 9);
  Rng rng(7, 8);
  for (int i = 0; i < 400; ++i) pos.push_back({10.0f + 2.0f * rng.next_float(), 20.0f + 2.0f * rng.next_float()});
  const SampleIndex index(pos, w, h);
  PixelFilter filter;
  std::vector<float> scratch;
  int linear_checked = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      reconstruction_filter(index, x, y, {}, filter, scratch);
      ASSERT_EQ(filter.samples.size(), filter.weights.size());
      ASSERT_GE(filter.samples.size(), 1u);
      double sum = 0.0, mx = 0.0, my = 0.0, r2 = 0.0;
      for (size_t i = 0; i < filter.samples.size(); ++i) {
        ASSERT_TRUE(std::isfinite(filter.weights[i]));
        const glm::vec2 d = index.position(filter.samples[i]) - glm::vec2(x + 0.5f, y + 0.5f);
        sum += filter.weights[i];
        mx += filter.weights[i] * d.x;
        my += filter.weights[i] * d.y;
        r2 = std::max(r2, double(glm::dot(d, d)));
      }
      ASSERT_NEAR(sum, 1.0, 1e-5) << x << "," << y;
      // Inside, the fit is linear (blue noise spans both directions), so the weights' first
      // moments about the pixel centre vanish: that is what makes a ramp exact.
      if (x >= 8 && y >= 8 && x < w - 8 && y < h - 8) {
        EXPECT_LT(std::abs(mx), 1e-4 * std::sqrt(r2) + 1e-6) << x << "," << y;
        EXPECT_LT(std::abs(my), 1e-4 * std::sqrt(r2) + 1e-6) << x << "," << y;
        ++linear_checked;
      }
    }
  EXPECT_GT(linear_checked, 1000);
}

// The filter's weights, computed again in double with std::exp and std::erf from the same
// neighbours: the reconstruction evaluates its Gaussians four at a time with its own exp and erf
// polynomials, which must agree with the library's to the weights' float precision. Both the
// wide Gaussian (one exp a neighbour) and the narrow one (the pixel box's four erf) are met.
TEST(Reconstruction, FilterWeightsMatchTheGaussianFitInDouble) {
  const int w = 64, h = 40;
  const std::vector<glm::vec2> pos = density_ramp_samples(w, h, 1.0f / 16.0f, 128.0f, 21);
  std::vector<float> confidence;
  for (size_t i = 0; i < pos.size(); ++i) confidence.push_back(float(1 + i % 5));
  const SampleIndex index(pos, w, h, confidence);
  const ReconstructionParams params;
  PixelFilter filter;
  std::vector<float> dist2;
  double worst = 0.0;
  int narrow = 0, wide = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      reconstruction_filter(index, x, y, params, filter, dist2);
      const size_t n = filter.samples.size();
      ASSERT_EQ(n, dist2.size());
      if (n < 2) continue;
      const double cx = x + 0.5, cy = y + 0.5;
      const double spacing = std::sqrt(std::max(double(dist2.back()), 1e-12)) * std::sqrt(3.14159265 / double(n));
      const double sigma = std::max(1e-4, double(params.width_in_spacings) * spacing);
      const auto box = [&](double d) {
        const double s = 1.0 / (sigma * std::sqrt(2.0));
        return 0.5 * (std::erf((d + 0.5) * s) - std::erf((d - 0.5) * s));
      };
      std::vector<double> wt(n), dx(n), dy(n);
      double sw = 0.0;
      for (size_t i = 0; i < n; ++i) {
        dx[i] = index.position(filter.samples[i]).x - cx;
        dy[i] = index.position(filter.samples[i]).y - cy;
        const double g = sigma >= 0.5 ? std::exp(-0.5 * (dx[i] * dx[i] + dy[i] * dy[i]) / (sigma * sigma + 1.0 / 12.0))
                                      : box(dx[i]) * box(dy[i]);
        wt[i] = index.confidence(filter.samples[i]) * g;
        sw += wt[i];
      }
      ASSERT_GT(sw, 1e-30) << x << "," << y;
      (sigma >= 0.5 ? wide : narrow) += 1;
      double m[3][3] = {};
      for (size_t i = 0; i < n; ++i) {
        const double f[3] = {1.0, dx[i], dy[i]};
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) m[a][b] += wt[i] / sw * f[a] * f[b];
      }
      const double cxx = m[1][1] - m[0][1] * m[0][1], cyy = m[2][2] - m[0][2] * m[0][2], cxy = m[1][2] - m[0][1] * m[0][2];
      const double trace = cxx + cyy;
      std::vector<double> want(n);
      if (cxx * cyy - cxy * cxy > 1e-3 * 0.25 * trace * trace && trace > 0.0) {
        const double c0 = m[1][1] * m[2][2] - m[1][2] * m[2][1], c1 = -(m[1][0] * m[2][2] - m[1][2] * m[2][0]),
                     c2 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
        const double det = m[0][0] * c0 + m[0][1] * c1 + m[0][2] * c2;
        double total = 0.0;
        for (size_t i = 0; i < n; ++i) total += want[i] = wt[i] / sw * (c0 + c1 * dx[i] + c2 * dy[i]) / det;
        for (double& v : want) v /= total;
      } else {
        for (size_t i = 0; i < n; ++i) want[i] = wt[i] / sw;
      }
      for (size_t i = 0; i < n; ++i) worst = std::max(worst, std::abs(double(filter.weights[i]) - want[i]));
    }
  EXPECT_GT(narrow, 100);
  EXPECT_GT(wide, 100);
  EXPECT_LT(worst, 2e-6) << "the largest difference of a weight";
}

TEST(Reconstruction, ImageIsClampedWeightedSumPerChannel) {
  // Random values: the result must be the filter's weighted sum clamped to the neighbours' range,
  // channel by channel. The channels are summed four to a register, so widths that fill whole
  // registers, part of the last one, and more than the registers held (17: one channel at a time).
  const int w = 40, h = 30;
  const std::vector<glm::vec2> pos = blue_noise(w, h, 0.7f, 4);
  const SampleIndex index(pos, w, h);
  int clamped = 0;
  for (int channels : {1, 3, 4, 5, 10, 16, 17}) {
    std::vector<float> values;
    Rng rng(11, uint64_t(12 + channels));
    for (size_t i = 0; i < pos.size() * channels; ++i) values.push_back(rng.next_float() * 10.0f - 2.0f);
    const Image out = reconstruct_image(index, values, channels, {});
    ASSERT_EQ(out.channels, channels);
    PixelFilter filter;
    std::vector<float> scratch;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        reconstruction_filter(index, x, y, {}, filter, scratch);
        for (int c = 0; c < channels; ++c) {
          double v = 0.0;
          float lo = INFINITY, hi = -INFINITY;
          for (size_t i = 0; i < filter.samples.size(); ++i) {
            const float s = values[size_t(filter.samples[i]) * channels + c];
            v += double(filter.weights[i]) * s;
            lo = std::min(lo, s);
            hi = std::max(hi, s);
          }
          const double want = std::clamp(v, double(lo), double(hi));
          clamped += (v < lo || v > hi);
          ASSERT_NEAR(out.at(x, y, c), want, 1e-5 * 10) << x << "," << y << " c " << c << " of " << channels;
          ASSERT_GE(out.at(x, y, c), lo);
          ASSERT_LE(out.at(x, y, c), hi);
        }
      }
  }
  EXPECT_GT(clamped, 0) << "random values should overshoot somewhere, exercising the clamp";
}

TEST(Reconstruction, OneSampleEverywhereAndEmptyIsZero) {
  const std::vector<glm::vec2> one = {{7.3f, 2.1f}};
  const SampleIndex index(one, 20, 12);
  const std::vector<float> v = {4.5f, -1.0f};
  const Image out = reconstruct_image(index, v, 2, {});
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x) {
      EXPECT_EQ(out.at(x, y, 0), 4.5f);
      EXPECT_EQ(out.at(x, y, 1), -1.0f);
    }
  const SampleIndex empty(std::vector<glm::vec2>{}, 20, 12);
  const Image zero = reconstruct_image(empty, {}, 1, {});
  ASSERT_EQ(zero.pixels.size(), 240u);
  for (float z : zero.pixels) EXPECT_EQ(z, 0.0f);
}

TEST(Reconstruction, DegenerateSamplesFallBackWithoutNaN) {
  const int w = 32, h = 24;
  // Twelve coincident samples, values 0 .. 11.
  {
    const std::vector<glm::vec2> pos(12, glm::vec2(10.25f, 8.75f));
    std::vector<float> values;
    for (int i = 0; i < 12; ++i) values.push_back(float(i));
    const SampleIndex index(pos, w, h);
    const Image out = reconstruct_image(index, values, 1, {});
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float v = out.at(x, y, 0);
        ASSERT_TRUE(std::isfinite(v)) << x << "," << y;
        ASSERT_GE(v, 0.0f);
        ASSERT_LE(v, 11.0f);
      }
    // Near the point the weights are equal: the mean.
    EXPECT_NEAR(out.at(10, 8, 0), 5.5f, 1e-4f);
  }
  // Collinear samples on a horizontal line and on a diagonal, values linear along the line:
  // symmetric neighbours about the pixel's projection give their mean, x + 0.5 up to the
  // spacing (0.5 px) when the far pixels fall back to the nearest sample.
  {
    std::vector<glm::vec2> pos;
    std::vector<float> values;
    for (int i = 0; i < 2 * w; ++i) {
      pos.push_back({0.25f + 0.5f * float(i), 12.5f});
      values.push_back(0.25f + 0.5f * float(i));
    }
    const SampleIndex index(pos, w, h);
    const Image out = reconstruct_image(index, values, 1, {});
    for (int y = 0; y < h; ++y)
      for (int x = 4; x < w - 4; ++x) {
        ASSERT_TRUE(std::isfinite(out.at(x, y, 0)));
        ASSERT_NEAR(out.at(x, y, 0), x + 0.5f, 0.2501f) << x << "," << y;
      }
  }
  {
    std::vector<glm::vec2> pos;
    std::vector<float> values;
    Rng rng(3, 3);
    for (int i = 0; i < 200; ++i) {
      const float t = rng.next_float() * 23.0f;
      // A diagonal with a 1e-6 px jitter off the line: nearly singular moments.
      pos.push_back({t + 1e-6f * rng.next_float(), t});
      values.push_back(t);
    }
    const SampleIndex index(pos, w, h);
    const Image out = reconstruct_image(index, values, 1, {});
    for (float v : out.pixels) {
      ASSERT_TRUE(std::isfinite(v));
      ASSERT_GE(v, 0.0f);
      ASSERT_LE(v, 23.0f);
    }
  }
}

// A Gaussian far narrower than the spacing leaves one neighbour with nearly all the weight: its
// normalised weight rounds to 1 - 2^-53, the positions' covariance is rounding noise that passed
// the scale-free test for a well-posed fit, and the fit's determinant was about 0: every weight
// NaN (found by a review in session 10, at width 0.05). The filter must stay finite and sum to
// one at any width and K.
TEST(Reconstruction, NarrowGaussiansKeepTheWeightsFinite) {
  const int w = 64, h = 40;
  int checked = 0;
  for (uint64_t seed : {7, 8, 9}) {
    const std::vector<glm::vec2> pos = density_ramp_samples(w, h, 1.0f / 16.0f, 512.0f, seed);
    std::vector<float> confidence;
    for (size_t i = 0; i < pos.size(); ++i) confidence.push_back(float(1 + i % 5));
    const SampleIndex index(pos, w, h, confidence);
    for (float width : {0.02f, 0.05f, 0.1f, 0.2f})
      for (int k : {4, 12, 64}) {
        ReconstructionParams params;
        params.width_in_spacings = width;
        params.neighbours = k;
        PixelFilter filter;
        std::vector<float> dist2;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            reconstruction_filter(index, x, y, params, filter, dist2);
            double sum = 0.0;
            for (float v : filter.weights) {
              ASSERT_TRUE(std::isfinite(v)) << "seed " << seed << " width " << width << " K " << k << " at " << x << "," << y;
              sum += v;
            }
            ASSERT_NEAR(sum, 1.0, 1e-4) << "seed " << seed << " width " << width << " K " << k << " at " << x << "," << y;
            ++checked;
          }
      }
  }
  EXPECT_EQ(checked, 3 * 4 * 3 * w * h);
}

// Box average over pixel (x, y) of the indicator px + 0.5 py < c, by 256^2 supersampling.
double box_average_diagonal(int x, int y, float c) {
  int inside = 0;
  for (int j = 0; j < 256; ++j)
    for (int i = 0; i < 256; ++i) inside += (x + (i + 0.5) / 256.0) + 0.5 * (y + (j + 0.5) / 256.0) < c;
  return inside / 65536.0;
}

TEST(Reconstruction, HighDensityTendsToPixelBox) {
  // A vertical edge at x = 16.3 (box average of pixel 16: 0.3) and a diagonal edge
  // x + y/2 = 24.4, 32 x 32, interior pixels. Measured worst |error| (vertical edge pixel /
  // diagonal edge pixels): rho 1: 0.218 / 0.371; rho 4: 0.103 / 0.188; rho 16: 0.084 / 0.130;
  // rho 64: 0.051 / 0.057.
  const int w = 32, h = 32;
  double previous_worst = INFINITY;
  for (float rho : {4.0f, 64.0f}) {
    const std::vector<glm::vec2> pos = blue_noise(w, h, rho, 5);
    const SampleIndex index(pos, w, h);
    std::vector<float> vertical, diagonal;
    for (const glm::vec2& p : pos) {
      vertical.push_back(p.x < 16.3f ? 1.0f : 0.0f);
      diagonal.push_back(p.x + 0.5f * p.y < 24.4f ? 1.0f : 0.0f);
    }
    const Image v = reconstruct_image(index, vertical, 1, {});
    const Image d = reconstruct_image(index, diagonal, 1, {});
    double worst = 0.0;
    for (int y = 4; y < h - 4; ++y) worst = std::max(worst, std::abs(v.at(16, y, 0) - 0.3));
    for (int y = 4; y < h - 4; ++y)
      for (int x = 4; x < w - 4; ++x) {
        const double box = box_average_diagonal(x, y, 24.4f);
        if (box == 0.0 || box == 1.0) continue;
        worst = std::max(worst, std::abs(d.at(x, y, 0) - box));
      }
    if (rho == 64.0f) {
      EXPECT_LT(worst, 0.08) << "rho 64";
      // Away from the edge, pixels hold only one value.
      for (int y = 4; y < h - 4; ++y)
        for (int x = 4; x < w - 4; ++x) {
          if (x == 16) continue;
          EXPECT_EQ(v.at(x, y, 0), x < 16 ? 1.0f : 0.0f) << x << "," << y;
        }
    }
    EXPECT_LT(worst, previous_worst) << "rho " << rho;
    previous_worst = worst;
  }
}

// A strip 1000 times brighter than the dark region beside it (an emitter's edge), 2 samples per
// pixel: without the bright-neighbour limit the Gaussian (x) box reaches across the edge and the
// dark pixels beside it read 3 to 4 orders of magnitude too bright; with it, a pixel that holds
// samples of its own takes its neighbours at most 4 times its brightest plus 0.01. Away from the
// edge, and on the strip, nothing changes.
TEST(Reconstruction, BrightNeighboursDoNotBleedIntoDarkPixels) {
  const int w = 32, h = 16;
  const std::vector<glm::vec2> pts = blue_noise(w, h, 2.0f, 9);
  const auto radiance = [](glm::vec2 p) { return p.x >= 16.0f ? 1000.0f : 0.001f; };
  std::vector<float> values;
  for (const glm::vec2& p : pts)
    for (int c = 0; c < 3; ++c) values.push_back(radiance(p));
  const SampleIndex index(pts, w, h);
  ReconstructionParams plain;
  ReconstructionParams limited;
  limited.radiance_channels = 3;
  const Image a = reconstruct_image(index, values, 3, plain);
  const Image b = reconstruct_image(index, values, 3, limited);
  float bleed = 0.0f, kept = 0.0f;
  for (int y = 2; y < h - 2; ++y) {
    if (index.count_in_pixel(15, y) == 0) continue;
    bleed = std::max(bleed, a.at(15, y, 0));
    kept = std::max(kept, b.at(15, y, 0));
  }
  std::printf("dark pixel beside the strip: %.4g without the limit, %.4g with it (truth 0.001)\n", bleed, kept);
  EXPECT_GT(bleed, 1.0f);                      // the bleed the limit is for
  EXPECT_LE(kept, 4.0f * 0.001f + 0.01f + 1e-6f);  // a pixel never exceeds its neighbours' limit
  for (int y = 2; y < h - 2; ++y) {
    EXPECT_FLOAT_EQ(b.at(8, y, 0), a.at(8, y, 0));     // far from the edge: the same fit
    EXPECT_FLOAT_EQ(b.at(20, y, 0), a.at(20, y, 0));   // on the strip, darker neighbours are not limited
  }
}

// A surface of radiance 1 whose samples are one path each: one in five found its light blocked
// and reads 0, and one reads 1000 (a firefly). 2 samples per pixel; each sample's witness is
// its value plus 3 standard errors of one path (0.4). A pixel whose own samples all read 0 is
// not evidence of a dark pixel: its neighbours, no brighter than most of them, enter the fit as
// they are (the limit from its own samples alone, 0.01, made it black; so it does without the
// witness). The firefly is still held back in the pixels beside it.
TEST(Reconstruction, APixelWhoseOwnSamplesReadDarkByChanceIsNotMadeBlack) {
  const int w = 32, h = 16;
  const std::vector<glm::vec2> pts = blue_noise(w, h, 2.0f, 5);
  std::vector<float> values;
  size_t firefly = pts.size();
  for (size_t i = 0; i < pts.size(); ++i) {
    const glm::vec2 p = pts[i];
    const bool centre = firefly == pts.size() && p.x > 16.0f && p.y > 8.0f;
    if (centre) firefly = i;
    uint64_t z = (i + 1) * 0x9e3779b97f4a7c15ULL;  // a blocked light at random, not in the points' order
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z ^= z >> 31;
    const float v = centre ? 1000.0f : z % 5 == 0 ? 0.0f : 1.0f;
    for (int c = 0; c < 3; ++c) values.push_back(v);
  }
  ASSERT_LT(firefly, pts.size());
  const int fx = int(pts[firefly].x), fy = int(pts[firefly].y);
  const SampleIndex index(pts, w, h);
  std::vector<float> witness(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) witness[i] = values[i * 3] + 3.0f * 0.4f;
  ReconstructionParams plain;
  ReconstructionParams limited;
  limited.radiance_channels = 3;
  const Image a = reconstruct_image(index, values, 3, plain);
  Image b(w, h, 3), no_witness(w, h, 3);
  Image* const b_layers[1] = {&b};
  Image* const no_witness_layers[1] = {&no_witness};
  reconstruct_into(index, values, 3, limited, b_layers, witness);
  reconstruct_into(index, values, 3, limited, no_witness_layers);
  int dark_pixels = 0, black_without_witness = 0;
  float firefly_plain = 0.0f, firefly_limited = 0.0f;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool near_firefly = std::abs(x - fx) <= 3 && std::abs(y - fy) <= 3;
      bool own = false, all_dark = true;
      for (size_t i = 0; i < pts.size(); ++i)
        if (int(pts[i].x) == x && int(pts[i].y) == y) {
          own = true;
          all_dark = all_dark && values[i * 3] == 0.0f;
        }
      if (near_firefly && (x != fx || y != fy) && own) {
        firefly_plain = std::max(firefly_plain, a.at(x, y, 0));
        firefly_limited = std::max(firefly_limited, b.at(x, y, 0));
      }
      const bool interior = x >= 2 && x < w - 2 && y >= 2 && y < h - 2;  // the fit extrapolates at the border
      if (!own || !all_dark || near_firefly || !interior) continue;
      ++dark_pixels;
      EXPECT_FLOAT_EQ(b.at(x, y, 0), a.at(x, y, 0)) << x << "," << y;
      EXPECT_GT(b.at(x, y, 0), 0.1f) << x << "," << y;  // the limit from its own samples alone: 0.01
      black_without_witness += no_witness.at(x, y, 0) < 0.1f ? 1 : 0;
    }
  std::printf("%d pixels whose own samples read 0; beside the firefly: %.3g without the limit, %.3g with it\n",
              dark_pixels, firefly_plain, firefly_limited);
  EXPECT_GE(dark_pixels, 5);
  EXPECT_EQ(black_without_witness, dark_pixels);
  EXPECT_GT(firefly_plain, 10.0f);
  EXPECT_LE(firefly_limited, 4.0f * 1.0f + 0.01f + 1e-4f);
}
// The brightest value of channel 0 over the image's pixels but `skipped` (a firefly's own).
float brightest_except(const Image& image, std::initializer_list<glm::ivec2> skipped) {
  float brightest = 0.0f;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (std::none_of(skipped.begin(), skipped.end(), [&](glm::ivec2 p) { return p.x == x && p.y == y; }))
        brightest = std::max(brightest, image.at(x, y, 0));
  return brightest;
}

// Samples 1.8 pixels apart (0.3 per pixel: the bright-neighbour limit from a pixel's own samples
// does not apply), and 2.9 apart (0.12 per pixel: the fit is evaluated on a lattice every 2
// pixels or more and interpolated), read 0.1, and two nearest neighbours read 100: fireflies. In the
// fits of the pixels they do not lie in they enter no brighter than 4 times the median neighbour
// + 0.01; in its own pixel each enters as it is, though the other is limited there. On a
// lattice, the nodes limit them even in their own pixels, which are fitted again. Whether one of
// their paths carries them (a low witness of 0) or every path is sure of them (100: a point on a
// glint smaller than the spacing, which says nothing of the pixels around it). In the middle of
// the image, and at its right edge, where the fit's linear term extrapolates (the kitchen's glint
// there made its neighbours 46 to 158 times the truth).
TEST(Reconstruction, AFireflyIsADotInItsPixelNotABlotchOverItsNeighbours) {
  const int w = 48, h = 48;
  for (const float density : {0.3f, 0.12f})
    for (const glm::vec2 place : {glm::vec2(24.0f, 24.0f), glm::vec2(47.5f, 24.0f)}) {
      SCOPED_TRACE(testing::Message() << density << " samples per pixel, at " << place.x << "," << place.y);
      const std::vector<glm::vec2> pts = blue_noise(w, h, density, 7);
      const SampleIndex index(pts, w, h);
      ReconstructionParams params;
      params.radiance_channels = 3;
      size_t firefly = 0;
      for (size_t i = 0; i < pts.size(); ++i)
        if (glm::length(pts[i] - place) < glm::length(pts[firefly] - place)) firefly = i;
      // The second: the firefly's nearest sample, so that each is among the other's 4 nearest
      // (two sure samples of one glint, which alone do not make a bright region).
      size_t second = firefly == 0 ? 1 : 0;
      for (size_t i = 0; i < pts.size(); ++i)
        if (i != firefly && glm::length(pts[i] - pts[firefly]) < glm::length(pts[second] - pts[firefly])) second = i;
      {
        std::vector<uint32_t> ids;
        std::vector<float> dist2;
        index.nearest(pts[second], 5, ids, dist2);
        ASSERT_NE(std::find(ids.begin(), ids.end(), uint32_t(firefly)), ids.end());
      }
      if (density < 0.2f) {  // the premise: a lattice in the tile of the firefly
        std::vector<uint32_t> ids;
        std::vector<float> dist2;
        const glm::vec2 tile_centre = (glm::floor(pts[firefly] / 16.0f) + 0.5f) * 16.0f;
        index.nearest(tile_centre, params.neighbours, ids, dist2);
        ASSERT_GE(std::sqrt(3.14159265f * dist2.back() / float(dist2.size())), 2.0f);
      }
      std::vector<float> values(pts.size() * 3, 0.1f), low(pts.size(), 0.1f);
      for (int c = 0; c < 3; ++c) values[firefly * 3 + c] = values[second * 3 + c] = 100.0f;
      const int fx = int(pts[firefly].x), fy = int(pts[firefly].y);
      const int sx = int(pts[second].x), sy = int(pts[second].y);
      ASSERT_TRUE(sx != fx || sy != fy);
      const auto render = [&](float firefly_low, bool with_low) {
        low[firefly] = low[second] = firefly_low;
        Image out(w, h, 3);
        Image* const layers[1] = {&out};
        reconstruct_into(index, values, 3, params, layers, {}, with_low ? std::span<const float>(low) : std::span<const float>());
        return out;
      };
      // The brightest pixel other than the fireflies' own.
      const auto beside = [&](const Image& image) { return brightest_except(image, {{fx, fy}, {sx, sy}}); };
      const Image spread = render(0.0f, false);
      const float beside_spread = beside(spread);
      EXPECT_GT(beside_spread, 10.0f);  // the blotch the limit is for
      for (const float firefly_low : {0.0f, 100.0f}) {
        SCOPED_TRACE(testing::Message() << "low witness " << firefly_low);
        const Image limited = render(firefly_low, true);
        const float beside_limited = beside(limited);
        EXPECT_LE(beside_limited, 4.0f * 0.1f + 0.01f + 1e-5f);
        std::printf("%.2f samples per pixel, at (%d, %d), low witness %g: beside the fireflies %.3g spread, %.3g limited; in "
                    "their pixels %.3g and %.3g, spread %.3g and %.3g\n",
                    double(density), fx, fy, double(firefly_low), beside_spread, beside_limited, limited.at(fx, fy, 0),
                    limited.at(sx, sy, 0), spread.at(fx, fy, 0), spread.at(sx, sy, 0));
        EXPECT_GT(limited.at(fx, fy, 0), 10.0f);
        EXPECT_GT(limited.at(sx, sy, 0), 10.0f);
      }
    }
  const std::vector<float> short_low(3, 0.0f);
  const std::vector<glm::vec2> pts = blue_noise(w, h, 0.3f, 7);
  const SampleIndex index(pts, w, h);
  const std::vector<float> values(pts.size() * 3, 0.1f);
  Image out(w, h, 3);
  Image* const layers[1] = {&out};
  ReconstructionParams params;
  params.radiance_channels = 3;
  EXPECT_THROW(reconstruct_into(index, values, 3, params, layers, {}, short_low), std::invalid_argument);
}

// RGB samples reconstructed with the firefly limit (their low witness given) and without it.
std::pair<Image, Image> with_and_without_firefly_limit(const SampleIndex& index, const std::vector<float>& values,
                                                       const std::vector<float>& low) {
  ReconstructionParams params;
  params.radiance_channels = 3;
  Image limited(index.width(), index.height(), 3), spread(index.width(), index.height(), 3);
  Image* const limited_layers[1] = {&limited};
  Image* const spread_layers[1] = {&spread};
  reconstruct_into(index, values, 3, params, limited_layers, {}, low);
  reconstruct_into(index, values, 3, params, spread_layers);
  return {std::move(limited), std::move(spread)};
}

// The other side of the firefly limit: a bright disk 8 pixels across (100 on 0.1), its samples
// sure of it, 0.3 and 0.12 samples per pixel. Most of its samples' nearest samples are bright
// too, so nothing holds them back: the disk's inside reads as the plain fit's, and its pixels'
// sum loses at most 1% (without the exception for bright regions, its own samples limited it
// wherever the fit's median neighbour lay outside it: 12% lost at 0.12 per pixel, or 43% and
// 24% where every bright sample was a firefly).
TEST(Reconstruction, ABrightRegionOfSureSamplesIsNotTakenForFireflies) {
  const int w = 48, h = 48;
  const glm::vec2 centre(24.0f, 24.0f);
  const float radius = 4.0f;
  for (const float density : {0.3f, 0.12f}) {
    SCOPED_TRACE(density);
    const std::vector<glm::vec2> pts = blue_noise(w, h, density, 9);
    const SampleIndex index(pts, w, h);
    std::vector<float> values, low;
    for (const glm::vec2& p : pts) {
      const float v = glm::length(p - centre) < radius ? 100.0f : 0.1f;
      for (int c = 0; c < 3; ++c) values.push_back(v);
      low.push_back(v);
    }
    const auto [limited, spread] = with_and_without_firefly_limit(index, values, low);
    double sum_limited = 0.0, sum_spread = 0.0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float d = glm::length(glm::vec2(float(x) + 0.5f, float(y) + 0.5f) - centre);
        if (d < radius + 2.0f) {
          sum_limited += limited.at(x, y, 0);
          sum_spread += spread.at(x, y, 0);
        }
        if (d < 2.0f) EXPECT_FLOAT_EQ(limited.at(x, y, 0), spread.at(x, y, 0)) << x << "," << y;
      }
    std::printf("%.2f samples per pixel: the disk's pixels sum to %.4g with the limit, %.4g without\n", double(density),
                sum_limited, sum_spread);
    EXPECT_GE(sum_limited, 0.99 * sum_spread);
  }
}

// A sample whose value is not finite (a NaN from a broken path) 8 pixels from a firefly: the
// firefly is still held back (the NaN made the mean of the firefly's block NaN, and nothing in it
// was over the limit: the pixels beside read 53), and every pixel is finite.
TEST(Reconstruction, ANonFiniteSampleDoesNotFreeAFirefly) {
  const int w = 48, h = 48;
  const std::vector<glm::vec2> pts = blue_noise(w, h, 0.12f, 7);
  const SampleIndex index(pts, w, h);
  size_t firefly = 0, broken = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    if (glm::length(pts[i] - glm::vec2(24.0f, 24.0f)) < glm::length(pts[firefly] - glm::vec2(24.0f, 24.0f))) firefly = i;
  const glm::vec2 away = pts[firefly] + glm::vec2(8.5f, 0.0f);
  for (size_t i = 0; i < pts.size(); ++i)
    if (glm::length(pts[i] - away) < glm::length(pts[broken] - away)) broken = i;
  // The premise: the NaN among the samples whose mean sets the firefly's limit (8-pixel cells,
  // 3 x 3 of them), beyond the fits of the pixels beside it.
  ASSERT_LE(std::abs(int(pts[broken].x) / 8 - int(pts[firefly].x) / 8), 1);
  ASSERT_LE(std::abs(int(pts[broken].y) / 8 - int(pts[firefly].y) / 8), 1);
  ASSERT_GT(glm::length(pts[broken] - pts[firefly]), 7.0f);
  std::vector<float> values(pts.size() * 3, 0.1f), low(pts.size(), 0.1f);
  for (int c = 0; c < 3; ++c) {
    values[firefly * 3 + c] = 100.0f;
    values[broken * 3 + c] = std::numeric_limits<float>::quiet_NaN();
  }
  low[firefly] = 0.0f;
  ReconstructionParams params;
  params.radiance_channels = 3;
  Image out(w, h, 3);
  Image* const layers[1] = {&out};
  reconstruct_into(index, values, 3, params, layers, {}, low);
  const int fx = int(pts[firefly].x), fy = int(pts[firefly].y);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_TRUE(std::isfinite(out.at(x, y, 0))) << x << "," << y;
  const float beside = brightest_except(out, {{fx, fy}});
  std::printf("beside the firefly %.3g, in its pixel %.3g (firefly at %.1f,%.1f, the NaN at %.1f,%.1f)\n", beside, out.at(fx, fy, 0),
              pts[firefly].x, pts[firefly].y, pts[broken].x, pts[broken].y);
  EXPECT_LE(beside, 4.0f * 0.1f + 0.01f + 1e-5f);
  EXPECT_GT(out.at(fx, fy, 0), 10.0f);
}

// Three sure samples of one glint 0.3 pixels across, all in one pixel, among samples of 0.1 2.9
// pixels apart: they are bright together but cover no more than their pixel, so they vouch for
// nothing and each is a firefly (counted as a region of three, the pixels beside them read 46).
TEST(Reconstruction, SamplesOfAGlintInsideOnePixelAreNoBrightRegion) {
  const int w = 48, h = 48;
  std::vector<glm::vec2> pts;
  for (const glm::vec2& p : blue_noise(w, h, 0.12f, 7))
    if (glm::length(p - glm::vec2(24.5f, 24.5f)) > 1.5f) pts.push_back(p);
  const size_t first_glint = pts.size();
  for (const glm::vec2 offset : {glm::vec2(0.0f, 0.0f), glm::vec2(0.15f, -0.1f), glm::vec2(-0.1f, 0.15f)})
    pts.push_back(glm::vec2(24.45f, 24.5f) + offset);
  const SampleIndex index(pts, w, h);
  std::vector<float> values(pts.size() * 3, 0.1f), low(pts.size(), 0.1f);
  for (size_t i = first_glint; i < pts.size(); ++i) {
    for (int c = 0; c < 3; ++c) values[i * 3 + c] = 100.0f;
    low[i] = 100.0f;
  }
  const auto [limited, spread] = with_and_without_firefly_limit(index, values, low);
  const float beside_limited = brightest_except(limited, {{24, 24}}), beside_spread = brightest_except(spread, {{24, 24}});
  std::printf("beside the glint's pixel: %.3g limited, %.3g spread; in it %.3g\n", beside_limited, beside_spread,
              limited.at(24, 24, 0));
  EXPECT_GT(beside_spread, 10.0f);
  EXPECT_LE(beside_limited, 4.0f * 0.1f + 0.01f + 1e-5f);
  EXPECT_GT(limited.at(24, 24, 0), 10.0f);
}

// The other side of the witness: a dark line one pixel wide (0.001) between regions 10^6 times
// brighter, 2 samples per pixel, clean samples (the witness is the value). Half or more of a
// line pixel's neighbours are bright, so a limit raised to the median neighbour alone let them
// in (the line read 400-560, a review measured); the witness keeps it dark.
TEST(Reconstruction, ADarkLineWithCleanSamplesStaysDark) {
  const int w = 32, h = 16;
  for (uint64_t seed : {11, 12, 13}) {
    const std::vector<glm::vec2> pts = blue_noise(w, h, 2.0f, seed);
    std::vector<float> values;
    for (const glm::vec2& p : pts)
      for (int c = 0; c < 3; ++c) values.push_back(int(p.x) == 16 ? 0.001f : 1000.0f);
    std::vector<float> witness(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) witness[i] = values[i * 3];
    const SampleIndex index(pts, w, h);
    ReconstructionParams limited;
    limited.radiance_channels = 3;
    Image b(w, h, 3);
    Image* const layers[1] = {&b};
    reconstruct_into(index, values, 3, limited, layers, witness);
    const Image plain = reconstruct_image(index, values, 3, ReconstructionParams());
    float line = 0.0f, line_plain = 0.0f;
    for (int y = 2; y < h - 2; ++y) {
      if (index.count_in_pixel(16, y) == 0) continue;
      line = std::max(line, b.at(16, y, 0));
      line_plain = std::max(line_plain, plain.at(16, y, 0));
    }
    std::printf("seed %llu: the line reads %.4g at most (%.4g without the limit; truth 0.001)\n", (unsigned long long)seed, line,
                line_plain);
    EXPECT_GT(line_plain, 10.0f);
    EXPECT_LE(line, 4.0f * 0.001f + 0.01f + 1e-6f) << "seed " << seed;
  }
}

}  // namespace
}  // namespace fdof
