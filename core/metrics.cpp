#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fdof {
namespace {
template <class F>
double mean_over_rgb(const Image& a, const Image& b, F&& f) {
  if (a.width != b.width || a.height != b.height || a.channels < 3 || b.channels < 3)
    throw std::invalid_argument("image metrics need two RGB images of the same size");
  double sum = 0.0;
  for (size_t p = 0; p < a.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c) sum += f(double(a.pixels[p * a.channels + c]), double(b.pixels[p * b.channels + c]));
  return a.pixel_count() ? sum / double(3 * a.pixel_count()) : 0.0;
}
}  // namespace

double relative_mse(const Image& image, const Image& reference) {
  return mean_over_rgb(image, reference, [](double x, double y) { return (x - y) * (x - y) / (y * y + 0.01); });
}

double rmse(const Image& image, const Image& reference) {
  return std::sqrt(mean_over_rgb(image, reference, [](double x, double y) { return (x - y) * (x - y); }));
}

double psnr(const Image& image, const Image& reference) {
  const double mse = mean_over_rgb(image, reference, [](double x, double y) {
    const double d = std::clamp(x, 0.0, 1.0) - std::clamp(y, 0.0, 1.0);
    return d * d;
  });
  return mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : 99.0;
}

}  // namespace fdof
