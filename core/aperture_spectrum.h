// Power transfer functions |a_hat|^2 of the aperture, normalised to 1 at frequency 0.
// A disk of diameter A: (2 J1(x) / x)^2 with x = pi A u; a regular polygon: the Fourier slice of
// its indicator along the frequency's direction, exact (the projection of a convex polygon is
// piecewise linear, and so has a closed-form transform).
#pragma once
#include <vector>

namespace fdof {

// Bessel function of the first kind, order 1 (Abramowitz & Stegun 9.4.4 and 9.4.6, |error| < 1e-7).
double bessel_j1(double x);

// (2 J1(x) / x)^2, 1 at x = 0.
double jinc_squared(double x);

struct ApertureSpectrum {
  int blades = 0;               // 0 = disk
  double rotation = 0.0;        // radians
  double diameter = 0.0;        // metres (the circumscribed circle for a polygon)
  std::vector<double> vx, vy;   // polygon vertices, metres
  double area = 0.0;            // m^2
};
ApertureSpectrum make_aperture_spectrum(double diameter, int blades, double rotation_radians);

// |a_hat(u)|^2 at spatial frequency u cycles per metre (across the aperture plane) in direction
// `angle` radians; for the disk the angle does not matter.
double aperture_power(const ApertureSpectrum& aperture, double u, double angle);

}  // namespace fdof
