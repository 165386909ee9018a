#include "core/texture_bandwidth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "core/error.h"

namespace fdof {
namespace {

// Grey texels, so that the luminance is the value itself (0.2126 + 0.7152 + 0.0722 = 1).
Texture make_texture(int width, int height, const std::function<float(int, int)>& value) {
  Texture t;
  t.name = "test";
  t.width = width;
  t.height = height;
  t.texels.resize(size_t(width) * size_t(height));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float v = value(x, y);
      t.texels[size_t(y) * size_t(width) + size_t(x)] = glm::vec4(v, v, v, 1.0f);
    }
  }
  return t;
}

// uv of the centre of level-0 texel (x, y).
glm::vec2 texel_uv(const TextureBandwidth& bw, double x, double y) {
  return glm::vec2(float((x + 0.5) / bw.width), float((y + 0.5) / bw.height));
}

size_t stored_floats(const TextureBandwidth& bw) {
  size_t n = 0;
  for (const auto& v : bw.detail_energy) n += v.size();
  for (const auto& v : bw.level_mean) n += v.size();
  for (const auto& v : bw.level_variance) n += v.size();
  for (const auto& per_level : bw.max_energy) {
    for (const auto& v : per_level) n += v.size();
  }
  return n;
}

std::vector<glm::vec2> random_uvs(int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec2> uvs;
  for (int i = 0; i < count; ++i) uvs.emplace_back(u(rng), u(rng));
  return uvs;
}

TEST(TextureBandwidth, LevelMapping) {
  EXPECT_EQ(detail_level_bandwidth(0), 0.5f);
  EXPECT_EQ(detail_level_bandwidth(1), 0.25f);
  EXPECT_EQ(detail_level_bandwidth(3), 0.0625f);
}

TEST(TextureBandwidth, ConstantTextureHasNoBandwidthNorContrast) {
  const int sizes[][2] = {{1, 1}, {1, 7}, {7, 1}, {5, 3}, {37, 23}, {64, 64}, {100, 3}};
  const float footprints[] = {0.0f, 0.5f, 1.0f, 3.0f, 64.0f, 1e6f, -2.0f, std::numeric_limits<float>::quiet_NaN()};
  for (const auto& s : sizes) {
    Texture t;
    t.width = s[0];
    t.height = s[1];
    t.texels.assign(size_t(s[0]) * size_t(s[1]), glm::vec4(0.3f, 0.5f, 0.7f, 1.0f));
    const TextureBandwidth bw = make_texture_bandwidth(t);
    const float lum = 0.2126f * 0.3f + 0.7152f * 0.5f + 0.0722f * 0.7f;
    EXPECT_NEAR(bw.mean_luminance, lum, 1e-6f);
    ASSERT_EQ(bw.level_width.back(), 1);
    ASSERT_EQ(bw.level_height.back(), 1);
    for (const glm::vec2 uv : random_uvs(20, 7)) {
      for (const float f : footprints) {
        EXPECT_EQ(local_texture_bandwidth(bw, uv, f), 0.0f) << s[0] << "x" << s[1] << " f " << f;
        EXPECT_EQ(local_texture_bandwidth(bw, uv, f, 0.0f), 0.0f) << s[0] << "x" << s[1] << " f " << f;
        EXPECT_EQ(local_texture_contrast(bw, uv, f), 0.0f) << s[0] << "x" << s[1] << " f " << f;
      }
    }
  }
}

TEST(TextureBandwidth, EmptyTextureAndHugeTexture) {
  const TextureBandwidth empty = make_texture_bandwidth(Texture{});
  EXPECT_EQ(local_texture_bandwidth(empty, {0.5f, 0.5f}, 4.0f), 0.0f);
  EXPECT_EQ(local_texture_contrast(empty, {0.5f, 0.5f}, 4.0f), 0.0f);
  Texture huge;  // checked before any texel is read, so it needs none
  huge.name = "huge.png";
  huge.width = 1 << 15;
  huge.height = 1 << 14;
  EXPECT_THROW(make_texture_bandwidth(huge), InputError);
}

TEST(TextureBandwidth, Period2CheckerIsHalfCyclePerTexelEverywhere) {
  for (const auto& s : std::vector<std::pair<int, int>>{{128, 128}, {37, 23}, {2, 1}, {1, 9}}) {
    const Texture t = make_texture(s.first, s.second, [](int x, int y) { return (x + y) % 2 ? 0.8f : 0.2f; });
    const TextureBandwidth bw = make_texture_bandwidth(t);
    for (const glm::vec2 uv : random_uvs(200, 11)) {
      EXPECT_EQ(local_texture_bandwidth(bw, uv, 1.0f), 0.5f) << s.first << "x" << s.second;
      EXPECT_EQ(local_texture_bandwidth(bw, uv, 64.0f), 0.5f) << s.first << "x" << s.second;
      EXPECT_EQ(local_texture_bandwidth(bw, uv, 0.25f), 0.5f) << s.first << "x" << s.second;
    }
  }
}

TEST(TextureBandwidth, Period16CheckerIsOneSixteenth) {
  // Squares of 8 texels aligned with the pyramid: all the detail is in level 3 -> 0.5 / 8.
  const Texture t = make_texture(128, 128, [](int x, int y) { return (x / 8 + y / 8) % 2 ? 0.8f : 0.2f; });
  const TextureBandwidth bw = make_texture_bandwidth(t);
  for (const glm::vec2 uv : random_uvs(200, 12)) {
    EXPECT_EQ(local_texture_bandwidth(bw, uv, 8.0f), 0.0625f);
    EXPECT_EQ(local_texture_bandwidth(bw, uv, 16.0f), 0.0625f);
    EXPECT_EQ(local_texture_bandwidth(bw, uv, 64.0f), 0.0625f);
    // A footprint smaller than a square looks only at levels 0 to 2, which hold nothing: in the Haar
    // pyramid an edge on a 2^k boundary is detail of level k, not finer.
    EXPECT_EQ(local_texture_bandwidth(bw, uv, 4.0f), 0.0f);
  }
  // Shifted by one texel, the edges fall inside level-0 blocks: sharp detail, 0.5.
  const Texture shifted =
      make_texture(128, 128, [](int x, int y) { return ((x + 1) / 8 + (y + 1) / 8) % 2 ? 0.8f : 0.2f; });
  const TextureBandwidth bws = make_texture_bandwidth(shifted);
  for (const glm::vec2 uv : random_uvs(200, 13)) EXPECT_EQ(local_texture_bandwidth(bws, uv, 16.0f), 0.5f);
  // Squares span [7, 15) + 8k. Footprint 2 -> level 1: level 0 within the touched level-1 texels,
  // level 1 over their parents (level-1 detail lives in level-2 blocks).
  // Coordinate 10: level-1 texels [8, 10) and [10, 12), parent [8, 12): inside a square, nothing.
  EXPECT_EQ(local_texture_bandwidth(bws, texel_uv(bws, 9.5, 9.5), 2.0f), 0.0f);
  // Coordinate 3.5: texels [2, 4) and [4, 6) hold no level-0 detail, but the parent [4, 8) straddles 6|7.
  EXPECT_EQ(local_texture_bandwidth(bws, texel_uv(bws, 3.0, 3.0), 2.0f), 0.25f);
  // Coordinate 7: texel [6, 8) straddles the edge.
  EXPECT_EQ(local_texture_bandwidth(bws, texel_uv(bws, 6.5, 6.5), 2.0f), 0.5f);
}

TEST(TextureBandwidth, HalfConstantHalfChecker) {
  // The constant equals the checker's mean, so the halves differ only in level-0 detail.
  const Texture t = make_texture(256, 256, [](int x, int y) {
    if (x < 128) return 0.5f;
    return (x + y) % 2 ? 0.8f : 0.2f;
  });
  const TextureBandwidth bw = make_texture_bandwidth(t);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> row(0.0, 255.0);
  for (int i = 0; i < 100; ++i) {
    const double y = row(rng);
    for (const float f : {0.5f, 1.0f, 4.0f, 32.0f}) {
      EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, 63.5, y), f), 0.0f) << f;
      EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, 191.5, y), f), 0.5f) << f;
    }
    EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, 191.5, y), 64.0f), 0.5f);
    // Just left of the boundary, the footprint reaches into the checker.
    EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, 126.5, y), 4.0f), 0.5f);
    EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, 123.5, y), 4.0f), 0.0f);
  }
}

TEST(TextureBandwidth, SingleBrightTexel) {
  const int bx = 700, by = 300;
  const Texture t = make_texture(1024, 1024, [&](int x, int y) { return x == bx && y == by ? 1.0f : 0.0f; });
  const TextureBandwidth bw = make_texture_bandwidth(t);
  EXPECT_NEAR(bw.mean_luminance, 1.0 / (1024.0 * 1024.0), 1e-12);
  for (const float f : {0.5f, 1.0f, 4.0f, 64.0f, 1000.0f}) {
    EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, bx, by), f), 0.5f) << f;
  }
  EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, bx + 20, by - 20), 64.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, bx + 1, by), 2.0f), 0.5f);
  for (const float f : {1.0f, 8.0f, 64.0f}) {
    EXPECT_EQ(local_texture_bandwidth(bw, {0.2f, 0.8f}, f), 0.0f) << f;
    EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, bx - 300, by + 400), f), 0.0f) << f;
  }
  EXPECT_EQ(local_texture_bandwidth(bw, texel_uv(bw, bx + 40, by), 4.0f), 0.0f);
}

TEST(TextureBandwidth, WrapsAroundAsRepeat) {
  // Constant 0.5 except a fine checker in columns 0-1 and rows 0-1.
  const Texture t = make_texture(256, 256, [](int x, int y) {
    if (x < 2 || y < 2) return (x + y) % 2 ? 0.8f : 0.2f;
    return 0.5f;
  });
  const TextureBandwidth bw = make_texture_bandwidth(t);
  const float v = 0.5f;
  // u just below 1 (texel 255): the footprint wraps onto column 0.
  EXPECT_EQ(local_texture_bandwidth(bw, {255.5f / 256.0f, v}, 2.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {-0.5f / 256.0f, v}, 2.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {-1.0f - 0.5f / 256.0f, v}, 2.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {1.0f + 0.5f / 256.0f, v}, 0.5f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {7.0f, v}, 0.5f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {252.5f / 256.0f, v}, 2.0f), 0.0f);
  EXPECT_EQ(local_texture_bandwidth(bw, {0.5f, v}, 2.0f), 0.0f);
  // Same along v.
  EXPECT_EQ(local_texture_bandwidth(bw, {v, 255.5f / 256.0f}, 2.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {v, -0.5f / 256.0f}, 2.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {v, 1.0f}, 0.5f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {v, 252.5f / 256.0f}, 2.0f), 0.0f);
  // Non-finite uv reads as 0 (a corner of the checker), without trouble.
  EXPECT_EQ(local_texture_bandwidth(bw, {std::numeric_limits<float>::quiet_NaN(), v}, 1.0f), 0.5f);
  EXPECT_EQ(local_texture_bandwidth(bw, {std::numeric_limits<float>::infinity(), v}, 1.0f), 0.5f);
}

TEST(TextureBandwidth, ContrastOfCheckerIsHalf) {
  const double expected = 0.2 / (0.4 + 1e-4);  // std 0.2, mean 0.4
  for (const auto& s : std::vector<std::pair<int, int>>{{128, 128}, {64, 32}}) {
    const Texture t = make_texture(s.first, s.second, [](int x, int y) { return (x + y) % 2 ? 0.6f : 0.2f; });
    const TextureBandwidth bw = make_texture_bandwidth(t);
    for (const glm::vec2 uv : random_uvs(100, 21)) {
      for (const float f : {0.0f, 1.0f, 2.0f, 16.0f, 64.0f, 1000.0f}) {
        EXPECT_NEAR(local_texture_contrast(bw, uv, f), expected, 1e-5) << f;
      }
    }
  }
}

// ---- Brute force: the pyramid against sums over level-0 rectangles ----

struct Brute {
  int w, h;
  std::vector<double> lum;  // level 0, NaN/Inf as 0
  int levels = 0;
  int n(int size0, int l) const { return std::max(1, size0 >> l); }
  // Level-0 range [begin, end) of texel i of level l along an axis.
  std::pair<int, int> range(int size0, int l, int i) const {
    const int nl = n(size0, l);
    return {i << l, i == nl - 1 ? size0 : (i + 1) << l};
  }
  // Mean and variance over a union of level-0 rectangles.
  void stats(const std::vector<std::array<int, 4>>& rects, double& mean, double& var) const {
    double s = 0, s2 = 0, count = 0;
    for (const auto& r : rects) {
      for (int y = r[2]; y < r[3]; ++y) {
        for (int x = r[0]; x < r[1]; ++x) {
          s += lum[size_t(y) * size_t(w) + size_t(x)];
          count += 1;
        }
      }
    }
    mean = s / count;
    for (const auto& r : rects) {
      for (int y = r[2]; y < r[3]; ++y) {
        for (int x = r[0]; x < r[1]; ++x) {
          const double d = lum[size_t(y) * size_t(w) + size_t(x)] - mean;
          s2 += d * d;
        }
      }
    }
    var = s2 / count;
  }
  std::array<int, 4> rect(int l, int i, int j) const {
    const auto rx = range(w, l, i), ry = range(h, l, j);
    return {rx.first, rx.second, ry.first, ry.second};
  }
  double block_mean(int l, int i, int j) const {
    double m, v;
    stats({rect(l, i, j)}, m, v);
    return m;
  }
  // Area-weighted variance of the block means of texel (i, j)'s siblings about their parent's mean.
  double energy(int l, int i, int j) const {
    if (l == levels - 1) return 0.0;
    const int px = std::min(i / 2, n(w, l + 1) - 1), py = std::min(j / 2, n(h, l + 1) - 1);
    const double parent = block_mean(l + 1, px, py);
    double e = 0, area = 0;
    for (int y = 0; y < n(h, l); ++y) {
      for (int x = 0; x < n(w, l); ++x) {
        if (std::min(x / 2, n(w, l + 1) - 1) != px || std::min(y / 2, n(h, l + 1) - 1) != py) continue;
        const auto r = rect(l, x, y);
        const double a = double(r[1] - r[0]) * double(r[3] - r[2]);
        const double d = block_mean(l, x, y) - parent;
        e += a * d * d;
        area += a;
      }
    }
    return e / area;
  }
  // Level-m texels the footprint touches along one axis, as the header describes it.
  std::set<int> touched(float coordinate, float f, int size0, int m) const {
    const double u = coordinate;
    const double c = (u - std::floor(u)) * size0;
    const int first = int(std::floor(c - f / 2.0));
    const int last = std::max(first, int(std::ceil(c + f / 2.0)) - 1);
    std::set<int> out;
    for (int x = first; x <= last; ++x) {
      const int wrapped = ((x % size0) + size0) % size0;
      out.insert(std::min(wrapped >> m, n(size0, m) - 1));
    }
    return out;
  }
  int level_for(float f) const {
    int m = 0;
    while (m < levels - 1 && (1 << m) < f) ++m;
    return m;
  }
  std::vector<std::vector<double>> energies;  // energy(l, i, j), filled by make_brute
  float bandwidth(glm::vec2 uv, float f, double relative, double mean_lum) const {
    const int m = level_for(f);
    const std::set<int> sx = touched(uv.x, f, w, m), sy = touched(uv.y, f, h, m);
    for (int l = 0; l <= m; ++l) {
      for (int j = 0; j < n(h, l); ++j) {
        if (!sy.count(std::min(j >> (m - l), n(h, m) - 1))) continue;
        for (int i = 0; i < n(w, l); ++i) {
          if (!sx.count(std::min(i >> (m - l), n(w, m) - 1))) continue;
          const double e = energies[size_t(l)][size_t(j) * size_t(n(w, l)) + size_t(i)];
          if (e > relative * mean_lum * mean_lum) return float(0.5 / double(1 << l));
        }
      }
    }
    return 0.0f;
  }
};

Brute make_brute(const Texture& t) {
  Brute b{t.width, t.height, {}, 0, {}};
  for (const glm::vec4& c : t.texels) {
    const double l = 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
    b.lum.push_back(std::isfinite(l) ? l : 0.0);
  }
  b.levels = 1;
  while (b.n(b.w, b.levels - 1) > 1 || b.n(b.h, b.levels - 1) > 1) ++b.levels;
  for (int l = 0; l < b.levels; ++l) {
    b.energies.emplace_back();
    for (int j = 0; j < b.n(b.h, l); ++j) {
      for (int i = 0; i < b.n(b.w, l); ++i) b.energies.back().push_back(b.energy(l, i, j));
    }
  }
  return b;
}

// Constant 0.5 plus random blocks of side 2^k aligned on 2^k, so the finest detail varies by place.
Texture make_blocky_texture(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<float> v(size_t(w) * size_t(h), 0.5f);
  for (int b = 0; b < 12; ++b) {
    const int k = int(rng() % 5);
    const int side = 1 << k;
    const int bx = int(rng() % uint32_t(std::max(1, w / side))) * side;
    const int by = int(rng() % uint32_t(std::max(1, h / side))) * side;
    const float value = std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
    for (int y = by; y < std::min(h, by + side); ++y) {
      for (int x = bx; x < std::min(w, bx + side); ++x) v[size_t(y) * size_t(w) + size_t(x)] = value;
    }
  }
  return make_texture(w, h, [&](int x, int y) { return v[size_t(y) * size_t(w) + size_t(x)]; });
}

TEST(TextureBandwidth, PyramidMatchesBruteForce) {
  for (const auto& s : std::vector<std::pair<int, int>>{{37, 29}, {16, 16}, {5, 40}, {3, 1}}) {
    const Texture t = make_blocky_texture(s.first, s.second, 99);
    const TextureBandwidth bw = make_texture_bandwidth(t);
    const Brute b = make_brute(t);
    ASSERT_EQ(int(bw.detail_energy.size()), b.levels);
    for (int l = 0; l < b.levels; ++l) {
      ASSERT_EQ(bw.level_width[l], b.n(b.w, l));
      ASSERT_EQ(bw.level_height[l], b.n(b.h, l));
      for (int j = 0; j < bw.level_height[l]; ++j) {
        for (int i = 0; i < bw.level_width[l]; ++i) {
          const size_t p = size_t(j) * size_t(bw.level_width[l]) + size_t(i);
          EXPECT_NEAR(detail_energy_at(bw, l, i, j), b.energy(l, i, j), 1e-6) << l << " " << i << " " << j;
          if (l >= 1) {
            double mean, var;
            b.stats({b.rect(l, i, j)}, mean, var);
            EXPECT_NEAR(bw.level_mean[l][p], mean, 1e-6);
            EXPECT_NEAR(bw.level_variance[l][p], var, 1e-6);
          }
        }
      }
    }
    double mean, var;
    b.stats({{0, b.w, 0, b.h}}, mean, var);
    EXPECT_NEAR(bw.mean_luminance, mean, 1e-6);
  }
}

TEST(TextureBandwidth, QueriesMatchBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float footprints[] = {0.0f, 0.7f, 1.0f, 1.5f, 2.0f, 3.0f, 4.0f, 6.0f, 8.0f, 13.0f, 32.0f, 100.0f};
  const double thresholds[] = {0.0, 1e-4, 1e-2, 0.1};
  int levels_seen[8] = {0};
  for (const auto& s : std::vector<std::pair<int, int>>{{37, 29}, {64, 64}, {5, 40}}) {
    for (uint32_t seed = 1; seed <= 3; ++seed) {
      const Texture t = make_blocky_texture(s.first, s.second, seed);
      const TextureBandwidth bw = make_texture_bandwidth(t);
      const Brute b = make_brute(t);
      for (int q = 0; q < 150; ++q) {
        const glm::vec2 uv(unit(rng) * 3.0f - 1.0f, unit(rng) * 3.0f - 1.0f);
        const float f = footprints[rng() % std::size(footprints)];
        const double rel = thresholds[rng() % std::size(thresholds)];
        const float got = local_texture_bandwidth(bw, uv, f, float(rel));
        const float want = b.bandwidth(uv, f, float(rel), bw.mean_luminance);
        EXPECT_EQ(got, want) << s.first << "x" << s.second << " uv " << uv.x << "," << uv.y << " f " << f;
        if (got > 0.0f) levels_seen[std::min(7, int(std::lround(std::log2(0.5 / got))))]++;
        else levels_seen[7]++;
      }
      // Contrast over exactly the touched level-m texels (m >= 1).
      for (int q = 0; q < 100; ++q) {
        const glm::vec2 uv(unit(rng), unit(rng));
        const float f = footprints[rng() % std::size(footprints)];
        const int m = std::max(1, b.level_for(f));
        std::vector<std::array<int, 4>> rects;
        for (int i : b.touched(uv.x, f, b.w, m)) {
          for (int j : b.touched(uv.y, f, b.h, m)) rects.push_back(b.rect(m, i, j));
        }
        double mean, var;
        b.stats(rects, mean, var);
        EXPECT_NEAR(local_texture_contrast(bw, uv, f), std::sqrt(var) / (mean + 1e-4), 1e-4) << f;
      }
    }
  }
  // The cases must reach several levels, or the comparison says little.
  int distinct = 0;
  for (int c : levels_seen) distinct += c > 0;
  EXPECT_GE(distinct, 4);
  std::printf("bandwidth answers by level 0..6, none: %d %d %d %d %d %d %d | %d\n", levels_seen[0], levels_seen[1],
              levels_seen[2], levels_seen[3], levels_seen[4], levels_seen[5], levels_seen[6], levels_seen[7]);
}

TEST(TextureBandwidth, NonFiniteTexelsCountAsZero) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Texture bad = make_blocky_texture(37, 29, 8);
  Texture zeroed = bad;
  std::mt19937 rng(4);
  for (int i = 0; i < 40; ++i) {
    const size_t p = rng() % bad.texels.size();
    bad.texels[p] = glm::vec4(i % 3 == 0 ? nan : 0.5f, i % 3 == 1 ? inf : 0.5f, i % 3 == 2 ? -inf : 0.5f, 1.0f);
    zeroed.texels[p] = glm::vec4(0.0f);
  }
  const TextureBandwidth a = make_texture_bandwidth(bad), b = make_texture_bandwidth(zeroed);
  EXPECT_TRUE(std::isfinite(a.mean_luminance));
  EXPECT_EQ(a.mean_luminance, b.mean_luminance);
  ASSERT_EQ(a.detail_energy.size(), b.detail_energy.size());
  for (size_t l = 0; l < a.detail_energy.size(); ++l) EXPECT_EQ(a.detail_energy[l], b.detail_energy[l]);
  for (const glm::vec2 uv : random_uvs(200, 9)) {
    for (const float f : {1.0f, 5.0f, 40.0f}) {
      const float bwa = local_texture_bandwidth(a, uv, f), ca = local_texture_contrast(a, uv, f);
      EXPECT_TRUE(std::isfinite(bwa) && std::isfinite(ca));
      EXPECT_EQ(bwa, local_texture_bandwidth(b, uv, f));
      EXPECT_EQ(ca, local_texture_contrast(b, uv, f));
    }
  }
  // Huge finite texels: squares must not overflow into Inf or NaN.
  const Texture huge = make_texture(16, 16, [](int x, int y) { return (x + y) % 2 ? 3e38f : 0.0f; });
  const TextureBandwidth h = make_texture_bandwidth(huge);
  EXPECT_TRUE(std::isfinite(h.mean_luminance));
  EXPECT_EQ(local_texture_bandwidth(h, {0.3f, 0.3f}, 4.0f), 0.5f);
  EXPECT_TRUE(std::isfinite(local_texture_contrast(h, {0.3f, 0.3f}, 4.0f)));
  const Texture big = make_texture(16, 16, [](int x, int y) { return (x + y) % 2 ? 1e30f : 0.0f; });
  const TextureBandwidth g = make_texture_bandwidth(big);
  EXPECT_EQ(local_texture_bandwidth(g, {0.3f, 0.3f}, 4.0f), 0.5f);
  EXPECT_TRUE(std::isfinite(local_texture_contrast(g, {0.3f, 0.3f}, 4.0f)));
}

TEST(TextureBandwidth, MemoryStaysUnderThreeFloatsPerTexel) {
  for (const auto& s : std::vector<std::pair<int, int>>{{1, 1}, {37, 29}, {1000, 300}, {512, 512}}) {
    const Texture t = make_texture(s.first, s.second, [](int x, int y) { return float((x * 7 + y * 3) % 5); });
    const TextureBandwidth bw = make_texture_bandwidth(t);
    EXPECT_LE(stored_floats(bw), 3 * size_t(s.first) * size_t(s.second)) << s.first << "x" << s.second;
  }
  // Not asserted: a one-texel-wide texture halves along one axis only.
  const Texture thin = make_texture(1, 1024, [](int, int y) { return float(y % 3); });
  std::printf("floats per texel: 1x1024 %.2f\n", double(stored_floats(make_texture_bandwidth(thin))) / 1024.0);
}

TEST(TextureBandwidth, BuildTime2048) {
  const int n = 2048;
  Texture t = make_texture(n, n, [](int x, int y) { return float((x * 13 + y * 7) % 17) / 17.0f; });
  const auto t0 = std::chrono::steady_clock::now();
  const TextureBandwidth bw = make_texture_bandwidth(t);
  const auto t1 = std::chrono::steady_clock::now();
  double sum = 0.0;
  const int queries = 1000000;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int i = 0; i < queries; ++i) {
    const glm::vec2 uv(unit(rng), unit(rng));
    sum += local_texture_bandwidth(bw, uv, 1.0f + 2000.0f * unit(rng), 1e9f);  // nothing passes: all levels read
  }
  const auto t2 = std::chrono::steady_clock::now();
  std::printf("2048^2 build %.3f s, %.2f floats per texel; %.0f ns per worst-case query\n",
              std::chrono::duration<double>(t1 - t0).count(), double(stored_floats(bw)) / (double(n) * n),
              std::chrono::duration<double, std::nano>(t2 - t1).count() / queries);
  EXPECT_EQ(sum, 0.0);
  EXPECT_LE(stored_floats(bw), 3 * size_t(n) * size_t(n));
  EXPECT_EQ(local_texture_bandwidth(bw, {0.5f, 0.5f}, 1.0f), 0.5f);
}

// The window variance a defocused lens sees: exact where the window's edges fall on the level's
// texel boundaries, 0 inside a flat patch next to an edge, the analytic two-colour variance
// across an edge.
TEST(TextureBandwidth, WindowVarianceOfChecker) {
  // Squares of 8 texels, values 0.2 and 1.0.
  const TextureBandwidth bw = make_texture_bandwidth(
      make_texture(64, 64, [](int x, int y) { return ((x / 8 + y / 8) % 2) ? 1.0f : 0.2f; }));
  // Centred in a square, a window of 4 texels sees one colour.
  EXPECT_FLOAT_EQ(local_texture_variance(bw, glm::vec2(4.0f / 64.0f, 4.0f / 64.0f), 4.0f), 0.0f);
  // Centred on the edge at x = 8 (and inside a row of squares), a window of 8 is half and half:
  // variance (0.8 / 2)^2 about the mean 0.6.
  EXPECT_NEAR(local_texture_variance(bw, glm::vec2(8.0f / 64.0f, 4.0f / 64.0f), 8.0f), 0.16 / 0.36, 1e-5);
  // A window of two squares centred on a corner holds two squares of each colour.
  EXPECT_NEAR(local_texture_variance(bw, glm::vec2(8.0f / 64.0f, 8.0f / 64.0f), 16.0f), 0.16 / 0.36, 1e-5);
  // A non-positive window reads 0.
  EXPECT_EQ(local_texture_variance(bw, glm::vec2(0.1f), 0.0f), 0.0f);
  EXPECT_EQ(local_texture_variance(bw, glm::vec2(0.1f), -3.0f), 0.0f);
  // Non-finite uvs and windows: 0 or a finite value, never NaN.
  EXPECT_EQ(local_texture_variance(bw, glm::vec2(std::nanf(""), 0.5f), 4.0f), 0.0f);
  EXPECT_EQ(local_texture_variance(bw, glm::vec2(0.5f, std::numeric_limits<float>::infinity()), 4.0f), 0.0f);
  EXPECT_EQ(local_texture_variance(bw, glm::vec2(0.5f), std::nanf("")), 0.0f);
  // An infinite window is the whole texture: the checker's variance 0.16 about 0.6.
  EXPECT_NEAR(local_texture_variance(bw, glm::vec2(0.3f), std::numeric_limits<float>::infinity()), 0.16 / 0.36, 1e-5);
  EXPECT_TRUE(std::isfinite(local_texture_variance(bw, glm::vec2(1e30f, -1e30f), 8.0f)));
}

TEST(TextureBandwidth, WindowVarianceMatchesBruteForceOnAlignedWindows) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> value(0.05f, 1.0f);
  std::vector<float> texels(128 * 64);
  for (float& t : texels) t = value(rng);
  const TextureBandwidth bw = make_texture_bandwidth(make_texture(128, 64, [&](int x, int y) { return texels[size_t(y) * 128 + x]; }));
  for (const float window : {4.0f, 8.0f, 16.0f}) {
    // The level read has texels of half a power-of-two window, so windows centred on multiples
    // of that are unions of whole texels: exact.
    const int step = int(window) / 2;
    for (int trial = 0; trial < 40; ++trial) {
      const int cx = step * int(rng() % (128 / step)), cy = step * int(rng() % (64 / step));
      const int h = int(window) / 2;
      double sum = 0.0, sum2 = 0.0;
      for (int y = cy - h; y < cy + h; ++y)
        for (int x = cx - h; x < cx + h; ++x) {
          const double t = texels[size_t((y + 64) % 64) * 128 + size_t((x + 128) % 128)];
          sum += t;
          sum2 += t * t;
        }
      const double n = double(window) * double(window), mean = sum / n;
      const double expected = (sum2 / n - mean * mean) / (mean * mean + 1e-8);
      EXPECT_NEAR(local_texture_variance(bw, glm::vec2(float(cx) / 128.0f, float(cy) / 64.0f), window), expected,
                  1e-4 * expected + 1e-6)
          << "window " << window << " at " << cx << "," << cy;
    }
  }
}

TEST(TextureBandwidth, WindowVarianceMatchesBruteForceAnywhere) {
  // Constant on aligned 2x2 blocks, so that level 1's texels hold no variance of their own and
  // the window's overlap with them is the window's exact integral over the level-0 texels: any
  // window of 4 to 8 texels (read at level 1, 2 to 4 of its texels across: up to 5 overlapped)
  // at any uv, wrapped past the edges, against a brute-force sum over fractional overlaps.
  constexpr int kW = 96, kH = 64;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> value(0.05f, 1.0f), unit(0.0f, 1.0f);
  std::vector<float> blocks((kW / 2) * (kH / 2));
  for (float& b : blocks) b = value(rng);
  const auto texel = [&](int x, int y) { return blocks[size_t(y / 2) * (kW / 2) + size_t(x / 2)]; };
  const TextureBandwidth bw = make_texture_bandwidth(make_texture(kW, kH, texel));
  for (int trial = 0; trial < 400; ++trial) {
    const float window = 4.0f + 3.99f * unit(rng);
    const glm::vec2 uv(4.0f * unit(rng) - 1.5f, 4.0f * unit(rng) - 1.5f);
    const double cx = double(uv.x - std::floor(uv.x)) * kW, cy = double(uv.y - std::floor(uv.y)) * kH;
    const double x0 = cx - 0.5 * window, x1 = cx + 0.5 * window, y0 = cy - 0.5 * window, y1 = cy + 0.5 * window;
    double area = 0.0, sum = 0.0, sum2 = 0.0;
    for (int y = int(std::floor(y0)); y < y1; ++y)
      for (int x = int(std::floor(x0)); x < x1; ++x) {
        const double a = (std::min(x1, x + 1.0) - std::max(x0, double(x))) * (std::min(y1, y + 1.0) - std::max(y0, double(y)));
        const double t = texel((x % kW + kW) % kW, (y % kH + kH) % kH);
        area += a;
        sum += a * t;
        sum2 += a * t * t;
      }
    const double mean = sum / area, expected = (sum2 / area - mean * mean) / (mean * mean + 1e-8);
    EXPECT_NEAR(local_texture_variance(bw, uv, window), expected, 1e-4 * expected + 1e-6)
        << "window " << window << " at uv " << uv.x << ", " << uv.y;
  }
}

}  // namespace
}  // namespace fdof
