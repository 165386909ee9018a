#include "core/sample_placement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>
#include <vector>

#include "core/sampling.h"

namespace fdof {
namespace {

// Nearest-neighbour distance of n points at the densest packing (hexagonal): each point owns a
// hexagon of area sqrt(3)/2 d^2 = area / n.
double hex_distance(double points_per_unit_area) { return std::sqrt(2.0 / (std::sqrt(3.0) * points_per_unit_area)); }

struct NnStats {
  double mean = 0.0;
  double min = 0.0;
};

// Brute-force nearest-neighbour distances of the first n points on the unit torus.
NnStats torus_nn(const std::vector<glm::vec2>& pts, int n) {
  NnStats s{0.0, std::numeric_limits<double>::infinity()};
  for (int i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      double dx = std::abs(double(pts[size_t(i)].x) - pts[size_t(j)].x);
      double dy = std::abs(double(pts[size_t(i)].y) - pts[size_t(j)].y);
      dx = std::min(dx, 1.0 - dx);
      dy = std::min(dy, 1.0 - dy);
      best = std::min(best, dx * dx + dy * dy);
    }
    s.mean += std::sqrt(best);
    s.min = std::min(s.min, std::sqrt(best));
  }
  s.mean /= double(n);
  return s;
}

// The tile's quality criterion; thresholds from the measurements in TilePrefixesAreWellSpread.
bool well_spread(const NnStats& s, int n) {
  const double hex = hex_distance(double(n));
  return s.mean >= 0.75 * hex && s.min >= 0.5 * hex;
}

// Euclidean nearest-neighbour distances of the placed samples lying at least `margin` pixels
// inside the image (their true neighbour may otherwise be cut off by the border). Grid of 4-pixel
// cells, scanning 5 x 5 cells: exact for neighbours closer than 8 pixels, which the densities
// used here (>= 0.5 per pixel, spacing ~1.5 px) satisfy by far; a farther one fails the test.
NnStats image_nn(const std::vector<PlacedSample>& samples, int w, int h, float margin) {
  constexpr int kCell = 4;
  const int cw = (w + kCell - 1) / kCell, ch = (h + kCell - 1) / kCell;
  std::vector<std::vector<uint32_t>> cells(size_t(cw) * ch);
  for (size_t i = 0; i < samples.size(); ++i) {
    const int cx = std::min(cw - 1, int(samples[i].film.x) / kCell), cy = std::min(ch - 1, int(samples[i].film.y) / kCell);
    cells[size_t(cy) * cw + cx].push_back(uint32_t(i));
  }
  NnStats s{0.0, std::numeric_limits<double>::infinity()};
  int count = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const glm::vec2 p = samples[i].film;
    if (p.x < margin || p.y < margin || p.x > float(w) - margin || p.y > float(h) - margin) continue;
    const int cx = int(p.x) / kCell, cy = int(p.y) / kCell;
    double best = std::numeric_limits<double>::infinity();
    for (int y = std::max(0, cy - 2); y <= std::min(ch - 1, cy + 2); ++y)
      for (int x = std::max(0, cx - 2); x <= std::min(cw - 1, cx + 2); ++x)
        for (uint32_t j : cells[size_t(y) * cw + x]) {
          if (j == i) continue;
          const glm::vec2 d = samples[j].film - p;
          best = std::min(best, double(d.x) * d.x + double(d.y) * d.y);
        }
    EXPECT_LT(best, 64.0) << "no neighbour within 8 px of " << p.x << "," << p.y;
    s.mean += std::sqrt(best);
    s.min = std::min(s.min, std::sqrt(best));
    ++count;
  }
  EXPECT_GT(count, 0);
  s.mean /= double(std::max(count, 1));
  return s;
}

std::vector<uint64_t> ids_of(const std::vector<PlacedSample>& samples) {
  std::vector<uint64_t> ids;
  ids.reserve(samples.size());
  for (const PlacedSample& s : samples) ids.push_back(s.id);
  return ids;
}

// Density growing exponentially along x from 1/64 to 4 samples per pixel (log-uniform, the
// four decades the adaptive renderer spans are mostly covered).
Image exponential_ramp(int w, int h) {
  Image d(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) d.at(x, y, 0) = (1.0f / 64.0f) * std::pow(256.0f, float(x) / float(w - 1));
  return d;
}

TEST(SamplePlacement, TilePrefixesAreWellSpread) {
  // Measured (ratio to the hexagonal distance): n = 64 mean 0.775 min 0.595; n = 256 mean 0.801
  // min 0.684; n = 1024 mean 0.821 min 0.699. Five sets of white noise: mean 0.45-0.52, min
  // 0.013-0.16.
  const std::vector<glm::vec2>& tile = ranked_blue_noise_tile();
  ASSERT_EQ(tile.size(), size_t(kTilePoints));
  for (const glm::vec2& p : tile) {
    ASSERT_GE(p.x, 0.0f);
    ASSERT_LT(p.x, 1.0f);
    ASSERT_GE(p.y, 0.0f);
    ASSERT_LT(p.y, 1.0f);
  }
  for (int n : {64, 256, 1024}) {
    const NnStats s = torus_nn(tile, n);
    const double hex = hex_distance(double(n));
    EXPECT_GE(s.mean, 0.75 * hex) << "prefix " << n;
    EXPECT_GE(s.min, 0.5 * hex) << "prefix " << n;
    EXPECT_TRUE(well_spread(s, n)) << "prefix " << n;
  }
  // The same criterion rejects white noise, so it does measure the spread.
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    Rng rng(seed, 99);
    std::vector<glm::vec2> random(kTilePoints);
    for (glm::vec2& p : random) p = {rng.next_float(), rng.next_float()};
    for (int n : {64, 256, 1024}) {
      const NnStats s = torus_nn(random, n);
      EXPECT_FALSE(well_spread(s, n)) << "white noise seed " << seed << " n " << n << " mean " << s.mean / hex_distance(n);
      EXPECT_LT(s.mean, 0.6 * hex_distance(double(n))) << "white noise seed " << seed << " n " << n;
    }
  }
}

TEST(SamplePlacement, MakeRankedTileIsDeterministicAndSpread) {
  // Measured for seeds 1-3, 256 points: prefix 64 mean 0.77-0.79 min 0.60-0.69; all 256 mean
  // 0.80-0.81 min 0.66-0.68.
  const std::vector<glm::vec2> a = make_ranked_tile(256, 1, 1), b = make_ranked_tile(256, 1, 1), c = make_ranked_tile(256, 1, 2);
  ASSERT_EQ(a.size(), 256u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (uint64_t seed : {1, 2, 3}) {
    const std::vector<glm::vec2> t = make_ranked_tile(256, 1, seed);
    for (int n : {64, 256}) EXPECT_TRUE(well_spread(torus_nn(t, n), n)) << "seed " << seed << " prefix " << n;
  }
  EXPECT_TRUE(make_ranked_tile(0, 1, 1).empty());
  EXPECT_EQ(make_ranked_tile(1, 1, 1).size(), 1u);
  // The built-in tile is the documented construction.
  EXPECT_EQ(make_ranked_tile(kTilePoints, 1, 0x5eedb10eULL), ranked_blue_noise_tile());
}

TEST(SamplePlacement, ConstantDensityCountAndSpacing) {
  // Measured (seed 7): 128 x 96, rho 0.5: 6144 samples (= expected, exact since the image spans
  // whole tile periods), interior NN mean 0.807 min 0.641 of hex; rho 3: 36864, mean 0.814 min
  // 0.700. 100 x 75, rho 0.5: 3745 vs 3750; rho 3: 22497 vs 22500.
  for (float rho : {0.5f, 3.0f}) {
    const Image density(128, 96, 1, rho);
    const std::vector<PlacedSample> s = place_image_samples(Image(), density, 7);
    const double expected = expected_image_samples(density);
    EXPECT_DOUBLE_EQ(expected, double(rho) * 128 * 96);
    // 128 x 96 holds whole periods of the 16-pixel tile: every kept rank appears 48 times.
    EXPECT_EQ(double(s.size()), expected) << "rho " << rho;
    const NnStats nn = image_nn(s, 128, 96, 4.0f);
    const double hex = hex_distance(rho);
    EXPECT_GE(nn.mean, 0.75 * hex) << "rho " << rho;
    EXPECT_LE(nn.mean, 1.0 * hex) << "rho " << rho;  // more than hexagonal is impossible on average
    EXPECT_GE(nn.min, 0.5 * hex) << "rho " << rho << ": a clump (tile seam?)";

    const Image odd(100, 75, 1, rho);
    const size_t n_odd = place_image_samples(Image(), odd, 7).size();
    EXPECT_NEAR(double(n_odd), expected_image_samples(odd), 0.02 * expected_image_samples(odd)) << "rho " << rho;
    for (const PlacedSample& p : place_image_samples(Image(), odd, 7)) {
      ASSERT_GE(p.film.x, 0.0f);
      ASSERT_GE(p.film.y, 0.0f);
      ASSERT_LT(p.film.x, 100.0f);
      ASSERT_LT(p.film.y, 75.0f);
      ASSERT_LT(float(p.rank), rho * float(kTilePixels * kTilePixels));
    }
  }
}

TEST(SamplePlacement, ClampsDensityAndIgnoresInvalid) {
  // 32 x 32 spans whole tile periods, so counts are exact.
  Image d(32, 32, 1, 100.0f);
  EXPECT_DOUBLE_EQ(expected_image_samples(d), double(kMaxImageDensity) * 32 * 32);
  EXPECT_EQ(double(place_image_samples(Image(), d, 3).size()), double(kMaxImageDensity) * 32 * 32);
  d = Image(32, 32, 1, -1.0f);
  d.at(5, 5, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_DOUBLE_EQ(expected_image_samples(d), 0.0);
  EXPECT_TRUE(place_image_samples(Image(), d, 3).empty());
  EXPECT_TRUE(place_image_samples(Image(), Image(), 3).empty());
}

TEST(SamplePlacement, RegionCountsFollowDensityIntegral) {
  // Ramp, 256 x 64, 32-px strips; worst relative error over seeds 1-20, strips left to right:
  // 0.137 0.090 0.066 0.035 0.038 0.019 0.014 0.010. The two left strips (1/64 to 1/16 per
  // pixel) keep only 4-16 ranks per tile, so a tile adds or drops whole points as the threshold
  // crosses ranks: that quantisation, not a bias, sets their error; they get 20%, the rest 10%.
  // Step (1/64 | 4 at x = 93, 200 x 75, not aligned with the tile period), seeds 1-20: worst
  // 10.1% on the sparse side (~109 samples), 0.13% on the dense side.
  const int w = 256, h = 64, strip = 32;
  const Image ramp = exponential_ramp(w, h);
  std::vector<double> integral(w / strip, 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) integral[size_t(x / strip)] += ramp.at(x, y, 0);
  const int sw = 200, sh = 75, edge = 93;
  Image step(sw, sh, 1, 1.0f / 64.0f);
  for (int y = 0; y < sh; ++y)
    for (int x = edge; x < sw; ++x) step.at(x, y, 0) = 4.0f;
  const double sparse = (1.0 / 64.0) * edge * sh, dense = 4.0 * (sw - edge) * sh;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const std::vector<PlacedSample> s = place_image_samples(Image(), ramp, seed);
    std::vector<double> count(w / strip, 0.0);
    for (const PlacedSample& p : s) count[size_t(int(p.film.x) / strip)] += 1.0;
    for (size_t i = 0; i < count.size(); ++i)
      EXPECT_NEAR(count[i], integral[i], (i < 2 ? 0.2 : 0.1) * integral[i]) << "seed " << seed << " strip " << i;
    EXPECT_NEAR(double(s.size()), expected_image_samples(ramp), 0.03 * expected_image_samples(ramp));

    const std::vector<PlacedSample> t = place_image_samples(Image(), step, seed);
    double left = 0, right = 0;
    for (const PlacedSample& p : t) (p.film.x < float(edge) ? left : right) += 1.0;
    EXPECT_NEAR(left, sparse, 0.15 * sparse) << "seed " << seed;
    EXPECT_NEAR(right, dense, 0.01 * dense) << "seed " << seed;
  }
}

TEST(SamplePlacement, ProgressivePassesAddSamplesAndKeepOldOnes) {
  const int w = 96, h = 64;
  const Image a = exponential_ramp(w, h);
  Image b = a;
  // b >= a everywhere: raised (into several layers) on the right, equal on the left, clamped
  // high in one block.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x >= w / 3) b.at(x, y, 0) = a.at(x, y, 0) * 3.0f + 0.5f;
      if (x >= 80 && y < 16) b.at(x, y, 0) = 200.0f;
    }
  const uint64_t seed = 11;
  const std::vector<PlacedSample> all_b = place_image_samples(Image(), b, seed);
  const std::vector<PlacedSample> all_a = place_image_samples(Image(), a, seed);
  const std::vector<PlacedSample> a_to_b = place_image_samples(a, b, seed);
  EXPECT_GT(all_a.size(), 1000u);
  EXPECT_GT(a_to_b.size(), 1000u);
  EXPECT_TRUE(place_image_samples(a, a, seed).empty());
  EXPECT_TRUE(place_image_samples(b, b, seed).empty());

  std::vector<uint64_t> union_ids = ids_of(all_a);
  const std::vector<uint64_t> added = ids_of(a_to_b);
  union_ids.insert(union_ids.end(), added.begin(), added.end());
  std::vector<uint64_t> sorted_union = union_ids;
  std::sort(sorted_union.begin(), sorted_union.end());
  EXPECT_EQ(std::adjacent_find(sorted_union.begin(), sorted_union.end()), sorted_union.end()) << "a sample placed twice";
  std::vector<uint64_t> b_ids = ids_of(all_b);
  std::sort(b_ids.begin(), b_ids.end());
  EXPECT_EQ(std::adjacent_find(b_ids.begin(), b_ids.end()), b_ids.end()) << "duplicate id in one pass";
  EXPECT_EQ(sorted_union, b_ids);

  // An id names the same sample (position, rank) in every pass.
  std::vector<std::tuple<uint64_t, float, float, uint32_t>> keyed_b, keyed_union;
  for (const PlacedSample& p : all_b) keyed_b.emplace_back(p.id, p.film.x, p.film.y, p.rank);
  for (const auto* v : {&all_a, &a_to_b})
    for (const PlacedSample& p : *v) keyed_union.emplace_back(p.id, p.film.x, p.film.y, p.rank);
  std::sort(keyed_b.begin(), keyed_b.end());
  std::sort(keyed_union.begin(), keyed_union.end());
  EXPECT_EQ(keyed_b, keyed_union);

  // Sorted by tile, then rank.
  for (size_t i = 1; i < all_b.size(); ++i)
    ASSERT_LT(std::make_pair(all_b[i - 1].tile, all_b[i - 1].rank), std::make_pair(all_b[i].tile, all_b[i].rank)) << i;
}

TEST(SamplePlacement, DeterministicPerSeed) {
  const Image d = exponential_ramp(64, 48);
  const std::vector<PlacedSample> s1 = place_image_samples(Image(), d, 5), s2 = place_image_samples(Image(), d, 5);
  const std::vector<PlacedSample> s3 = place_image_samples(Image(), d, 6);
  ASSERT_EQ(s1.size(), s2.size());
  for (size_t i = 0; i < s1.size(); ++i) {
    EXPECT_EQ(s1[i].id, s2[i].id);
    EXPECT_EQ(s1[i].film, s2[i].film);
  }
  std::set<std::pair<float, float>> p1, p3;
  for (const PlacedSample& p : s1) p1.insert({p.film.x, p.film.y});
  for (const PlacedSample& p : s3) p3.insert({p.film.x, p.film.y});
  size_t shared = 0;
  for (const auto& p : p3) shared += p1.count(p);
  EXPECT_LT(shared, s3.size() / 100) << "another seed should shift the tiling";
}

// Chebyshev distance from (x, y) to the nearest pixel of `mask`.
int chebyshev_to(const std::vector<std::pair<int, int>>& mask, int x, int y) {
  int best = std::numeric_limits<int>::max();
  for (auto [mx, my] : mask) best = std::min(best, std::max(std::abs(x - mx), std::abs(y - my)));
  return best;
}

TEST(SamplePlacement, SafeDensityIsBoundedAndDecays) {
  const int w = 64, h = 48, k = 12;
  const float background = 0.01f, spot = 40.0f, scale = 1.0f;
  Image d(w, h, 1, background);
  std::vector<std::pair<int, int>> dense;
  for (int y = 20; y < 22; ++y)
    for (int x = 30; x < 32; ++x) {
      d.at(x, y, 0) = spot;
      dense.push_back({x, y});
    }
  const Image s = reconstruction_safe_density(d, scale, k);
  ASSERT_EQ(s.width, w);
  ASSERT_EQ(s.height, h);
  ASSERT_EQ(s.channels, 1);
  // The construction (windows of Chebyshev radius r = 1, 2, 4, ..., each capped at
  // K / (pi (0.75 r)^2)) bounds a pixel at Chebyshev distance c from the spot by
  // K / (pi (1.5 c)^2) <= raise <= K / (pi (0.75 c)^2), both capped at the spot's density.
  const double reach2 = double(k) / 3.14159265;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float v = s.at(x, y, 0);
      ASSERT_TRUE(std::isfinite(v));
      EXPECT_GE(v, scale * d.at(x, y, 0));
      const int c = chebyshev_to(dense, x, y);
      if (c == 0) {
        EXPECT_FLOAT_EQ(v, spot);
        continue;
      }
      const double lower = std::min<double>(spot, reach2 / (2.25 * c * c));
      const double upper = std::min<double>(spot, reach2 / (0.5625 * c * c));
      EXPECT_GE(v, std::max<double>(background, lower) * (1 - 1e-5)) << x << "," << y << " c " << c;
      EXPECT_LE(v, std::max<double>(background, upper) * (1 + 1e-5)) << x << "," << y << " c " << c;
    }
  // Decays away from the spot along a row, and is raised well above the background nearby.
  for (int x = 32; x + 1 < w; ++x) EXPECT_GE(s.at(x, 20, 0), s.at(x + 1, 20, 0)) << x;
  EXPECT_GT(s.at(33, 20, 0), 1.0f);
  EXPECT_GT(s.at(40, 20, 0), 2 * background);  // 9 px away: K / (pi 12^2) = 0.0265
  EXPECT_FLOAT_EQ(s.at(63, 47, 0), background);
}

// The construction by brute force: for r = 1, 2, 4, ..., the max over the Chebyshev window of
// radius r (clipped to the image), capped at K / (pi (0.75 r)^2), until the cap is at or below
// the least density. The filters' result must be the same, bit for bit (max is exact).
TEST(SamplePlacement, SafeDensityMatchesBruteForceOnOddSizes) {
  // One SafeDensity serves every scale (its windows are the unscaled density's): each scale's
  // image against the definition, which stops at that scale's own floor.
  for (const auto [w, h] : {std::pair{37, 23}, std::pair{5, 70}, std::pair{130, 3}}) {
    Image d(w, h, 1, 0.0f);
    Rng rng{uint64_t(w), uint64_t(h)};
    for (float& v : d.pixels) {
      const float u = rng.next_float();
      v = u < 0.02f ? 3.0f * rng.next_float() : 0.002f + 0.01f * u;  // sparse spikes on a low floor
    }
    const int k = 12;
    const SafeDensity safe(d, k);
    for (float scale : {1.0f, 0.05f, 3.0f, 40.0f}) {
      const Image got = scale == 1.0f ? reconstruction_safe_density(d, 1.0f, k) : safe.at_scale(scale);
      Image want = d;
      float floor_rho = 3e38f;
      for (float& v : want.pixels) {
        v = std::clamp(v * scale, kMinImageDensity, kMaxImageDensity);
        floor_rho = std::min(floor_rho, v);
      }
      const Image base = want;
      const float reach2 = float(k) / 3.14159265f;
      for (int r = 1;; r *= 2) {
        const float d75 = 0.75f * float(r);
        const float limit = reach2 / (d75 * d75);
        if (limit <= floor_rho || r > std::max(w, h)) break;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            float m = 0.0f;
            for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy)
              for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) m = std::max(m, base.at(xx, yy, 0));
            want.at(x, y, 0) = std::max(want.at(x, y, 0), std::min(m, limit));
          }
      }
      ASSERT_EQ(got.pixels.size(), want.pixels.size());
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          ASSERT_EQ(got.at(x, y, 0), want.at(x, y, 0)) << w << "x" << h << " scale " << scale << " at " << x << "," << y;
    }
  }
}

TEST(SamplePlacement, SafeDensityAtDegenerateScalesIsFiniteAndClamped) {
  // 0 x inf and inf x 0 are the floor, as an invalid density is; a NaN or negative scale is 0.
  Image d(8, 8, 1, 0.5f);
  d.at(1, 1, 0) = std::numeric_limits<float>::infinity();
  d.at(2, 2, 0) = std::nanf("");
  d.at(3, 3, 0) = -2.0f;
  d.at(4, 4, 0) = 0.0f;
  const SafeDensity safe(d, 12);
  for (float scale : {0.0f, std::numeric_limits<float>::infinity(), std::nanf(""), -3.0f, 1e-30f, 1e30f}) {
    const Image s = safe.at_scale(scale);
    for (float v : s.pixels) {
      ASSERT_TRUE(std::isfinite(v)) << "scale " << scale;
      ASSERT_GE(v, kMinImageDensity) << "scale " << scale;
      ASSERT_LE(v, kMaxImageDensity) << "scale " << scale;
    }
  }
  // Scale 0 (and NaN, negative): nothing but the floor anywhere.
  for (float v : safe.at_scale(std::nanf("")).pixels) EXPECT_EQ(v, kMinImageDensity);
  // Infinite scale: every valid positive density at the cap, and the invalid pixels raised by
  // their neighbourhood (the windows' limit) but finite.
  EXPECT_EQ(safe.at_scale(std::numeric_limits<float>::infinity()).at(6, 6, 0), kMaxImageDensity);
}

TEST(SamplePlacement, SafeDensityMonotoneInScale) {
  const int w = 64, h = 48;
  Image d = exponential_ramp(w, h);
  Rng rng(3, 4);
  for (int i = 0; i < 20; ++i) d.at(int(rng.next_float() * w), int(rng.next_float() * h), 0) = 30.0f * rng.next_float();
  Image previous = reconstruction_safe_density(d, 0.0f, 12);
  for (float scale : {0.01f, 0.1f, 0.5f, 1.0f, 2.0f, 4.0f, 16.0f, 1000.0f}) {
    const Image s = reconstruction_safe_density(d, scale, 12);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        ASSERT_GE(s.at(x, y, 0), previous.at(x, y, 0)) << "scale " << scale << " at " << x << "," << y;
        ASSERT_GE(s.at(x, y, 0), std::min(kMaxImageDensity, scale * d.at(x, y, 0)) * (1 - 1e-6f));
        ASSERT_LE(s.at(x, y, 0), kMaxImageDensity);
      }
    previous = s;
  }
}

TEST(SamplePlacement, SafeDensityFiniteOnOddInput) {
  // Zero density is raised to the floor (at least one sample per tile).
  Image d(20, 10, 1, 0.0f);
  for (float v : reconstruction_safe_density(d, 1.0f, 12).pixels) EXPECT_EQ(v, kMinImageDensity);
  d.at(3, 3, 0) = std::numeric_limits<float>::quiet_NaN();
  d.at(10, 5, 0) = 1e30f;
  d.at(15, 2, 0) = -5.0f;
  for (int k : {0, 1, 12, 1000}) {
    const Image s = reconstruction_safe_density(d, 1.0f, k);
    for (float v : s.pixels) {
      EXPECT_TRUE(std::isfinite(v));
      EXPECT_GE(v, kMinImageDensity);
      EXPECT_LE(v, kMaxImageDensity);
    }
    EXPECT_EQ(s.at(10, 5, 0), kMaxImageDensity) << "huge density clamps to the maximum";
  }
  EXPECT_EQ(reconstruction_safe_density(Image(), 1.0f, 12).pixels.size(), 0u);
}

}  // namespace
}  // namespace fdof
