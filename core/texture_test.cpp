#include "core/texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "core/loaders.h"

namespace fdof {
namespace {

// 4 x 2 texels; texel (x, y) holds (x, y, 10 y + x, 1) so every lookup says where it came from.
Texture make_indexed_texture(TextureWrap wrap_s, TextureWrap wrap_t, TextureFilter filter) {
  Texture t;
  t.name = "indexed";
  t.width = 4;
  t.height = 2;
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) t.texels.emplace_back(float(x), float(y), float(10 * y + x), 1.0f);
  }
  t.wrap_s = wrap_s;
  t.wrap_t = wrap_t;
  t.mag_filter = filter;
  t.min_filter = filter;
  return t;
}

// u, v of texel (x, y)'s centre.
glm::vec2 centre(int x, int y) { return glm::vec2((x + 0.5f) / 4.0f, (y + 0.5f) / 2.0f); }

TEST(Texture, NearestTopLeftIsUvZero) {
  const Texture t = make_indexed_texture(TextureWrap::repeat, TextureWrap::repeat, TextureFilter::nearest);
  EXPECT_EQ(eval_texture(t, {0.0f, 0.0f}), glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(eval_texture(t, {0.99f, 0.01f}), glm::vec4(3, 0, 3, 1));   // top-right
  EXPECT_EQ(eval_texture(t, {0.01f, 0.99f}), glm::vec4(0, 1, 10, 1));  // bottom-left: v runs down
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) EXPECT_EQ(eval_texture(t, centre(x, y)), glm::vec4(x, y, 10 * y + x, 1));
  }
  // Just inside and just past the boundary between texel 1 and 2 (u = 0.5).
  EXPECT_EQ(eval_texture(t, {0.499f, 0.2f}).x, 1.0f);
  EXPECT_EQ(eval_texture(t, {0.501f, 0.2f}).x, 2.0f);
}

TEST(Texture, BilinearBetweenTexelCentres) {
  const Texture t = make_indexed_texture(TextureWrap::clamp_to_edge, TextureWrap::clamp_to_edge, TextureFilter::linear);
  // Exactly at centres: the texel itself.
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      const glm::vec4 v = eval_texture(t, centre(x, y));
      EXPECT_NEAR(v.x, x, 1e-5f);
      EXPECT_NEAR(v.y, y, 1e-5f);
    }
  }
  // Halfway between the centres of texels 0 and 1 on row 0 (u = 0.25, v = 0.25).
  glm::vec4 v = eval_texture(t, {0.25f, 0.25f});
  EXPECT_NEAR(v.x, 0.5f, 1e-5f);
  EXPECT_NEAR(v.y, 0.0f, 1e-5f);
  // A quarter of the way from texel (1,0) towards (2,0), and 3/4 down towards row 1:
  // u = (1.5 + 0.25) / 4, v = (0.5 + 0.75) / 2.
  v = eval_texture(t, {1.75f / 4.0f, 1.25f / 2.0f});
  EXPECT_NEAR(v.x, 1.25f, 1e-5f);
  EXPECT_NEAR(v.y, 0.75f, 1e-5f);
  EXPECT_NEAR(v.z, 10.0f * 0.75f + 1.25f, 1e-4f);
}

TEST(Texture, BilinearReproducesLinearFunctionBruteForce) {
  // Texels sampled from f(u, v) = 3u - 2v + 1 at their centres: bilinear interpolation is
  // exact for a linear function anywhere between the outermost centres.
  Texture t;
  t.width = 7;
  t.height = 5;
  for (int y = 0; y < t.height; ++y) {
    for (int x = 0; x < t.width; ++x) {
      const float u = (x + 0.5f) / t.width, v = (y + 0.5f) / t.height;
      t.texels.emplace_back(3 * u - 2 * v + 1, 0, 0, 1);
    }
  }
  t.wrap_s = t.wrap_t = TextureWrap::clamp_to_edge;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> du(0.5f / 7, 1 - 0.5f / 7), dv(0.5f / 5, 1 - 0.5f / 5);
  for (int i = 0; i < 1000; ++i) {
    const float u = du(rng), v = dv(rng);
    ASSERT_NEAR(eval_texture(t, {u, v}).x, 3 * u - 2 * v + 1, 1e-4f) << u << " " << v;
  }
}

TEST(Texture, RepeatWraps) {
  const Texture n = make_indexed_texture(TextureWrap::repeat, TextureWrap::repeat, TextureFilter::nearest);
  EXPECT_EQ(eval_texture(n, {1.125f, 0.25f}).x, 0.0f);
  EXPECT_EQ(eval_texture(n, {-0.125f, 0.25f}).x, 3.0f);
  EXPECT_EQ(eval_texture(n, {-3.875f, 0.25f}).x, 0.0f);
  EXPECT_EQ(eval_texture(n, {0.125f, 1.75f}).y, 1.0f);
  EXPECT_EQ(eval_texture(n, {0.125f, -0.25f}).y, 1.0f);
  // Bilinear at u = 0 blends the last and the first column equally.
  const Texture l = make_indexed_texture(TextureWrap::repeat, TextureWrap::repeat, TextureFilter::linear);
  EXPECT_NEAR(eval_texture(l, {0.0f, 0.25f}).x, 1.5f, 1e-5f);
  EXPECT_NEAR(eval_texture(l, {1.0f, 0.25f}).x, 1.5f, 1e-5f);
  EXPECT_NEAR(eval_texture(l, {7.0f, 0.25f}).x, 1.5f, 1e-5f);
}

TEST(Texture, ClampToEdge) {
  const Texture l = make_indexed_texture(TextureWrap::clamp_to_edge, TextureWrap::clamp_to_edge, TextureFilter::linear);
  EXPECT_NEAR(eval_texture(l, {0.0f, 0.25f}).x, 0.0f, 1e-6f);
  EXPECT_NEAR(eval_texture(l, {-5.0f, 0.25f}).x, 0.0f, 1e-6f);
  EXPECT_NEAR(eval_texture(l, {1.0f, 0.25f}).x, 3.0f, 1e-6f);
  EXPECT_NEAR(eval_texture(l, {5.0f, 0.25f}).x, 3.0f, 1e-6f);
  EXPECT_NEAR(eval_texture(l, {0.125f, 9.0f}).y, 1.0f, 1e-6f);
  const Texture n = make_indexed_texture(TextureWrap::clamp_to_edge, TextureWrap::clamp_to_edge, TextureFilter::nearest);
  EXPECT_EQ(eval_texture(n, {1.0f, 1.0f}), glm::vec4(3, 1, 13, 1));
  EXPECT_EQ(eval_texture(n, {-1.0f, -1.0f}), glm::vec4(0, 0, 0, 1));
}

TEST(Texture, MirroredRepeat) {
  const Texture n = make_indexed_texture(TextureWrap::mirrored_repeat, TextureWrap::mirrored_repeat, TextureFilter::nearest);
  EXPECT_EQ(eval_texture(n, {1.125f, 0.25f}).x, 3.0f);   // mirror of u = 0.875
  EXPECT_EQ(eval_texture(n, {1.875f, 0.25f}).x, 0.0f);   // mirror of u = 0.125
  EXPECT_EQ(eval_texture(n, {-0.125f, 0.25f}).x, 0.0f);  // mirror of u = 0.125
  EXPECT_EQ(eval_texture(n, {-0.875f, 0.25f}).x, 3.0f);
  EXPECT_EQ(eval_texture(n, {2.125f, 0.25f}).x, 0.0f);   // period 2
  EXPECT_EQ(eval_texture(n, {0.125f, 1.25f}).y, 1.0f);   // mirror of v = 0.75
  // Bilinear: at the mirror lines the edge texel is met by its own reflection.
  const Texture l = make_indexed_texture(TextureWrap::mirrored_repeat, TextureWrap::mirrored_repeat, TextureFilter::linear);
  EXPECT_NEAR(eval_texture(l, {1.0f, 0.25f}).x, 3.0f, 1e-5f);
  EXPECT_NEAR(eval_texture(l, {0.0f, 0.25f}).x, 0.0f, 1e-5f);
  EXPECT_NEAR(eval_texture(l, {2.0f, 0.25f}).x, 0.0f, 1e-5f);
  // Halfway between centre of texel 3 (u = 0.875) and its mirror image at u = 1.125 is u = 1.
  // A quarter texel past the mirror line (u = 1 + 1/16) is still texel 3 blended with itself.
  EXPECT_NEAR(eval_texture(l, {1.0625f, 0.25f}).x, 3.0f, 1e-5f);
  // Mirrored centres: texel 3 at u = 1.125, texel 2 at u = 1.375; u = 1.25 lies halfway.
  EXPECT_NEAR(eval_texture(l, {1.375f, 0.25f}).x, 2.0f, 1e-5f);
  EXPECT_NEAR(eval_texture(l, {1.25f, 0.25f}).x, 2.5f, 1e-5f);
}

TEST(Texture, WrapModesArePerAxis) {
  Texture t = make_indexed_texture(TextureWrap::repeat, TextureWrap::clamp_to_edge, TextureFilter::nearest);
  EXPECT_EQ(eval_texture(t, {1.125f, 1.75f}), glm::vec4(0, 1, 10, 1));  // u repeats, v clamps to the last row
  EXPECT_EQ(eval_texture(t, {1.125f, -0.75f}), glm::vec4(0, 0, 0, 1));
  t.wrap_s = TextureWrap::clamp_to_edge;
  t.wrap_t = TextureWrap::repeat;
  EXPECT_EQ(eval_texture(t, {1.125f, 1.75f}), glm::vec4(3, 1, 13, 1));  // u clamps, v repeats to 0.75
}

TEST(Texture, NonFiniteAndHugeUvsStayInBounds) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (TextureWrap w : {TextureWrap::repeat, TextureWrap::clamp_to_edge, TextureWrap::mirrored_repeat}) {
    for (TextureFilter f : {TextureFilter::nearest, TextureFilter::linear}) {
      const Texture t = make_indexed_texture(w, w, f);
      for (glm::vec2 uv : {glm::vec2(nan, 0.3f), glm::vec2(inf, -inf), glm::vec2(1e30f, -1e30f), glm::vec2(-1e-9f, 1e-9f)}) {
        const glm::vec4 v = eval_texture(t, uv);
        EXPECT_TRUE(v.x >= 0 && v.x <= 3 && v.y >= 0 && v.y <= 1) << uv.x << " " << uv.y;
      }
    }
  }
}

TEST(Texture, SrgbKnownPoints) {
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.21404114f, 1e-6f);
  EXPECT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_NEAR(srgb_to_linear(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(0.04045f), 0.04045f / 12.92f, 1e-7f);  // linear segment
  EXPECT_NEAR(srgb_to_linear(0.02f), 0.02f / 12.92f, 1e-8f);
  EXPECT_NEAR(linear_to_srgb(0.21404114f), 0.5f, 1e-6f);
  EXPECT_NEAR(linear_to_srgb(0.0031308f), 0.04045f, 1e-6f);
  EXPECT_NEAR(linear_to_srgb(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.46135613f, 1e-6f);  // 18% grey
  // The two pieces meet: no jump at the threshold.
  EXPECT_NEAR(srgb_to_linear(0.04045f - 1e-6f), srgb_to_linear(0.04045f + 1e-6f), 1e-6f);
}

TEST(Texture, SrgbRoundTrip) {
  for (int i = 0; i <= 1000; ++i) {
    const float x = i / 1000.0f;
    ASSERT_NEAR(linear_to_srgb(srgb_to_linear(x)), x, 2e-6f) << x;
    ASSERT_NEAR(srgb_to_linear(linear_to_srgb(x)), x, 2e-6f) << x;
    if (i > 0) {
      ASSERT_GT(srgb_to_linear(x), srgb_to_linear((i - 1) / 1000.0f));
    }
  }
}

TEST(Texture, FallbackIsMagentaBlackChecker) {
  const Texture t = make_fallback_texture("missing.png");
  EXPECT_EQ(t.name, "missing.png");
  ASSERT_EQ(t.width, 8);
  ASSERT_EQ(t.height, 8);
  ASSERT_EQ(t.texels.size(), 64u);
  const glm::vec4 magenta(1, 0, 1, 1), black(0, 0, 0, 1);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) {
      const glm::vec2 uv((x + 0.5f) / 8, (y + 0.5f) / 8);
      EXPECT_EQ(eval_texture(t, uv), (x + y) % 2 == 0 ? magenta : black) << x << "," << y;
    }
  }
}

TEST(Texture, PixelsToLinearRgba) {
  // 2 x 1 RGB, 8 bit, sRGB: colour decoded, alpha set to 1.
  const std::uint8_t rgb[] = {128, 0, 255, 10, 20, 30};
  Texture t;
  ASSERT_TRUE(texture_from_pixels("rgb", 2, 1, 3, 8, rgb, sizeof rgb, true, t));
  ASSERT_EQ(texture_texel_count(t), 2u);
  EXPECT_NEAR(texture_texel_at(t, 0).x, srgb_to_linear(128 / 255.0f), 1e-6f);
  EXPECT_EQ(texture_texel_at(t, 0).y, 0.0f);
  EXPECT_NEAR(texture_texel_at(t, 0).z, 1.0f, 1e-6f);
  EXPECT_EQ(texture_texel_at(t, 0).w, 1.0f);
  EXPECT_NEAR(texture_texel_at(t, 1).z, srgb_to_linear(30 / 255.0f), 1e-6f);
  // Same bytes as linear data.
  ASSERT_TRUE(texture_from_pixels("rgb", 2, 1, 3, 8, rgb, sizeof rgb, false, t));
  EXPECT_NEAR(texture_texel_at(t, 0).x, 128 / 255.0f, 1e-6f);
  // Grey + alpha: grey replicated, alpha never sRGB-decoded.
  const std::uint8_t ga[] = {128, 128};
  ASSERT_TRUE(texture_from_pixels("ga", 1, 1, 2, 8, ga, sizeof ga, true, t));
  EXPECT_NEAR(texture_texel_at(t, 0).x, srgb_to_linear(128 / 255.0f), 1e-6f);
  EXPECT_EQ(texture_texel_at(t, 0).x, texture_texel_at(t, 0).z);
  EXPECT_NEAR(texture_texel_at(t, 0).w, 128 / 255.0f, 1e-6f);
  // 16-bit RGBA.
  const std::uint16_t rgba16[] = {65535, 32768, 0, 16384};
  ASSERT_TRUE(texture_from_pixels("16", 1, 1, 4, 16, reinterpret_cast<const std::uint8_t*>(rgba16), sizeof rgba16, true, t));
  EXPECT_NEAR(texture_texel_at(t, 0).x, 1.0f, 1e-6f);
  EXPECT_NEAR(texture_texel_at(t, 0).y, srgb_to_linear(32768 / 65535.0f), 1e-6f);
  EXPECT_NEAR(texture_texel_at(t, 0).w, 16384 / 65535.0f, 1e-6f);
  // Invalid descriptions are refused, never read past the buffer.
  EXPECT_FALSE(texture_from_pixels("bad", 2, 1, 5, 8, rgb, sizeof rgb, true, t));
  EXPECT_FALSE(texture_from_pixels("bad", 3, 1, 3, 8, rgb, sizeof rgb, true, t));
  EXPECT_FALSE(texture_from_pixels("bad", 2, 1, 3, 12, rgb, sizeof rgb, true, t));
  EXPECT_FALSE(texture_from_pixels("bad", 0, 1, 3, 8, rgb, sizeof rgb, true, t));
}

// 8-bit images keep their bytes and decode per lookup; every lookup must return exactly what
// the same texture stored as floats (the load-time decoding of before) returns.
TEST(Texture, EightBitTexelsLookUpExactlyAsTheirFloats) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<float> coord(-3.0f, 4.0f);
  const TextureWrap wraps[] = {TextureWrap::repeat, TextureWrap::clamp_to_edge, TextureWrap::mirrored_repeat};
  for (const int components : {1, 2, 3, 4}) {
    for (const bool srgb : {false, true}) {
      const int w = 5, h = 3;
      std::vector<std::uint8_t> pixels(size_t(w * h * components));
      for (std::uint8_t& p : pixels) p = std::uint8_t(byte(rng));
      Texture bytes;
      ASSERT_TRUE(texture_from_pixels("b", w, h, components, 8, pixels.data(), pixels.size(), srgb, bytes));
      ASSERT_EQ(bytes.texels8.size(), size_t(w * h));  // a quarter of the memory of floats
      ASSERT_TRUE(bytes.texels.empty());
      ASSERT_EQ(texture_texel_count(bytes), size_t(w * h));
      Texture floats = bytes;
      floats.texels8.clear();
      for (size_t i = 0; i < size_t(w * h); ++i) {
        // Each texel is the load-time decoding: the transfer function of byte / 255.
        const std::uint8_t* p = &pixels[i * size_t(components)];
        const auto decode = [&](std::uint8_t b) { return srgb ? srgb_to_linear(float(b) / 255.0f) : float(b) / 255.0f; };
        const glm::vec4 t = texture_texel_at(bytes, i);
        const float alpha = components == 2 ? float(p[1]) / 255.0f : components == 4 ? float(p[3]) / 255.0f : 1.0f;
        EXPECT_EQ(t, components >= 3 ? glm::vec4(decode(p[0]), decode(p[1]), decode(p[2]), alpha)
                                     : glm::vec4(decode(p[0]), decode(p[0]), decode(p[0]), alpha))
            << components << " " << srgb << " " << i;
        floats.texels.push_back(t);
      }
      for (const TextureWrap ws : wraps) {
        for (const TextureWrap wt : wraps) {
          for (const TextureFilter filter : {TextureFilter::nearest, TextureFilter::linear}) {
            bytes.wrap_s = floats.wrap_s = ws;
            bytes.wrap_t = floats.wrap_t = wt;
            bytes.mag_filter = floats.mag_filter = filter;
            for (int k = 0; k < 200; ++k) {
              const glm::vec2 uv(coord(rng), coord(rng));
              const glm::vec4 a = eval_texture(bytes, uv), b = eval_texture(floats, uv);
              ASSERT_EQ(a, b) << uv.x << "," << uv.y;
            }
          }
        }
      }
    }
  }
}

TEST(Texture, UndecodableBytesAreRefused) {
  const std::uint8_t junk[] = {1, 2, 3, 4, 5, 6, 7, 8};
  Texture t;
  std::string why;
  EXPECT_FALSE(decode_image_file_bytes("junk", junk, sizeof junk, true, t, why));
  EXPECT_FALSE(why.empty());
}

}  // namespace
}  // namespace fdof
