#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/texture.h"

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

// Separable 'valid' Gaussian filter: out is (w - 2r) x (h - 2r).
std::vector<double> filter_valid(const std::vector<double>& in, int w, int h, const std::vector<double>& k, int r) {
  const int ow = w - 2 * r, oh = h - 2 * r;
  std::vector<double> rows(size_t(ow) * size_t(h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < ow; ++x) {
      double s = 0.0;
      for (int i = -r; i <= r; ++i) s += k[size_t(i + r)] * in[size_t(y) * w + size_t(x + r + i)];
      rows[size_t(y) * ow + x] = s;
    }
  std::vector<double> out(size_t(ow) * size_t(oh));
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x) {
      double s = 0.0;
      for (int i = -r; i <= r; ++i) s += k[size_t(i + r)] * rows[size_t(y + r + i) * ow + x];
      out[size_t(y) * ow + x] = s;
    }
  return out;
}

double ssim_planes(const std::vector<double>& x, const std::vector<double>& y, int w, int h, double peak) {
  const int r = std::max(0, std::min(5, (std::min(w, h) - 1) / 2));
  std::vector<double> k(size_t(2 * r + 1));
  double ksum = 0.0;
  for (int i = -r; i <= r; ++i) ksum += k[size_t(i + r)] = std::exp(-double(i * i) / (2.0 * 1.5 * 1.5));
  for (double& v : k) v /= ksum;
  std::vector<double> xx(x.size()), yy(x.size()), xy(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    xx[i] = x[i] * x[i];
    yy[i] = y[i] * y[i];
    xy[i] = x[i] * y[i];
  }
  const auto mx = filter_valid(x, w, h, k, r), my = filter_valid(y, w, h, k, r);
  const auto sxx = filter_valid(xx, w, h, k, r), syy = filter_valid(yy, w, h, k, r), sxy = filter_valid(xy, w, h, k, r);
  const double c1 = (0.01 * peak) * (0.01 * peak), c2 = (0.03 * peak) * (0.03 * peak);
  double sum = 0.0;
  for (size_t i = 0; i < mx.size(); ++i) {
    const double vx = sxx[i] - mx[i] * mx[i], vy = syy[i] - my[i] * my[i], cxy = sxy[i] - mx[i] * my[i];
    sum += (2.0 * mx[i] * my[i] + c1) * (2.0 * cxy + c2) / ((mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2));
  }
  return mx.empty() ? 1.0 : sum / double(mx.size());
}

std::vector<double> plane(const Image& img, int channel, bool display) {
  std::vector<double> out(img.pixel_count());
  for (size_t p = 0; p < img.pixel_count(); ++p) {
    const float v = img.pixels[p * img.channels + channel];
    out[p] = display ? double(linear_to_srgb(std::clamp(std::isfinite(v) ? v : 0.0f, 0.0f, 1.0f))) : double(v);
  }
  return out;
}

void check_same_size(const Image& a, const Image& b, int channels) {
  if (a.width != b.width || a.height != b.height || a.channels < channels || b.channels < channels || a.width < 1 ||
      a.height < 1)
    throw std::invalid_argument("SSIM needs two non-empty images of the same size with the channel");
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

double ssim_channel(const Image& image, const Image& reference, int channel, double peak) {
  check_same_size(image, reference, channel + 1);
  return ssim_planes(plane(image, channel, false), plane(reference, channel, false), image.width, image.height, peak);
}

double ssim(const Image& image, const Image& reference) {
  check_same_size(image, reference, 3);
  double sum = 0.0;
  for (int c = 0; c < 3; ++c)
    sum += ssim_planes(plane(image, c, true), plane(reference, c, true), image.width, image.height, 1.0);
  return sum / 3.0;
}

}  // namespace fdof
