#include "app/viewer/reference.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "app/viewer/views.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/material.h"

namespace fdof::view {

Image read_reference(const std::string& path, int width, int height, ReferenceSettings* settings) {
  std::map<std::string, ExrAttribute> header;
  Image rgb = read_reference_rgb("reference", path, width, height, &header);
  // A NaN or infinite texel would make every error NaN: it counts as black.
  for (float& v : rgb.pixels)
    if (!std::isfinite(v)) v = 0.0f;
  if (settings) {
    *settings = ReferenceSettings();
    const auto number = [&](const char* name) -> double {
      const auto it = header.find(name);
      if (it == header.end()) return -1.0;
      if (const float* f = std::get_if<float>(&it->second)) return *f;
      if (const double* d = std::get_if<double>(&it->second)) return *d;
      if (const int* i = std::get_if<int>(&it->second)) return *i;
      return -1.0;
    };
    const double focus = number("focusDistance"), aperture = number("apertureDiameter"), bounces = number("bounces");
    const double blades = number("blades"), rotation = header.count("bladeRotation") ? number("bladeRotation") : 0.0;
    if (std::isfinite(focus) && focus > 0.0) settings->focus_distance = float(focus);
    if (std::isfinite(aperture) && aperture >= 0.0) settings->aperture_diameter = float(aperture);
    if (blades >= 0.0 && blades < 1e6) settings->blades = int(blades);
    if (std::isfinite(rotation)) settings->blade_rotation = float(rotation);
    if (bounces >= 0.0 && bounces < 1e6) settings->bounces = int(bounces);
  }
  return rgb;
}

std::string reference_mismatch(const ReferenceSettings& reference, const RenderMetadata& render) {
  const auto differs = [](float a, float b) { return std::abs(a - b) > 1e-3f * std::max(std::abs(a), std::abs(b)); };
  std::string out;
  const auto add = [&](const std::string& what) { out += (out.empty() ? "" : ", ") + what; };
  char text[96];
  // The focus matters only where there is a lens.
  const bool lens = render.aperture_diameter > 0.0f || reference.aperture_diameter > 0.0f;
  if (lens && reference.focus_distance > 0.0f && differs(reference.focus_distance, render.focus_distance)) {
    std::snprintf(text, sizeof text, "focus %.4g m", double(reference.focus_distance));
    add(text);
  }
  if (reference.aperture_diameter >= 0.0f && differs(reference.aperture_diameter, render.aperture_diameter)) {
    std::snprintf(text, sizeof text, "aperture %.3g mm", double(reference.aperture_diameter) * 1e3);
    add(text);
  }
  if (lens && reference.blades >= 0 && reference.blades != render.blades)
    add(reference.blades == 0 ? std::string("a round aperture") : std::to_string(reference.blades) + " blades");
  else if (lens && reference.blades > 0 && differs(reference.blade_rotation, render.blade_rotation)) {
    std::snprintf(text, sizeof text, "blades turned %.3g deg", double(reference.blade_rotation));
    add(text);
  }
  if (reference.bounces >= 0 && reference.bounces != render.bounces)
    add(std::to_string(reference.bounces) + (reference.bounces == 1 ? " bounce" : " bounces"));
  return out.empty() ? "" : "the reference was made at " + out + ": the error measures the difference";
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
