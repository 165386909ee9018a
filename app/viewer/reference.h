// A reference image loaded in the viewer: the render's error against it, as two maps (absolute
// difference of luminance, per-pixel relative squared error) and relMSE over time. No GL.
#pragma once
#include <string>
#include <vector>

#include "app/viewer/render_session.h"

namespace fdof::view {

// read_reference_rgb (core/exr_io.h) with non-finite values as black.
Image read_reference(const std::string& path, int width, int height);

struct ReferenceErrors {
  double relmse = 0.0;  // mean over pixels and channels of (x - y)^2 / (y^2 + 0.01)
  MapLayer difference;  // |lum(x) - lum(y)|
  MapLayer relative;    // per pixel, the mean over channels of (x - y)^2 / (y^2 + 0.01)
};
ReferenceErrors compare_to_reference(const Image& beauty_rgba, const Image& reference_rgb);

// relMSE against time for one generation, for the live plot.
struct ErrorHistory {
  uint64_t generation = 0;
  std::vector<float> seconds, error;
  void add(uint64_t generation, double seconds, double error);
};

}  // namespace fdof::view
