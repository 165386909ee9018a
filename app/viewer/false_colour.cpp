#include "app/viewer/false_colour.h"

#include <algorithm>
#include <climits>
#include <cmath>

namespace fdof::view {

std::array<float, 3> false_colour(float t) {
  // Turbo colour map, polynomial approximation (Google AI blog, 2019).
  const double x = std::clamp(double(t), 0.0, 1.0);
  const double x2 = x * x, x3 = x2 * x, x4 = x2 * x2, x5 = x4 * x;
  const double r = 0.13572138 + 4.61539260 * x - 42.66032258 * x2 + 132.13108234 * x3 - 152.94239396 * x4 + 59.28637943 * x5;
  const double g = 0.09140261 + 2.19418839 * x + 4.84296658 * x2 - 14.18503333 * x3 + 4.27729857 * x4 + 2.82956604 * x5;
  const double b = 0.10667330 + 12.64194608 * x - 60.58204836 * x2 + 110.36276771 * x3 - 89.90310912 * x4 + 27.34824973 * x5;
  return {float(std::clamp(r, 0.0, 1.0)), float(std::clamp(g, 0.0, 1.0)), float(std::clamp(b, 0.0, 1.0))};
}

ColourMatch match_false_colour(const unsigned char rgb[3]) {
  ColourMatch best{0.0f, INT_MAX};
  for (int i = 0; i < 256; ++i) {
    const std::array<float, 3> c = false_colour(float(i) / 255.0f);
    int d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const int d = int(std::lround(c[size_t(k)] * 255.0f)) - int(rgb[k]);
      d2 += d * d;
    }
    if (d2 < best.distance2) best = {float(i) / 255.0f, d2};
  }
  return best;
}

}  // namespace fdof::view
