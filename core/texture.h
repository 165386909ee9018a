// Textures hold linear RGBA floats; colour-space decoding happens once, at load time.
#pragma once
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
  std::vector<glm::vec4> texels;  // linear RGBA, row 0 = top row of the image (v = 0)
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

// sRGB transfer function (IEC 61966-2-1), exact piecewise form.
float srgb_to_linear(float encoded);
float linear_to_srgb(float linear);

// A visible fallback for textures that could not be loaded: a magenta/black checker.
Texture make_fallback_texture(const std::string& name);

}  // namespace fdof
