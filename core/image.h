// A float image with named channels, stored planar-interleaved: pixel (x, y) channel c is
// pixels[(y * width + x) * channels + c]. Pixel (0, 0) is the top-left.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace fdof {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;

  Image() = default;
  Image(int w, int h, int c, float value = 0.0f)
      : width(w), height(h), channels(c), pixels(size_t(w) * size_t(h) * size_t(c), value) {}
  float& at(int x, int y, int c) { return pixels[(size_t(y) * width + x) * channels + c]; }
  float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels + c]; }
  size_t pixel_count() const { return size_t(width) * size_t(height); }
};

}  // namespace fdof
