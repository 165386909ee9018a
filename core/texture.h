// Textures hold linear RGBA: floats, or for 8-bit images their bytes, decoded per lookup
// through the same 256-entry tables load-time decoding would use (so the values are the same).
#pragma once
#include <cstddef>
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace fdof {

enum class TextureWrap { repeat, clamp_to_edge, mirrored_repeat };
enum class TextureFilter { nearest, linear };

struct Texture {
  std::string name;       // file name or glTF image name, for messages
  int width = 0;
  int height = 0;
  // The texels, row 0 = top row of the image (v = 0), in one of two forms. 8-bit images keep
  // their bytes in texels8 (a quarter of the memory, and of the cache traffic of lookups);
  // everything else (16-bit images, textures built in code) has linear floats in texels.
  // texels8 is used whenever it is not empty. Read either through texture_texel.
  std::vector<glm::vec4> texels;     // linear RGBA
  std::vector<glm::u8vec4> texels8;  // RGBA bytes; alpha linear, colour sRGB-encoded if srgb8
  bool srgb8 = false;
  TextureWrap wrap_s = TextureWrap::repeat;
  TextureWrap wrap_t = TextureWrap::repeat;
  TextureFilter mag_filter = TextureFilter::linear;
  TextureFilter min_filter = TextureFilter::linear;
};

// glTF convention: uv (0,0) is the top-left of the image, u right, v down.
// Bilinear or nearest by mag_filter, wrap modes applied per axis.
glm::vec4 eval_texture(const Texture& texture, glm::vec2 uv);

// Texel (x, y) in linear RGBA, x and y already in range: code outside texture.cpp reads texels
// through this, so their storage may change.
glm::vec4 texture_texel(const Texture& texture, int x, int y);
// The stored texels in row-major order, whichever form holds them (width * height of them
// for a well-formed texture), and texel i of that order in linear RGBA.
std::size_t texture_texel_count(const Texture& texture);
glm::vec4 texture_texel_at(const Texture& texture, std::size_t index);
// Luminance (0.2126 R + 0.7152 G + 0.0722 B, linear) of `count` texels from index `first` of
// that order, into out: the pyramids' bulk read, without a call per texel.
void texture_luminance_span(const Texture& texture, std::size_t first, std::size_t count, float* out);

// sRGB transfer function (IEC 61966-2-1), exact piecewise form.
float srgb_to_linear(float encoded);
float linear_to_srgb(float linear);

// A visible fallback for textures that could not be loaded: a magenta/black checker.
Texture make_fallback_texture(const std::string& name);

}  // namespace fdof
