#include "core/adaptive.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/sampling.h"

namespace fdof {
namespace {

// A region lit by a light that the light sampler picks with probability p: a path's luminance is
// b with probability p, else 0. Relative variance p (1 - p) b^2 / ((p b)^2 + 0.01).
double true_relative_variance(double p, double b) { return p * (1.0 - p) * b * b / (p * b * p * b + 0.01); }

TEST(NoiseTally, PooledVarianceOfAHeavyTailIsUnbiasedFromTwoLensSamplesEach) {
  const double p = 0.03, b = 20.0;
  Rng rng(7, 8);
  NoiseTally tally;
  // What a pilot pass gives: many image samples of 2 lens samples each.
  double ratio_sum = 0.0;  // the old estimate: the mean of per-sample relative variances
  const int samples = 20000;
  for (int i = 0; i < samples; ++i) {
    double sum = 0.0, sq = 0.0;
    for (int l = 0; l < 2; ++l) {
      const double y = rng.next_float() < p ? b : 0.0;
      sum += y;
      sq += y * y;
    }
    tally.add(2, sum, sq);
    const double mean = sum / 2.0;
    ratio_sum += std::max(0.0, sq - 2.0 * mean * mean) / (mean * mean + 0.01);
  }
  const double want = true_relative_variance(p, b);
  EXPECT_NEAR(tally.relative_variance(), want, 0.1 * want);
  EXPECT_DOUBLE_EQ(tally.dof, double(samples));
  // The per-sample ratios read it far too low: the tail is what they miss.
  EXPECT_LT(ratio_sum / samples, 0.2 * want);
}

TEST(NoiseTally, ConstantRadianceHasNoNoiseAndMergingAddsUp) {
  NoiseTally a, b;
  for (int i = 0; i < 10; ++i) a.add(4, 4.0 * 0.7, 4.0 * 0.49);
  EXPECT_NEAR(a.relative_variance(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(a.dof, 30.0);
  // One lens sample: no degrees of freedom, no variance, but its luminance counts in the mean.
  b.add(1, 5.0, 25.0);
  b.add(0, 0.0, 0.0);
  EXPECT_EQ(b.relative_variance(), 0.0);
  EXPECT_DOUBLE_EQ(b.count, 1.0);
  // Two samples: values 0 and 2 (variance 2 with one dof), mean 1 -> 2 / 1.01.
  NoiseTally c;
  c.add(2, 2.0, 4.0);
  EXPECT_NEAR(c.relative_variance(), 2.0 / 1.01, 1e-12);
  c.add(a);
  EXPECT_DOUBLE_EQ(c.dof, 31.0);
  // NaN inputs are dropped, not propagated.
  c.add(2, std::nan(""), 1.0);
  EXPECT_TRUE(std::isfinite(c.relative_variance()));
  EXPECT_DOUBLE_EQ(c.dof, 31.0);
}

TEST(LensNets, BlocksHoldThePrefixAndTheNetAfterIt) {
  // Luminances 1, 2, 3, ...: every sum is an integer, exact in float.
  LensNets nets;
  for (uint32_t n = 1; n <= 600; ++n) {
    nets.add(n - 1, float(n));
    const uint32_t p = LensNets::net_size(n);
    const auto sum = [](uint32_t from, uint32_t to) { return double(to) * (to + 1) / 2 - double(from) * (from + 1) / 2; };
    if (n < 2) {
      EXPECT_EQ(p, 0u);
      continue;
    }
    ASSERT_LE(2 * p, n);
    ASSERT_GT(4 * p, n);
    EXPECT_EQ(p & (p - 1), 0u) << n;
    EXPECT_EQ(double(nets.a), sum(0, p)) << n;
    EXPECT_EQ(double(nets.b), sum(p, 2 * p)) << n;
    EXPECT_EQ(double(nets.c), sum(2 * p, n)) << n;
  }
}

// Image samples of n lens samples each on the renderer's lens sequence (one Owen scramble, a
// random toroidal shift per sample), all integrating `f` over the lens square, tallied as the
// renderer tallies them. Returns the tally and, through `mean_variance`, the variance of the
// samples' means: the true error of an n-point estimate, measured by brute force.
template <class F>
NoiseTally tally_lens_estimates(const F& f, uint32_t n, int samples, double& mean_variance, uint64_t scramble = 99) {
  const uint32_t seed_x = sobol_dimension_seed(2, scramble), seed_y = sobol_dimension_seed(3, scramble);
  Rng rng(11, 12);
  NoiseTally tally;
  double s1 = 0.0, s2 = 0.0;
  for (int i = 0; i < samples; ++i) {
    const float ox = rng.next_float(), oy = rng.next_float();
    LensNets nets;
    double sum = 0.0, sq = 0.0;
    for (uint32_t l = 0; l < n; ++l) {
      const float ux = sobol_owen_seeded(l, 2, seed_x) + ox, uy = sobol_owen_seeded(l, 3, seed_y) + oy;
      const float y = f(ux - std::floor(ux), uy - std::floor(uy));
      sum += y;
      sq += double(y) * y;
      nets.add(l, y);
    }
    tally.add(n, sum, sq);
    tally.add_nets(n, nets);
    s1 += sum / n;
    s2 += (sum / n) * (sum / n);
  }
  mean_variance = s2 / samples - (s1 / samples) * (s1 / samples);
  return tally;
}

TEST(NoiseTally, NetsReadIndependentNoiseAsTheVarianceOfOnePath) {
  // Light-sampling noise: independent of the lens point, so no stratum resolves it.
  Rng noise(3, 4);
  for (uint32_t n : {2u, 5u, 16u, 40u}) {
    double mean_variance = 0.0;
    const NoiseTally t = tally_lens_estimates([&](float, float) { return noise.next_float() < 0.2f ? 5.0f : 0.0f; }, n,
                                              20000, mean_variance);
    EXPECT_NEAR(t.relative_net_variance(), t.relative_variance(), 0.08 * t.relative_variance()) << n;
    EXPECT_DOUBLE_EQ(t.nets, 20000.0);
  }
}

TEST(NoiseTally, NetsSeeTheStratificationOfALensIntegrandAndRarelyReadBelowItsError) {
  // A defocused edge (a step across the aperture) and a blurred texture (a smooth bump): the lens
  // samples' strata resolve both, so the error of an n-point estimate is far below the variance
  // of one path over n. The nets must see that, without reading the error low, which would give
  // a sample fewer lens samples than its error needs. With one scramble for the render, that
  // holds only on the whole: over 40 scramble seeds, the reading's median is above the error, a
  // few seeds read it lower, and the floor keeps every one within four times of it.
  const auto edge = [](float x, float y) { return x + 0.3f * y < 0.55f ? 2.0f : 0.2f; };
  const auto bump = [](float x, float y) {
    return 0.2f + 2.0f * std::exp(-((x - 0.4f) * (x - 0.4f) + (y - 0.62f) * (y - 0.62f)) / 0.06f);
  };
  for (uint32_t n : {8u, 32u}) {
    for (int which = 0; which < 2; ++which) {
      std::vector<double> ratio;  // the nets' reading over the true error, per scramble
      double net_sum = 0.0, path_sum = 0.0, error_sum = 0.0;
      for (uint64_t scramble = 1; scramble <= 40; ++scramble) {
        double mean_variance = 0.0;
        const NoiseTally t = which ? tally_lens_estimates(bump, n, 1500, mean_variance, scramble)
                                   : tally_lens_estimates(edge, n, 1500, mean_variance, scramble);
        const double mean = t.sum / t.count, norm = mean * mean + 0.01;
        const double error = mean_variance / norm * n;  // of an n-point estimate, times n, relative
        error_sum += error;
        ratio.push_back(t.relative_net_variance() / error);
        EXPECT_GE(t.relative_stratified_variance(), 0.25 * error) << n << " " << which << " scramble " << scramble;
        net_sum += t.relative_net_variance();
        path_sum += t.relative_variance();
      }
      std::sort(ratio.begin(), ratio.end());
      // Measured over the 40 scrambles: the reading's median 1.96-4.4 times the error, its least
      // 0.37-1.25 times; the nets 0.54-0.61 of the path's variance at n = 8 (nets of 4), 0.17-0.28
      // at n = 32 (nets of 16); the true error times n 0.035-0.27 of the path's variance.
      EXPECT_GT(ratio[ratio.size() / 2], 1.5) << n << " " << which;
      EXPECT_LT(net_sum, (n >= 32 ? 0.35 : 0.75) * path_sum) << n << " " << which;
      EXPECT_LT(error_sum, 0.4 * path_sum) << n << " " << which;  // the stratification is real
    }
  }
}

TEST(NoiseTally, NetsMergeAndNeedEnoughSamplesBeforeTheyAreTrusted) {
  // Independent noise of variance 1 about a mean of 1 (relative: 1 / 1.01): samples of 4 lens
  // samples, values 1 +- 1 in an order whose nets differ.
  NoiseTally few, more;
  const auto add = [](NoiseTally& t, int samples) {
    for (int i = 0; i < samples; ++i) {
      LensNets nets;
      const float y[4] = {0.0f, 2.0f, 2.0f, 0.0f};  // nets [0, 2) and [2, 4): means 1 and 1
      double sum = 0.0, sq = 0.0;
      for (uint32_t l = 0; l < 4; ++l) {
        nets.add(l, y[l]);
        sum += y[l];
        sq += y[l] * y[l];
      }
      t.add(4, sum, sq);
      t.add_nets(4, nets);
    }
  };
  add(few, int(NoiseTally::kTrustedNets) - 1);
  // Too few: the path's variance (4 / 3 per path, over 1.01).
  EXPECT_NEAR(few.relative_stratified_variance(), (4.0 / 3.0) / 1.01, 1e-9);
  EXPECT_DOUBLE_EQ(few.relative_net_variance(), 0.0);  // the nets agree exactly
  add(more, 1);
  more.add(few);
  EXPECT_DOUBLE_EQ(more.nets, NoiseTally::kTrustedNets);
  // Enough, and the nets read 0: the floor, a quarter of the path's.
  EXPECT_NEAR(more.relative_stratified_variance(), 0.25 * (4.0 / 3.0) / 1.01, 1e-9);
}

}  // namespace
}  // namespace fdof
