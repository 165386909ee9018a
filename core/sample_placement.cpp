#include "core/sample_placement.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>

#include "core/sampling.h"

namespace fdof {
namespace {

// Squared distance on the unit torus.
float torus_distance2(glm::vec2 a, glm::vec2 b) {
  glm::vec2 d = glm::abs(a - b);
  d = glm::min(d, glm::vec2(1.0f) - d);
  return glm::dot(d, d);
}

// Points on the unit torus bucketed in a uniform grid, for nearest-point queries.
struct TorusGrid {
  int cells = 1;
  std::vector<std::vector<int>> buckets;
  const std::vector<glm::vec2>* points = nullptr;

  TorusGrid(int cells_per_side, const std::vector<glm::vec2>& pts)
      : cells(cells_per_side), buckets(size_t(cells_per_side) * cells_per_side), points(&pts) {}
  int cell_of(float u) const { return std::min(cells - 1, int(u * float(cells))); }
  void insert(int index) {
    const glm::vec2 p = (*points)[index];
    buckets[size_t(cell_of(p.y)) * cells + cell_of(p.x)].push_back(index);
  }
  // Squared distance from q to its nearest point (infinity when empty).
  float nearest_distance2(glm::vec2 q) const {
    const int cx = cell_of(q.x), cy = cell_of(q.y);
    const float h = 1.0f / float(cells);
    float best = INFINITY;
    const int max_ring = cells / 2 + 1;
    for (int r = 0; r <= max_ring; ++r) {
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          if (std::max(std::abs(dx), std::abs(dy)) != r) continue;  // the ring's cells only
          const int x = ((cx + dx) % cells + cells) % cells;
          const int y = ((cy + dy) % cells + cells) % cells;
          for (int i : buckets[size_t(y) * cells + x]) best = std::min(best, torus_distance2(q, (*points)[i]));
        }
      // Points in rings beyond r are at least r cells away.
      const float bound = float(r) * h;
      if (bound * bound >= best) break;
    }
    return best;
  }
};

}  // namespace

std::vector<glm::vec2> make_ranked_tile(int count, int candidates_per_point, uint64_t seed) {
  std::vector<glm::vec2> points;
  if (count <= 0) return points;
  points.reserve(size_t(count));
  Rng rng(seed, 0x7113);
  TorusGrid grid(std::max(1, int(std::sqrt(double(count)))), points);
  points.push_back({rng.next_float(), rng.next_float()});
  grid.insert(0);
  for (int n = 1; n < count; ++n) {
    const int candidates = std::max(1, candidates_per_point) * n + 1;
    glm::vec2 best_point(0.0f);
    float best_distance = -1.0f;
    for (int c = 0; c < candidates; ++c) {
      const glm::vec2 q(rng.next_float(), rng.next_float());
      const float d = grid.nearest_distance2(q);
      if (d > best_distance) {
        best_distance = d;
        best_point = q;
      }
    }
    points.push_back(best_point);
    grid.insert(n);
  }
  return points;
}

const std::vector<glm::vec2>& ranked_blue_noise_tile() {
  // Stored rather than built on first use: building it takes about 0.09 s, which the first
  // image of every process would pay. SamplePlacement tests that it is make_ranked_tile's.
  static const glm::vec2 kPoints[] = {
#include "core/ranked_tile_data.inc"
  };
  static_assert(sizeof(kPoints) / sizeof(kPoints[0]) == kTilePoints);
  static const std::vector<glm::vec2> tile(std::begin(kPoints), std::end(kPoints));
  return tile;
}

namespace {

constexpr float kTileArea = float(kTilePixels * kTilePixels);  // pixels
constexpr int kMaxLayers = int(kMaxImageDensity * kTileArea) / kTilePoints;

float clamped_density(const Image& density, int x, int y) {
  const float rho = density.at(x, y, 0);
  if (std::isnan(rho)) return 0.0f;
  return std::clamp(rho, 0.0f, kMaxImageDensity);  // +inf: the most there is
}

// Offset of layer j's tiling, pixels in [0, kTilePixels)^2: each layer shifted independently so
// that layers stacked for densities above 4 per pixel do not repeat one another.
glm::vec2 layer_offset(uint64_t seed, int layer) {
  Rng rng(hash_keys(seed, uint64_t(layer), 0x1a7e6ULL), 0);
  return glm::vec2(rng.next_float(), rng.next_float()) * float(kTilePixels);
}

}  // namespace

std::vector<PlacedSample> place_image_samples(const Image& density_lo, const Image& density_hi, uint64_t seed) {
  const int w = density_hi.width, h = density_hi.height;
  std::vector<PlacedSample> out;
  if (w <= 0 || h <= 0) return out;
  const bool has_lo = density_lo.width == w && density_lo.height == h;
  const std::vector<glm::vec2>& tile = ranked_blue_noise_tile();
  // One more tile on each side covers the shifted tilings.
  const int tiles_x = w / kTilePixels + 2, tiles_y = h / kTilePixels + 2;
  // The densest pixel a tile touches bounds the ranks worth looking at: the max over blocks of
  // kBlock pixels, read for the blocks a tile overlaps (an upper bound: each point is still
  // tested against its own pixel's density). Before, every one of the 16 layers of every tile
  // read its 17 x 17 pixels, most of a sparse pass's placement.
  constexpr int kBlock = 8;
  const int blocks_x = (w + kBlock - 1) / kBlock, blocks_y = (h + kBlock - 1) / kBlock;
  std::vector<float> block_max(size_t(blocks_x) * size_t(blocks_y), 0.0f);
  tbb::parallel_for(0, blocks_y, [&](int by) {
    for (int y = by * kBlock; y < std::min(h, (by + 1) * kBlock); ++y)
      for (int x = 0; x < w; ++x) {
        float& m = block_max[size_t(by) * blocks_x + size_t(x / kBlock)];
        m = std::max(m, clamped_density(density_hi, x, y));
      }
  });
  const std::array<glm::vec2, kMaxLayers> offsets = [&] {
    std::array<glm::vec2, kMaxLayers> o;
    for (int layer = 0; layer < kMaxLayers; ++layer) o[size_t(layer)] = layer_offset(seed, layer);
    return o;
  }();
  std::vector<std::vector<PlacedSample>> rows(static_cast<size_t>(tiles_y));
  tbb::parallel_for(0, tiles_y, [&](int ty) {
    std::vector<PlacedSample>& row = rows[size_t(ty)];
    for (int tx = 0; tx < tiles_x; ++tx)
      for (int layer = 0; layer < kMaxLayers; ++layer) {
        const glm::vec2 origin = glm::vec2(float(tx - 1), float(ty - 1)) * float(kTilePixels) + offsets[size_t(layer)];
        const int x0 = std::max(0, int(std::floor(origin.x))), y0 = std::max(0, int(std::floor(origin.y)));
        const int x1 = std::min(w, int(std::ceil(origin.x)) + kTilePixels), y1 = std::min(h, int(std::ceil(origin.y)) + kTilePixels);
        if (x0 >= x1 || y0 >= y1) continue;
        float max_rho = 0.0f;
        for (int by = y0 / kBlock; by <= (y1 - 1) / kBlock; ++by)
          for (int bx = x0 / kBlock; bx <= (x1 - 1) / kBlock; ++bx)
            max_rho = std::max(max_rho, block_max[size_t(by) * blocks_x + size_t(bx)]);
        const int rank_end = std::min(kTilePoints, int(std::ceil(max_rho * kTileArea)) - layer * kTilePoints);
        for (int i = 0; i < rank_end; ++i) {
          const glm::vec2 film = origin + tile[size_t(i)] * float(kTilePixels);
          if (!(film.x >= 0.0f && film.y >= 0.0f && film.x < float(w) && film.y < float(h))) continue;
          const int px = std::min(w - 1, int(film.x)), py = std::min(h - 1, int(film.y));
          const float rank = float(layer * kTilePoints + i);
          const bool kept_hi = rank < clamped_density(density_hi, px, py) * kTileArea;
          const bool kept_lo = has_lo && rank < clamped_density(density_lo, px, py) * kTileArea;
          if (!kept_hi || kept_lo) continue;
          const uint64_t id = ((uint64_t(layer) * uint64_t(tiles_y) + uint64_t(ty)) * uint64_t(tiles_x) + uint64_t(tx)) *
                                  uint64_t(kTilePoints) + uint64_t(i);
          row.push_back({film, id, uint32_t(ty * tiles_x + tx), uint32_t(layer * kTilePoints + i)});
        }
      }
  });
  size_t total = 0;
  for (const auto& r : rows) total += r.size();
  out.reserve(total);
  for (const auto& r : rows) out.insert(out.end(), r.begin(), r.end());
  return out;
}

double expected_image_samples(const Image& density) {
  double sum = 0.0;
  for (int y = 0; y < density.height; ++y)
    for (int x = 0; x < density.width; ++x) sum += double(clamped_density(density, x, y));
  return sum;
}

namespace {

// Max of in[0..n) over the window [i - r, i + r] for each i, in O(n + r) without a branch (van
// Herk / Gil-Werman): over the row padded by r on both sides, a prefix and a suffix max per block
// of 2r + 1, the window's max the larger of the two it spans. A monotonic queue's pops
// mispredicted, and rows were most of the filter's time.
void sliding_max(const float* in, float* out, int n, int r, std::vector<float>& prefix, std::vector<float>& suffix) {
  const int s = 2 * r + 1, padded = n + 2 * r;
  prefix.resize(size_t(padded));
  suffix.resize(size_t(padded));
  constexpr float kNone = std::numeric_limits<float>::lowest();
  // The padded row in suffix first (its own pass reads it in place, from the end).
  std::fill(suffix.begin(), suffix.begin() + r, kNone);
  std::copy(in, in + n, suffix.begin() + r);
  std::fill(suffix.begin() + r + n, suffix.end(), kNone);
  for (int b = 0; b < padded; b += s) {
    const int e = std::min(padded, b + s);
    float m = kNone;
    for (int p = b; p < e; ++p) prefix[size_t(p)] = m = std::max(m, suffix[size_t(p)]);
    m = kNone;
    for (int p = e - 1; p >= b; --p) suffix[size_t(p)] = m = std::max(m, suffix[size_t(p)]);
  }
  // Output i is the window of padded positions [i, i + 2r].
  for (int i = 0; i < n; ++i) out[i] = std::max(suffix[size_t(i)], prefix[size_t(i + 2 * r)]);
}

// Max over a (2r+1)-pixel square window, separably.
Image max_filter(const Image& in, int r) {
  const int w = in.width, h = in.height;
  Image tmp(w, h, 1), out(w, h, 1);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    std::vector<float> prefix, suffix;
    for (int y = rows.begin(); y != rows.end(); ++y)
      sliding_max(&in.pixels[size_t(y) * w], &tmp.pixels[size_t(y) * w], w, r, prefix, suffix);
  });
  // Down the columns by whole rows (van Herk / Gil-Werman in blocks of 2r + 1 rows: a prefix and
  // a suffix max per block, the window's max the larger of the two it spans), in strips of
  // columns: a column at a time strode through memory a row apart, and cost most of the filter.
  constexpr int kStrip = 64;
  const int s = 2 * r + 1, n = h + 2 * r;  // rows padded by r on both sides
  tbb::parallel_for(0, (w + kStrip - 1) / kStrip, [&](int strip) {
    const int x0 = strip * kStrip, nx = std::min(kStrip, w - x0);
    std::vector<float> prefix(size_t(n) * size_t(nx)), suffix(size_t(n) * size_t(nx));
    const auto padded_row = [&](int yp) { return yp >= r && yp < h + r ? &tmp.pixels[size_t(yp - r) * w + size_t(x0)] : nullptr; };
    constexpr float kNone = std::numeric_limits<float>::lowest();
    for (int yp = 0; yp < n; ++yp) {
      const float* src = padded_row(yp);
      float* g = &prefix[size_t(yp) * nx];
      const float* above = yp % s == 0 ? nullptr : g - nx;
      for (int x = 0; x < nx; ++x) {
        const float v = src ? src[x] : kNone;
        g[x] = above ? std::max(above[x], v) : v;
      }
    }
    for (int yp = n - 1; yp >= 0; --yp) {
      const float* src = padded_row(yp);
      float* f = &suffix[size_t(yp) * nx];
      const float* below = (yp % s == s - 1 || yp == n - 1) ? nullptr : f + nx;
      for (int x = 0; x < nx; ++x) {
        const float v = src ? src[x] : kNone;
        f[x] = below ? std::max(below[x], v) : v;
      }
    }
    // Output row y is the window of padded rows [y, y + 2r].
    for (int y = 0; y < h; ++y) {
      const float* f = &suffix[size_t(y) * nx];
      const float* g = &prefix[size_t(y + 2 * r) * nx];
      float* o = &out.pixels[size_t(y) * w + size_t(x0)];
      for (int x = 0; x < nx; ++x) o[x] = std::max(f[x], g[x]);
    }
  });
  return out;
}

}  // namespace

Image reconstruction_safe_density(const Image& density, float scale, int neighbours) {
  return SafeDensity(density, neighbours).at_scale(scale);
}

SafeDensity::SafeDensity(const Image& density, int neighbours)
    : raw_(density.width, density.height, 1, 0.0f), reach2_(float(std::max(neighbours, 1)) / 3.14159265f) {
  const int w = density.width, h = density.height;
  if (w <= 0 || h <= 0) return;
  for (size_t i = 0; i < raw_.pixels.size(); ++i) {
    const float rho = density.pixels[i * size_t(density.channels)];
    raw_.pixels[i] = rho > 0.0f ? rho : 0.0f;  // NaN too: each becomes kMinImageDensity
  }
  // Windows of radius 1, 2, 4, ... built by chaining max filters; a feature inside the window
  // of radius r but outside that of r/2 is at a distance of at least r/2 (Chebyshev), taken as
  // 0.75 r, and gets at most the density K / (pi (0.75 r)^2). Kept while that limit is above
  // the lowest density any scale can give.
  Image window = raw_;
  int radius = 0;
  for (int step = 1;; step = std::max(1, radius)) {
    window = max_filter(window, step);
    radius += step;
    const float d = 0.75f * float(radius);
    if (reach2_ / (d * d) <= kMinImageDensity || radius > std::max(w, h)) break;
    windows_.emplace_back(radius, window);
  }
}

Image SafeDensity::at_scale(float scale) const {
  const int w = raw_.width, h = raw_.height;
  Image out(w, h, 1, 0.0f);
  if (w <= 0 || h <= 0) return out;
  // As the definition: a NaN product (0 x inf) is the floor; a scale that is not positive is 0.
  const float s = scale > 0.0f ? scale : 0.0f;
  const auto scaled = [s](float rho) {
    const float v = rho * s;
    return std::isnan(v) ? kMinImageDensity : std::clamp(v, kMinImageDensity, kMaxImageDensity);
  };
  const size_t n = out.pixels.size();
  constexpr size_t kChunk = 16384;
  const size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<float> chunk_floor(chunks);
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
    float f = kMaxImageDensity;
    for (size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      out.pixels[i] = scaled(raw_.pixels[i]);
      f = std::min(f, out.pixels[i]);
    }
    chunk_floor[c] = f;
  });
  const float floor_rho = *std::min_element(chunk_floor.begin(), chunk_floor.end());
  for (const auto& [radius, window] : windows_) {
    const float d = 0.75f * float(radius);
    const float limit = reach2_ / (d * d);
    if (limit <= floor_rho) break;
    tbb::parallel_for(size_t(0), chunks, [&, &window = window](size_t c) {
      for (size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i)
        out.pixels[i] = std::max(out.pixels[i], std::min(scaled(window.pixels[i]), limit));
    });
  }
  return out;
}

}  // namespace fdof
