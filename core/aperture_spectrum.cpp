#include "core/aperture_spectrum.h"

#include <algorithm>
#include <cmath>
#include <complex>

namespace fdof {

double bessel_j1(double x) {
  const double ax = std::abs(x);
  if (ax < 8.0) {
    const double y = x * x;
    const double n = x * (72362614232.0 + y * (-7895059235.0 + y * (242396853.1 + y * (-2972611.439 + y * (15704.48260 + y * (-30.16036606))))));
    const double d = 144725228442.0 + y * (2300535178.0 + y * (18583304.74 + y * (99447.43394 + y * (376.9991397 + y))));
    return n / d;
  }
  const double z = 8.0 / ax, y = z * z, xx = ax - 2.356194491;
  const double p = 1.0 + y * (0.183105e-2 + y * (-0.3516396496e-4 + y * (0.2457520174e-5 + y * (-0.240337019e-6))));
  const double q = 0.04687499995 + y * (-0.2002690873e-3 + y * (0.8449199096e-5 + y * (-0.88228987e-6 + y * 0.105787412e-6)));
  const double r = std::sqrt(0.636619772 / ax) * (std::cos(xx) * p - z * std::sin(xx) * q);
  return x < 0.0 ? -r : r;
}

double jinc_squared(double x) {
  if (std::abs(x) < 1e-6) return 1.0;
  const double j = 2.0 * bessel_j1(x) / x;
  return j * j;
}

ApertureSpectrum make_aperture_spectrum(double diameter, int blades, double rotation_radians) {
  ApertureSpectrum a;
  a.blades = blades >= 3 ? blades : 0;
  a.rotation = rotation_radians;
  a.diameter = diameter;
  const double r = 0.5 * diameter;
  if (a.blades) {
    for (int k = 0; k < a.blades; ++k) {
      const double t = rotation_radians + 2.0 * M_PI * k / a.blades;
      a.vx.push_back(r * std::cos(t));
      a.vy.push_back(r * std::sin(t));
    }
    a.area = 0.5 * a.blades * r * r * std::sin(2.0 * M_PI / a.blades);
  } else {
    a.area = M_PI * r * r;
  }
  return a;
}

double aperture_power(const ApertureSpectrum& a, double u, double angle) {
  u = std::abs(u);
  if (!(a.diameter > 0.0) || u * a.diameter < 1e-9) return 1.0;
  if (!a.blades) return jinc_squared(M_PI * a.diameter * u);
  // Fourier slice: the 2D transform along direction (cos, sin) is the 1D transform of the
  // polygon's projection g(t) (the chord length at t). g is piecewise linear with breakpoints
  // at the projected vertices, so g'' is a sum of Diracs c_k at t_k and
  // G(u) = -sum c_k exp(-2 pi i u t_k) / (2 pi u)^2.
  const double c = std::cos(angle), s = std::sin(angle);
  const int n = a.blades;
  std::vector<double> t(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) t[size_t(k)] = a.vx[size_t(k)] * c + a.vy[size_t(k)] * s;
  std::vector<double> ts = t;
  std::sort(ts.begin(), ts.end());
  // Chord length at each breakpoint: for a convex polygon, the width of its intersection with the
  // line {x : x.d = t}, from the edges crossing it.
  auto chord = [&](double tt) {
    double lo = 1e300, hi = -1e300;
    for (int k = 0; k < n; ++k) {
      const int j = (k + 1) % n;
      const double t0 = t[size_t(k)], t1 = t[size_t(j)];
      if ((tt < std::min(t0, t1)) || (tt > std::max(t0, t1))) continue;
      const double f = std::abs(t1 - t0) < 1e-15 ? 0.0 : (tt - t0) / (t1 - t0);
      // Coordinate along the perpendicular (-s, c).
      const double p0 = -a.vx[size_t(k)] * s + a.vy[size_t(k)] * c;
      const double p1 = -a.vx[size_t(j)] * s + a.vy[size_t(j)] * c;
      const double p = p0 + f * (p1 - p0);
      lo = std::min(lo, p);
      hi = std::max(hi, p);
      if (std::abs(t1 - t0) < 1e-15) {
        lo = std::min(lo, std::min(p0, p1));
        hi = std::max(hi, std::max(p0, p1));
      }
    }
    return hi > lo ? hi - lo : 0.0;
  };
  std::vector<double> g(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) g[size_t(k)] = chord(ts[size_t(k)]);
  std::complex<double> sum(0.0, 0.0);
  for (int k = 0; k < n; ++k) {
    const double left = k > 0 && ts[size_t(k)] - ts[size_t(k - 1)] > 1e-15
                            ? (g[size_t(k)] - g[size_t(k - 1)]) / (ts[size_t(k)] - ts[size_t(k - 1)]) : 0.0;
    const double right = k + 1 < n && ts[size_t(k + 1)] - ts[size_t(k)] > 1e-15
                             ? (g[size_t(k + 1)] - g[size_t(k)]) / (ts[size_t(k + 1)] - ts[size_t(k)]) : 0.0;
    const double jump = right - left;
    sum += jump * std::exp(std::complex<double>(0.0, -2.0 * M_PI * u * ts[size_t(k)]));
  }
  const double w = 2.0 * M_PI * u;
  const double mag = std::abs(sum) / (w * w) / a.area;
  // Near u = 0 the closed form cancels badly; the transform is 1 - O(u^2) there anyway.
  if (u * a.diameter < 1e-3) return 1.0;
  return std::min(mag * mag, 1.0);
}

}  // namespace fdof
