// Checks on the viewer's screenshots, for the tests that drive it under Xvfb. Screenshots show
// the image at the viewer's fit zoom (the window 1280x720, the panel kPanelWidth wide).
//
//   fdof_screenshot_check band BEFORE.png FOCUS_BEFORE AFTER.png FOCUS_AFTER DEPTH.exr
//     Reads the density view back out of two screenshots and checks that its in-focus band
//     followed the focus: where the depth is near the focus, the analysis predicts sharp
//     detail, so the density view is hotter there than at the depth of the other focus.
//     DEPTH.exr is an export of that image (its Z layer).
//   fdof_screenshot_check overlay PLAIN.png OVERLAY.png MIN_DOTS
//     The sample overlay is drawn: at least MIN_DOTS image-area pixels changed from PLAIN to
//     OVERLAY, and nearly all of them took a colour of the false-colour map (dots are coloured
//     by their lens count).
//   fdof_screenshot_check beauty SHOT.png EXPORT.exr
//     The beauty view (exposure 0, clamped) shows the exported image: at 98% of its pixels or
//     more, the screenshot's colour is the EXR's R, G, B clamped and sRGB-encoded, to within
//     3 of 255 per channel.
//   fdof_screenshot_check image-area-differs A.png B.png
//     Prints how many image-area pixels (right of the panel) differ between two screenshots, and
//     exits 0 if any does, 1 if none.
//   fdof_screenshot_check depth-at EXPORT.exr X Y
//     Prints the Z layer at image pixel X, Y.
//   fdof_screenshot_check layer-range EXPORT.exr CHANNEL
//     Prints the smallest and largest finite value of a channel (e.g. lens_spp.Y) and the
//     number of values that are NaN or infinite.
//
// Exit 0 when the check holds, 1 when it does not, 2 on bad input.
#include <stb/stb_image.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "app/viewer/false_colour.h"
#include "app/viewer/views.h"
#include "core/exr_io.h"

namespace {

using fdof::view::ImageViewport;

constexpr float kPanelWidth = 340.0f;   // window pixels, as app/viewer/ui.h
constexpr float kBandHalfWidth = 0.15f; // |ln(depth / focus)| below this is "at the focus"
constexpr int kMaxColourDistance2 = 48; // 8-bit RGB distance^2 from the nearest colour-map entry

struct Screenshot {
  int width = 0, height = 0;
  unsigned char* rgb = nullptr;
};

Screenshot load(const char* path) {
  Screenshot s;
  int channels = 0;
  s.rgb = stbi_load(path, &s.width, &s.height, &channels, 3);
  if (!s.rgb) {
    std::fprintf(stderr, "%s: cannot read the PNG: %s\n", path, stbi_failure_reason());
    std::exit(2);
  }
  return s;
}

// Mean colour-map position of the density view over the pixels at each focus' depth.
struct BandMeans {
  double at_before = 0.0, at_after = 0.0;
  long count_before = 0, count_after = 0;
};

BandMeans band_means(const Screenshot& shot, const fdof::ExrChannel& z, int width, int height,
                     float focus_before, float focus_after) {
  ImageViewport viewport;
  viewport.fit({kPanelWidth, 0.0f}, {float(shot.width) - kPanelWidth, float(shot.height)},
               {float(width), float(height)});
  BandMeans m;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float depth = z.values[size_t(y) * size_t(width) + size_t(x)];
      if (!(depth > 0.0f) || depth > 1e30f) continue;
      const glm::vec2 w = viewport.to_window({x + 0.5f, y + 0.5f});
      const int wx = int(w.x), wy = int(w.y);
      if (wx < 0 || wy < 0 || wx >= shot.width || wy >= shot.height) continue;
      const fdof::view::ColourMatch c = fdof::view::match_false_colour(shot.rgb + 3 * (size_t(wy) * size_t(shot.width) + size_t(wx)));
      if (c.distance2 > kMaxColourDistance2) continue;
      if (std::abs(std::log(depth / focus_before)) < kBandHalfWidth) {
        m.at_before += c.t;
        ++m.count_before;
      }
      if (std::abs(std::log(depth / focus_after)) < kBandHalfWidth) {
        m.at_after += c.t;
        ++m.count_after;
      }
    }
  if (m.count_before) m.at_before /= double(m.count_before);
  if (m.count_after) m.at_after /= double(m.count_after);
  return m;
}

int print_depth_at(const char* path, int x, int y) {
  try {
    const fdof::ExrFile exr = fdof::read_exr(path);
    const fdof::ExrChannel* z = exr.find("Z");
    if (!z || x < 0 || y < 0 || x >= exr.width || y >= exr.height) {
      std::fprintf(stderr, "%s: no Z channel or pixel %d, %d outside the image\n", path, x, y);
      return 2;
    }
    std::printf("%.6g\n", double(z->values[size_t(y) * size_t(exr.width) + size_t(x)]));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}

int print_layer_range(const char* path, const char* channel) {
  try {
    const fdof::ExrFile exr = fdof::read_exr(path);
    const fdof::ExrChannel* c = exr.find(channel);
    if (!c || c->values.empty()) {
      std::fprintf(stderr, "%s: no channel %s\n", path, channel);
      return 2;
    }
    float lo = INFINITY, hi = -INFINITY;
    long non_finite = 0;
    for (float v : c->values) {
      if (!std::isfinite(v)) {
        ++non_finite;
        continue;
      }
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    std::printf("%.9g %.9g %ld\n", double(lo), double(hi), non_finite);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}

int check_beauty(const char* shot_path, const char* exr_path) {
  fdof::ExrFile exr;
  try {
    exr = fdof::read_exr(exr_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  const fdof::ExrChannel *r = exr.find("R"), *g = exr.find("G"), *b = exr.find("B");
  if (!r || !g || !b) {
    std::fprintf(stderr, "%s: no R, G, B channels\n", exr_path);
    return 2;
  }
  const Screenshot shot = load(shot_path);
  ImageViewport viewport;
  viewport.fit({kPanelWidth, 0.0f}, {float(shot.width) - kPanelWidth, float(shot.height)},
               {float(exr.width), float(exr.height)});
  const auto srgb8 = [](float v) {
    const double c = std::clamp(double(v), 0.0, 1.0);
    const double e = c < 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    return int(std::lround(255.0 * e));
  };
  long matching = 0, total = 0;
  for (int y = 0; y < exr.height; ++y)
    for (int x = 0; x < exr.width; ++x) {
      const glm::vec2 w = viewport.to_window({x + 0.5f, y + 0.5f});
      const int wx = int(w.x), wy = int(w.y);
      if (wx < 0 || wy < 0 || wx >= shot.width || wy >= shot.height) continue;
      const size_t i = size_t(y) * size_t(exr.width) + size_t(x);
      const unsigned char* p = shot.rgb + 3 * (size_t(wy) * size_t(shot.width) + size_t(wx));
      const int want[3] = {srgb8(r->values[i]), srgb8(g->values[i]), srgb8(b->values[i])};
      int d = 0;
      for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(p[k]) - want[k]));
      matching += d <= 3;
      ++total;
    }
  const bool shown = total > 0 && double(matching) >= 0.98 * double(total);
  std::printf("beauty view: %ld of %ld image pixels match the export\n%s\n", matching, total,
              shown ? "the beauty view shows the exported image" : "the beauty view does not show the exported image");
  return shown ? 0 : 1;
}

int check_overlay(const char* plain_path, const char* overlay_path, long min_dots) {
  const Screenshot plain = load(plain_path), overlay = load(overlay_path);
  if (plain.width != overlay.width || plain.height != overlay.height) {
    std::fprintf(stderr, "%s and %s differ in size\n", plain_path, overlay_path);
    return 2;
  }
  long changed = 0, coloured = 0;
  for (int y = 0; y < plain.height; ++y)
    for (int x = int(kPanelWidth); x < plain.width; ++x) {
      const size_t i = 3 * (size_t(y) * size_t(plain.width) + size_t(x));
      int d = 0;
      for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(plain.rgb[i + k]) - int(overlay.rgb[i + k])));
      if (d <= 8) continue;
      ++changed;
      if (fdof::view::match_false_colour(overlay.rgb + i).distance2 <= kMaxColourDistance2) ++coloured;
    }
  std::printf("sample overlay: %ld image-area pixels changed, %ld of them in the false-colour map\n", changed, coloured);
  const bool drawn = changed >= min_dots && double(coloured) >= 0.9 * double(changed);
  std::printf("%s\n", drawn ? "the sample overlay is drawn" : "the sample overlay is not drawn as expected");
  return drawn ? 0 : 1;
}

int check_band(char** argv) {
  const float focus_before = std::strtof(argv[2], nullptr), focus_after = std::strtof(argv[4], nullptr);
  if (!(focus_before > 0.0f) || !(focus_after > 0.0f) ||
      std::abs(std::log(focus_after / focus_before)) < 2.0f * kBandHalfWidth) {
    std::fprintf(stderr, "the focus distances %s and %s m must be positive and their bands apart\n", argv[2], argv[4]);
    return 2;
  }
  fdof::ExrFile exr;
  try {
    exr = fdof::read_exr(argv[5]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  const fdof::ExrChannel* z = exr.find("Z");
  if (!z) {
    std::fprintf(stderr, "%s: no Z channel\n", argv[5]);
    return 2;
  }
  const Screenshot before = load(argv[1]), after = load(argv[3]);
  const BandMeans b = band_means(before, *z, exr.width, exr.height, focus_before, focus_after);
  const BandMeans a = band_means(after, *z, exr.width, exr.height, focus_before, focus_after);
  std::printf("density view, mean colour-map position at the depth of focus %.3g m | %.3g m:\n"
              "  before: %.3f | %.3f (%ld | %ld px)\n  after:  %.3f | %.3f (%ld | %ld px)\n",
              double(focus_before), double(focus_after), b.at_before, b.at_after, b.count_before,
              b.count_after, a.at_before, a.at_after, a.count_before, a.count_after);
  constexpr long kMinPixels = 50;
  if (b.count_before < kMinPixels || b.count_after < kMinPixels || a.count_before < kMinPixels ||
      a.count_after < kMinPixels) {
    std::printf("too few pixels of the density view at one of the depths\n");
    return 1;
  }
  const bool moved = b.at_before > b.at_after && a.at_after > a.at_before;
  std::printf("%s\n", moved ? "the in-focus band moved with the focus" : "the in-focus band did not follow the focus");
  return moved ? 0 : 1;
}
}  // namespace

int image_area_differs(const char* a_path, const char* b_path) {
  const Screenshot a = load(a_path), b = load(b_path);
  if (a.width != b.width || a.height != b.height) {
    std::fprintf(stderr, "%s and %s differ in size\n", a_path, b_path);
    return 2;
  }
  long differ = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = int(kPanelWidth); x < a.width; ++x) {
      const size_t i = 3 * (size_t(y) * size_t(a.width) + size_t(x));
      differ += a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2];
    }
  std::printf("%ld image-area pixels differ between %s and %s\n", differ, a_path, b_path);
  return differ > 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "band" && argc == 7) return check_band(argv + 1);
  if (mode == "overlay" && argc == 5) return check_overlay(argv[2], argv[3], std::atol(argv[4]));
  if (mode == "beauty" && argc == 4) return check_beauty(argv[2], argv[3]);
  if (mode == "layer-range" && argc == 4) return print_layer_range(argv[2], argv[3]);
  if (mode == "image-area-differs" && argc == 4) return image_area_differs(argv[2], argv[3]);
  if (mode == "depth-at" && argc == 5) return print_depth_at(argv[2], std::atoi(argv[3]), std::atoi(argv[4]));
  std::fprintf(stderr, "usage: %s band BEFORE.png FOCUS_BEFORE AFTER.png FOCUS_AFTER DEPTH.exr\n"
                       "       %s overlay PLAIN.png OVERLAY.png MIN_DOTS\n       %s beauty SHOT.png EXPORT.exr\n"
                       "       %s image-area-differs A.png B.png\n"
                       "       %s depth-at EXPORT.exr X Y\n       %s layer-range EXPORT.exr CHANNEL\n",
               argv[0], argv[0], argv[0], argv[0], argv[0], argv[0]);
  return 2;
}
