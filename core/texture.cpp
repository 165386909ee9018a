#include "core/texture.h"

#include <stb/stb_image.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>

#include "core/loaders.h"
#include "core/material.h"

namespace fdof {
namespace {

// Brings a coordinate into one period of its wrap mode before it is turned into an integer,
// so that huge (or non-finite) uvs cannot overflow the texel arithmetic; the texel addressed
// is the same one the unreduced coordinate would address.
inline float reduce_coordinate(float u, TextureWrap wrap) {
  if (!std::isfinite(u)) return 0.0f;
  switch (wrap) {
    case TextureWrap::repeat:
      return u - std::floor(u);  // [0, 1]
    case TextureWrap::mirrored_repeat:
      return u - 2.0f * std::floor(0.5f * u);  // [0, 2]
    case TextureWrap::clamp_to_edge:
    default:
      return std::clamp(u, 0.0f, 1.0f);
  }
}

// Texel index after reduce_coordinate: i lies in [-1, 2n] for every mode.
inline int wrap_index(int i, int n, TextureWrap wrap) {
  switch (wrap) {
    case TextureWrap::repeat:
      if (i < 0) i += n;
      if (i >= n) i -= n;
      break;
    case TextureWrap::mirrored_repeat:
      if (i < 0) i = -1 - i;
      if (i >= 2 * n) i -= 2 * n;
      if (i >= n) i = 2 * n - 1 - i;
      break;
    case TextureWrap::clamp_to_edge:
    default:
      break;
  }
  // Rounding in reduce_coordinate can land one texel outside; never read out of bounds.
  return std::clamp(i, 0, n - 1);
}

const std::array<float, 256>& srgb8_table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = srgb_to_linear(float(i) / 255.0f);
    return t;
  }();
  return table;
}

const std::array<float, 256>& linear8_table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = float(i) / 255.0f;
    return t;
  }();
  return table;
}

// Texel readers for the two storage forms, so that one filtering body serves both.
struct FloatTexels {
  const glm::vec4* texels;
  glm::vec4 operator()(size_t i) const { return texels[i]; }
};

struct ByteTexels {
  const glm::u8vec4* texels;
  const float* colour;  // srgb8_table or linear8_table
  const float* alpha;   // linear8_table
  glm::vec4 operator()(size_t i) const {
    const glm::u8vec4 t = texels[i];
    return glm::vec4(colour[t.x], colour[t.y], colour[t.z], alpha[t.w]);
  }
};

ByteTexels byte_texels(const Texture& texture) {
  return ByteTexels{texture.texels8.data(), texture.srgb8 ? srgb8_table().data() : linear8_table().data(),
                    linear8_table().data()};
}

template <class Texels>
glm::vec4 filter(const Texture& texture, glm::vec2 uv, Texels texels) {
  const int w = texture.width;
  const int h = texture.height;
  const float u = reduce_coordinate(uv.x, texture.wrap_s);
  const float v = reduce_coordinate(uv.y, texture.wrap_t);

  if (texture.mag_filter == TextureFilter::nearest) {
    const int x = wrap_index(int(std::floor(u * float(w))), w, texture.wrap_s);
    const int y = wrap_index(int(std::floor(v * float(h))), h, texture.wrap_t);
    return texels(size_t(y) * size_t(w) + size_t(x));
  }

  // Texel centres sit at (i + 0.5) / size.
  const float s = u * float(w) - 0.5f;
  const float t = v * float(h) - 0.5f;
  const float s0 = std::floor(s);
  const float t0 = std::floor(t);
  const float fs = s - s0;
  const float ft = t - t0;
  const int x0 = wrap_index(int(s0), w, texture.wrap_s);
  const int x1 = wrap_index(int(s0) + 1, w, texture.wrap_s);
  const int y0 = wrap_index(int(t0), h, texture.wrap_t);
  const int y1 = wrap_index(int(t0) + 1, h, texture.wrap_t);
  const size_t row0 = size_t(y0) * size_t(w);
  const size_t row1 = size_t(y1) * size_t(w);
  const glm::vec4 a = texels(row0 + size_t(x0)), b = texels(row0 + size_t(x1));
  const glm::vec4 c = texels(row1 + size_t(x0)), d = texels(row1 + size_t(x1));
  const glm::vec4 top = a + (b - a) * fs;
  const glm::vec4 bottom = c + (d - c) * fs;
  return top + (bottom - top) * ft;
}

}  // namespace

glm::vec4 eval_texture(const Texture& texture, glm::vec2 uv) {
  const int w = texture.width;
  const int h = texture.height;
  if (w <= 0 || h <= 0 || texture_texel_count(texture) < size_t(w) * size_t(h)) {
    return glm::vec4(1.0f, 0.0f, 1.0f, 1.0f);  // same magenta as the fallback: visibly wrong
  }
  if (!texture.texels8.empty()) return filter(texture, uv, byte_texels(texture));
  return filter(texture, uv, FloatTexels{texture.texels.data()});
}

glm::vec4 texture_texel(const Texture& texture, int x, int y) {
  return texture_texel_at(texture, size_t(y) * size_t(texture.width) + size_t(x));
}

size_t texture_texel_count(const Texture& texture) {
  return texture.texels8.empty() ? texture.texels.size() : texture.texels8.size();
}

glm::vec4 texture_texel_at(const Texture& texture, size_t index) {
  if (!texture.texels8.empty()) return byte_texels(texture)(index);
  return texture.texels[index];
}

void texture_luminance_span(const Texture& texture, size_t first, size_t count, float* out) {
  if (!texture.texels8.empty()) {
    const ByteTexels texels = byte_texels(texture);
    for (size_t i = 0; i < count; ++i) out[i] = luminance(glm::vec3(texels(first + i)));
  } else {
    for (size_t i = 0; i < count; ++i) out[i] = luminance(glm::vec3(texture.texels[first + i]));
  }
}

float srgb_to_linear(float encoded) {
  if (encoded <= 0.04045f) return encoded / 12.92f;
  return std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float linear) {
  if (linear <= 0.0031308f) return linear * 12.92f;
  return 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

Texture make_fallback_texture(const std::string& name) {
  constexpr int kSize = 8;
  Texture t;
  t.name = name;
  t.width = kSize;
  t.height = kSize;
  t.texels.resize(kSize * kSize);
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      t.texels[y * kSize + x] = ((x + y) % 2 == 0) ? glm::vec4(1.0f, 0.0f, 1.0f, 1.0f) : glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
    }
  }
  // Nearest keeps the checker crisp however far it is magnified.
  t.mag_filter = TextureFilter::nearest;
  t.min_filter = TextureFilter::nearest;
  return t;
}

bool texture_from_pixels(const std::string& name, int width_px, int height_px, int components,
                         int bits_per_channel, const std::uint8_t* pixels, std::size_t pixels_bytes,
                         bool srgb, Texture& texture) {
  if (width_px <= 0 || height_px <= 0 || components < 1 || components > 4) return false;
  if (bits_per_channel != 8 && bits_per_channel != 16) return false;
  if (pixels == nullptr) return false;
  const size_t count = size_t(width_px) * size_t(height_px);
  const size_t channel_bytes = size_t(bits_per_channel / 8);
  if (count > (size_t(1) << 28) || pixels_bytes / channel_bytes / size_t(components) < count) return false;

  Texture t;
  t.name = name;
  t.width = width_px;
  t.height = height_px;
  const int colour_channels = components >= 3 ? 3 : 1;
  const bool has_alpha = components == 2 || components == 4;
  const size_t nc = size_t(components);

  // Filled by push_back into reserved storage: one pass over the texel array instead of
  // zero-filling it first.
  if (bits_per_channel == 8) {
    // Kept as bytes; an absent alpha is 255, which decodes to exactly 1.
    t.srgb8 = srgb;
    t.texels8.reserve(count);
    const std::uint8_t* p = pixels;
    for (size_t i = 0; i < count; ++i, p += nc) {
      if (colour_channels == 3) {
        t.texels8.emplace_back(p[0], p[1], p[2], has_alpha ? p[3] : std::uint8_t(255));
      } else {
        t.texels8.emplace_back(p[0], p[0], p[0], has_alpha ? p[1] : std::uint8_t(255));
      }
    }
  } else {
    t.texels.reserve(count);
    auto channel = [&](size_t i, int k) {
      std::uint16_t s;
      std::memcpy(&s, pixels + (i * nc + size_t(k)) * 2, 2);  // native order, as stb_image stores it
      const float f = float(s) * (1.0f / 65535.0f);
      return (srgb && k < colour_channels) ? srgb_to_linear(f) : f;
    };
    for (size_t i = 0; i < count; ++i) {
      if (colour_channels == 3) {
        t.texels.emplace_back(channel(i, 0), channel(i, 1), channel(i, 2), has_alpha ? channel(i, 3) : 1.0f);
      } else {
        const float g = channel(i, 0);
        t.texels.emplace_back(g, g, g, has_alpha ? channel(i, 1) : 1.0f);
      }
    }
  }
  texture = std::move(t);
  return true;
}

bool decode_image_file_bytes(const std::string& name, const std::uint8_t* bytes, std::size_t size_bytes,
                             bool srgb, Texture& texture, std::string& why) {
  if (bytes == nullptr || size_bytes == 0) {
    why = "no image data";
    return false;
  }
  if (size_bytes > size_t(INT_MAX)) {
    why = "image data larger than 2 GiB";
    return false;
  }
  const int size = int(size_bytes);
  int w = 0, h = 0, comp = 0;
  if (!stbi_info_from_memory(bytes, size, &w, &h, &comp)) {
    const char* reason = stbi_failure_reason();
    why = std::string("cannot decode image (") + (reason ? reason : "unknown format") + ")";
    return false;
  }
  // Checked before decoding so that a forged header cannot make stb allocate gigabytes.
  if (w <= 0 || h <= 0 || size_t(w) * size_t(h) > (size_t(1) << 28)) {
    why = "image dimensions " + std::to_string(w) + "x" + std::to_string(h) + " out of range";
    return false;
  }
  int bits = 8;
  void* data = nullptr;
  const bool sixteen = stbi_is_16_bit_from_memory(bytes, size) != 0;
  // 16-bit images are kept as float RGBA, 16 bytes a texel: 2^26 texels are 1 GiB already.
  if (sixteen && size_t(w) * size_t(h) > (size_t(1) << 26)) {
    why = "16-bit image dimensions " + std::to_string(w) + "x" + std::to_string(h) + " out of range";
    return false;
  }
  if (sixteen) {
    data = stbi_load_16_from_memory(bytes, size, &w, &h, &comp, 0);
    bits = 16;
  }
  if (data == nullptr) {
    data = stbi_load_from_memory(bytes, size, &w, &h, &comp, 0);
    bits = 8;
  }
  if (data == nullptr) {
    const char* reason = stbi_failure_reason();
    why = std::string("cannot decode image (") + (reason ? reason : "unknown") + ")";
    return false;
  }
  const size_t data_bytes = size_t(w) * size_t(h) * size_t(comp) * size_t(bits / 8);
  const bool ok = texture_from_pixels(name, w, h, comp, bits, static_cast<const std::uint8_t*>(data),
                                      data_bytes, srgb, texture);
  stbi_image_free(data);
  if (!ok) why = "unsupported image layout";
  return ok;
}

}  // namespace fdof
