// What the viewer can show and where on the window: the list of views (a later analysis-map
// issue appends to it) and the zoom/pan mapping between window and image pixels. No GL.
#pragma once
#include <glm/glm.hpp>
#include <string_view>

#include "core/method.h"

namespace fdof::view {

enum class ViewKind {
  colour,  // linear RGB: exposure, then sRGB encoding or a tone map
  scalar,  // one channel in false colour with a legend
};

struct ViewInfo {
  const char* name;     // also the script's `view NAME`
  const char* layer;    // the uploaded image layer it samples
  ViewKind kind;
  bool log_scale;       // scalar views: colour by log(value)
  const char* unit;     // scalar views: legend unit
  const char* tooltip;
};

inline constexpr ViewInfo kViews[] = {
    {"beauty", "beauty", ViewKind::colour, false, "",
     "The render: linear radiance times 2^exposure, sRGB-encoded (or tone-mapped)."},
    {"depth", "depth", ViewKind::scalar, true, "m",
     "Depth along the view axis of the surface seen through the lens centre, in false colour on a "
     "log scale between the nearest and farthest surface; grey = no surface. Click to focus on a "
     "surface; drag up or down to move the focus farther or nearer."},
    {"coc", "coc", ViewKind::scalar, true, "px",
     "Circle-of-confusion diameter in pixels (method fourier: the analysis' map)."},
    {"bandwidth", "bandwidth", ViewKind::scalar, true, "cycles/px",
     "Image-space bandwidth: the 98th percentile of the predicted spectrum, cycles per pixel (fourier)."},
    {"density", "density", ViewKind::scalar, true, "samples/px",
     "Image sample density rho of Eq. 5, samples per pixel, clamped to [rho_min, N_s] (fourier)."},
    {"lens", "lens_spp", ViewKind::scalar, true, "samples",
     "Lens samples per image sample n_l of Eq. 6 at the target error, clamped to [1, N_l] (fourier): the\n"
     "analysis's plan. The render adds lens samples where it measures light-sampling noise (a pinhole\n"
     "too); the sample overlay shows what each image sample got."},
    {"variance", "lens_variance", ViewKind::scalar, true, "rel.",
     "Lens variance sigma^2: the predicted variance of the radiance over the lens, relative to the pixel's\n"
     "(L^2 + 0.01), which Eq. 6 turns into the lens samples n_l (fourier)."},
    {"occlusion", "occlusion", ViewKind::scalar, false, "occluders",
     "Occluders found for the pixel from depth discontinuities (0 = none) (fourier)."},
    {"samples", "samples", ViewKind::scalar, false, "samples/px",
     "Image samples placed in each pixel so far (fourier): the progressive passes fill it in.\n"
     "Linear from 0, so that a pixel of one sample is told from an empty one."},
    {"rays", "rays", ViewKind::scalar, true, "rays/px",
     "Primary rays traced so far for the image samples in each pixel (fourier): where the render spent\n"
     "its rays, the lens samples of Eq. 6 and those the measured noise added. Grey = none."},
    {"difference", "difference", ViewKind::scalar, true, "luminance",
     "With a reference loaded: |luminance of the render - luminance of the reference|."},
    {"relerror", "relerror", ViewKind::scalar, true, "",
     "With a reference loaded: per pixel, the mean over R, G, B of (x - y)^2 / (y^2 + 0.01), whose image "
     "mean is the relMSE."},
};
inline constexpr int kViewCount = int(sizeof(kViews) / sizeof(kViews[0]));

// The methods the viewer renders progressively.
inline bool viewer_supports(Method m) { return m == Method::stratified || m == Method::fourier; }

// Whether the view that shows `layer` colours it on a log scale (false if none shows it).
inline bool layer_log_scale(std::string_view layer) {
  for (const ViewInfo& v : kViews)
    if (layer == v.layer) return v.log_scale;
  return false;
}

// Index into kViews, or -1.
inline int find_view(std::string_view name) {
  for (int i = 0; i < kViewCount; ++i)
    if (name == kViews[i].name) return i;
  return -1;
}

// Where the image sits on the window: window = offset + zoom * image (both in window pixels,
// origin top-left, +y down, like image pixels).
struct ImageViewport {
  float zoom = 1.0f;              // window pixels per image pixel
  glm::vec2 offset{0.0f};         // window position of the image's top-left corner

  glm::vec2 to_image(glm::vec2 window) const { return (window - offset) / zoom; }
  glm::vec2 to_window(glm::vec2 image) const { return offset + image * zoom; }
  // Zooms by `factor` keeping the image point under `window_anchor` in place.
  void zoom_about(glm::vec2 window_anchor, float factor) {
    const glm::vec2 image = to_image(window_anchor);
    zoom *= factor;
    offset = window_anchor - image * zoom;
  }
  // Largest zoom that shows the whole image inside the area, centred.
  void fit(glm::vec2 area_min, glm::vec2 area_size, glm::vec2 image_size) {
    zoom = glm::min(area_size.x / image_size.x, area_size.y / image_size.y);
    centre(area_min, area_size, image_size);
  }
  void one_to_one(glm::vec2 area_min, glm::vec2 area_size, glm::vec2 image_size) {
    zoom = 1.0f;
    centre(area_min, area_size, image_size);
  }
  void centre(glm::vec2 area_min, glm::vec2 area_size, glm::vec2 image_size) {
    offset = glm::floor(area_min + 0.5f * (area_size - image_size * zoom));
  }
};

}  // namespace fdof::view
