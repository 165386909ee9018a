#include "core/aperture_spectrum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

namespace fdof {
namespace {

TEST(ApertureSpectrum, BesselJ1KnownValues) {
  EXPECT_NEAR(bessel_j1(1.0), 0.4400505857, 1e-7);
  EXPECT_NEAR(bessel_j1(3.8317059702), 0.0, 1e-7);  // first zero
  EXPECT_NEAR(bessel_j1(10.0), 0.0434727462, 1e-7);
  EXPECT_NEAR(bessel_j1(-2.0), -0.5767248078, 1e-7);
}

TEST(ApertureSpectrum, DiskIsJincSquared) {
  const ApertureSpectrum disk = make_aperture_spectrum(0.02, 0, 0.0);
  EXPECT_DOUBLE_EQ(aperture_power(disk, 0.0, 0.0), 1.0);
  // First zero of the jinc at pi A u = 3.8317.
  EXPECT_NEAR(aperture_power(disk, 3.8317059702 / (M_PI * 0.02), 0.3), 0.0, 1e-12);
  EXPECT_NEAR(aperture_power(disk, 10.0, 0.0), jinc_squared(M_PI * 0.02 * 10.0), 1e-15);
  EXPECT_LT(aperture_power(disk, 1000.0, 0.0), 1e-3);
}

// Brute-force transform of the polygon indicator by a fine midpoint grid.
double brute_force_polygon_power(const ApertureSpectrum& a, double u, double angle) {
  const int n = 600;
  const double r = 0.5 * a.diameter, h = 2.0 * r / n;
  std::complex<double> sum(0.0, 0.0);
  double area = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = -r + (i + 0.5) * h, y = -r + (j + 0.5) * h;
      bool inside = true;
      for (int k = 0; k < a.blades && inside; ++k) {
        const int m = (k + 1) % a.blades;
        const double ex = a.vx[m] - a.vx[k], ey = a.vy[m] - a.vy[k];
        inside = ex * (y - a.vy[k]) - ey * (x - a.vx[k]) >= 0.0;
      }
      if (!inside) continue;
      area += h * h;
      sum += h * h * std::exp(std::complex<double>(0.0, -2.0 * M_PI * u * (x * std::cos(angle) + y * std::sin(angle))));
    }
  const double m = std::abs(sum) / area;
  return m * m;
}

TEST(ApertureSpectrum, PolygonMatchesBruteForceTransform) {
  for (int blades : {3, 5, 6}) {
    const ApertureSpectrum a = make_aperture_spectrum(0.02, blades, 0.3);
    EXPECT_NEAR(a.area, 0.5 * blades * 1e-4 * std::sin(2.0 * M_PI / blades), 1e-12);
    for (double u : {10.0, 40.0, 90.0})
      for (double angle : {0.0, 0.7, 2.0}) {
        const double exact = aperture_power(a, u, angle);
        EXPECT_NEAR(exact, brute_force_polygon_power(a, u, angle), 2e-3) << blades << " " << u << " " << angle;
      }
  }
}

TEST(ApertureSpectrum, PolygonApproachesTheDiskWithManyBlades) {
  const ApertureSpectrum disk = make_aperture_spectrum(0.02, 0, 0.0);
  const ApertureSpectrum poly = make_aperture_spectrum(0.02, 48, 0.0);
  for (double u : {5.0, 30.0, 60.0}) EXPECT_NEAR(aperture_power(poly, u, 0.4), aperture_power(disk, u, 0.0), 0.01);
}

}  // namespace
}  // namespace fdof
