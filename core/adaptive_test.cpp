#include "core/adaptive.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace fdof
