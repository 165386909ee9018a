#include "app/viewer/reference.h"

#include <algorithm>
#include <cmath>

#include "app/viewer/views.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/material.h"

namespace fdof::view {

Image read_reference(const std::string& path, int width, int height) {
  Image rgb = read_reference_rgb("reference", path, width, height);
  // A NaN or infinite texel would make every error NaN: it counts as black.
  for (float& v : rgb.pixels)
    if (!std::isfinite(v)) v = 0.0f;
  return rgb;
}


ReferenceErrors compare_to_reference(const Image& beauty, const Image& reference) {
  ReferenceErrors out;
  const int w = reference.width, h = reference.height;
  if (beauty.width != w || beauty.height != h || beauty.channels < 3) return out;
  Image difference(w, h, 1), relative(w, h, 1);
  double sum = 0.0;
  for (size_t i = 0; i < reference.pixel_count(); ++i) {
    glm::vec3 x(0.0f), y(0.0f);
    double e = 0.0;
    for (int c = 0; c < 3; ++c) {
      x[c] = beauty.pixels[i * size_t(beauty.channels) + size_t(c)];
      y[c] = reference.pixels[i * 3 + size_t(c)];
      const double d = double(x[c]) - double(y[c]);
      e += d * d / (double(y[c]) * double(y[c]) + 0.01);
    }
    difference.pixels[i] = std::abs(luminance(x) - luminance(y));
    relative.pixels[i] = float(e / 3.0);
    sum += e;
  }
  out.relmse = sum / (3.0 * double(reference.pixel_count()));
  out.difference = make_layer(std::move(difference), layer_log_scale("difference"));
  out.relative = make_layer(std::move(relative), layer_log_scale("relerror"));
  return out;
}

void ErrorHistory::add(uint64_t g, double s, double e) {
  if (g != generation) {
    generation = g;
    seconds.clear();
    error.clear();
  }
  if (!std::isfinite(e)) return;
  seconds.push_back(float(s));
  error.push_back(float(e));
}

}  // namespace fdof::view
