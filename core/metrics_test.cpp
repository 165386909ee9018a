#include "core/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace fdof {
namespace {

Image random_image(int w, int h, int channels, uint32_t seed, float lo = 0.0f, float hi = 1.0f) {
  Image img(w, h, channels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  for (float& v : img.pixels) v = u(rng);
  return img;
}

// SSIM straight from Wang et al.'s definition: a 2D 11 x 11 Gaussian window (sigma 1.5) at
// every position where it fits, the SSIM formula on its weighted moments, averaged.
double brute_force_ssim(const Image& a, const Image& b, int c, double peak) {
  double w[11][11], total = 0.0;
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) total += w[j][i] = std::exp(-((i - 5) * (i - 5) + (j - 5) * (j - 5)) / (2 * 1.5 * 1.5));
  const double c1 = std::pow(0.01 * peak, 2), c2 = std::pow(0.03 * peak, 2);
  double sum = 0.0;
  int count = 0;
  for (int y = 5; y + 5 < a.height; ++y)
    for (int x = 5; x + 5 < a.width; ++x) {
      double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
      for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
          const double k = w[j][i] / total, p = a.at(x + i - 5, y + j - 5, c), q = b.at(x + i - 5, y + j - 5, c);
          mx += k * p, my += k * q, sxx += k * p * p, syy += k * q * q, sxy += k * p * q;
        }
      const double vx = sxx - mx * mx, vy = syy - my * my, cxy = sxy - mx * my;
      sum += (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++count;
    }
  return sum / count;
}

TEST(Metrics, RelativeMseRmseAndPsnrFollowTheirFormulas) {
  Image x(2, 1, 3, 1.0f), y(2, 1, 3, 1.0f);
  x.at(0, 0, 0) = 1.1f;  // one of six values off by 0.1
  EXPECT_NEAR(relative_mse(x, y), (0.01 / 1.01) / 6.0, 1e-7);
  EXPECT_NEAR(rmse(x, y), std::sqrt(0.01 / 6.0), 1e-7);
  EXPECT_DOUBLE_EQ(psnr(x, y), 99.0);  // clamped to [0, 1]: no visible difference
}

TEST(Metrics, SsimOfAnImageWithItselfIsOne) {
  const Image a = random_image(40, 30, 4, 1, 0.0f, 3.0f);
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(ssim_channel(a, a, c), 1.0, 1e-12);
}

TEST(Metrics, SsimOfConstantImagesIsTheLuminanceTerm) {
  // No variance: SSIM = (2ab + C1) / (a^2 + b^2 + C1).
  const double a = 0.3, b = 0.5, c1 = 1e-4;
  EXPECT_NEAR(ssim_channel(Image(32, 24, 3, float(a)), Image(32, 24, 3, float(b)), 1),
              (2 * a * b + c1) / (a * a + b * b + c1), 1e-6);
}

TEST(Metrics, SsimWithAConstantOffsetMatchesItsAnalyticForm) {
  // y = x + d: equal variances and covariance = variance, so each window's SSIM is the
  // luminance term of its local mean mu, (2 mu (mu + d) + C1) / (mu^2 + (mu + d)^2 + C1);
  // with x uniform in [0, 1] the local means are near 0.5.
  const Image x = random_image(48, 40, 3, 7);
  Image y = x;
  const double d = 0.2;
  for (float& v : y.pixels) v += float(d);
  const double got = ssim_channel(y, x, 0);
  EXPECT_NEAR(got, brute_force_ssim(y, x, 0, 1.0), 1e-9);
  const double mu = 0.5, c1 = 1e-4;
  EXPECT_NEAR(got, (2 * mu * (mu + d) + c1) / (mu * mu + (mu + d) * (mu + d) + c1), 5e-3);
  EXPECT_LT(got, 1.0);
}

TEST(Metrics, SsimMatchesTheDirectWindowedDefinitionOnNoise) {
  const Image x = random_image(37, 29, 3, 3);
  Image y = random_image(37, 29, 3, 4);
  for (size_t i = 0; i < y.pixels.size(); ++i) y.pixels[i] = 0.7f * x.pixels[i] + 0.3f * y.pixels[i];
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(ssim_channel(y, x, c), brute_force_ssim(y, x, c, 1.0), 1e-9);
  // Independent noise has (almost) no structure in common.
  EXPECT_LT(std::abs(ssim_channel(random_image(37, 29, 3, 5), x, 0)), 0.1);
}

TEST(Metrics, DisplaySsimClampsAndEncodes) {
  // Above 1 both clamp to white: no visible difference.
  EXPECT_NEAR(ssim(Image(20, 20, 3, 2.0f), Image(20, 20, 3, 5.0f)), 1.0, 1e-12);
  // A constant pair in display space: the luminance term of the sRGB-encoded values.
  const double a = 0.2140, b = 0.0;  // sRGB(0.0377) ~ 0.2140
  const double got = ssim(Image(20, 20, 3, 0.0377f), Image(20, 20, 3, 0.0f));
  EXPECT_NEAR(got, (2 * a * b + 1e-4) / (a * a + b * b + 1e-4), 1e-3);
}

}  // namespace
}  // namespace fdof
