// A reference image loaded in the viewer: the render's error against it, as two maps (absolute
// difference of luminance, per-pixel relative squared error) and relMSE over time. No GL.
#pragma once
#include <string>
#include <vector>

#include "app/viewer/render_session.h"

namespace fdof::view {

// The lens and light transport a reference was rendered with, from its header (fdof's renders
// write them); negative where the header does not say.
struct ReferenceSettings {
  float focus_distance = -1.0f;     // metres
  float aperture_diameter = -1.0f;  // metres
  int blades = -1;                  // 0: a disk
  float blade_rotation = 0.0f;      // degrees (where blades > 0)
  int bounces = -1;
};

// read_reference_rgb (core/exr_io.h) with non-finite values as black; `settings` from its header.
Image read_reference(const std::string& path, int width, int height, ReferenceSettings* settings = nullptr);

// "" where the reference was made with the lens (focus, aperture, blades and their rotation) and
// bounces of `render` (to 0.1%), or where its header does not say; else what differs, for the
// status: the error then measures the change. Through a pinhole the focus does not matter.
std::string reference_mismatch(const ReferenceSettings& reference, const RenderMetadata& render);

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
