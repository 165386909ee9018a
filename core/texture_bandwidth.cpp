#include "core/texture_bandwidth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <emmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstddef>
#include <string>
#include <utility>

#include "core/error.h"
#include "core/simd.h"

namespace fdof {
namespace {

// Squares of luminances up to this stay finite in float, and so do sums of a few of them.
constexpr float kMaxLuminance = 1e15f;
constexpr size_t kMaxTexels = size_t(1) << 28;

// Texels `first` to first + count - 1 (row-major), their luminance made finite and bounded.
void texel_luminances(const Texture& texture, size_t first, size_t count, float* out) {
  texture_luminance_span(texture, first, count, out);
  for (size_t i = 0; i < count; ++i) out[i] = std::isfinite(out[i]) ? std::clamp(out[i], -kMaxLuminance, kMaxLuminance) : 0.0f;
}

// Number of level-0 texels that texel i of a level with n texels (along one axis) covers.
inline int texel_extent(int size0, int n, int level, int i) {
  return i == n - 1 ? size0 - (i << level) : (1 << level);
}

// Children of texel p of the coarser level, along one axis: [first, end).
inline void children(int p, int n_coarse, int n_fine, int& first, int& end) {
  first = 2 * p;
  end = p == n_coarse - 1 ? n_fine : first + 2;
}

struct LevelGeometry {
  int size0_x, size0_y;  // level 0
  int nx, ny;            // this level (the finer one of a reduction)
  int px, py;            // the next coarser level
  int level;
};

// Parents 0 to count - 1 of a row whose children all come in 2x2 of one area (every parent of
// a full pair of child rows but the row's last): reduce_level's area-weighted sums with the
// areas, powers of two, cancelled (the same bits), two parents to an SSE2 register of doubles.
// Returns how many it did (an even number); the rest are left to reduce_level's own loop.
// `var_top` and `var_bottom` are null at level 0 (no child variances).
int reduce_full_parents(const float* top, const float* bottom, const float* var_top, const float* var_bottom, int count,
                        float* mean_out, float* variance_out, float* energy_out) {
  const __m128d quarter = _mm_set1_pd(0.25);  // x / 4 and x * 0.25 round alike
  const auto evens = [](__m128 v) { return _mm_cvtps_pd(_mm_shuffle_ps(v, v, _MM_SHUFFLE(2, 0, 2, 0))); };
  const auto odds = [](__m128 v) { return _mm_cvtps_pd(_mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 1, 3, 1))); };
  int p = 0;
  for (; p + 2 <= count; p += 2) {
    // Children a0 a1 / a2 a3 of parent p, b0 b1 / b2 b3 of parent p + 1.
    const __m128 t = _mm_loadu_ps(top + 2 * p), b = _mm_loadu_ps(bottom + 2 * p);
    const __m128d l0 = evens(t), l1 = odds(t), l2 = evens(b), l3 = odds(b);
    const __m128d ref = l0;
    __m128d shift = _mm_add_pd(_mm_sub_pd(l0, ref), _mm_sub_pd(l1, ref));
    shift = _mm_add_pd(shift, _mm_sub_pd(l2, ref));
    shift = _mm_add_pd(shift, _mm_sub_pd(l3, ref));
    const __m128d mean = _mm_add_pd(ref, _mm_mul_pd(shift, quarter));
    const __m128d d0 = _mm_sub_pd(l0, mean), d1 = _mm_sub_pd(l1, mean), d2 = _mm_sub_pd(l2, mean), d3 = _mm_sub_pd(l3, mean);
    __m128d energy = _mm_add_pd(_mm_setzero_pd(), _mm_mul_pd(d0, d0));
    energy = _mm_add_pd(energy, _mm_mul_pd(d1, d1));
    energy = _mm_add_pd(energy, _mm_mul_pd(d2, d2));
    energy = _mm_add_pd(energy, _mm_mul_pd(d3, d3));
    energy = _mm_mul_pd(energy, quarter);
    __m128d inner = _mm_setzero_pd();
    if (var_top != nullptr) {
      const __m128 vt = _mm_loadu_ps(var_top + 2 * p), vb = _mm_loadu_ps(var_bottom + 2 * p);
      inner = _mm_add_pd(_mm_add_pd(_mm_add_pd(evens(vt), odds(vt)), evens(vb)), odds(vb));
      inner = _mm_mul_pd(inner, quarter);
    }
    _mm_storel_pi(reinterpret_cast<__m64*>(mean_out + p), _mm_cvtpd_ps(mean));
    _mm_storel_pi(reinterpret_cast<__m64*>(variance_out + p), _mm_cvtpd_ps(_mm_add_pd(inner, energy)));
    _mm_storel_pi(reinterpret_cast<__m64*>(energy_out + p), _mm_cvtpd_ps(energy));
  }
  return p;
}

// One reduction of level g.level to the next: for each parent, the area-weighted mean and
// variance of its children, and their detail energy (their variance about the parent).
// rows(y, scratch) gives child row y's luminances and variances (nullptr: all 0), filling
// `scratch` if it has to (a parent's 1 to 3 child rows each get their own).
template <class Rows>
void reduce_level(const LevelGeometry& g, const Rows& rows, std::vector<float>& parent_mean,
                  std::vector<float>& parent_variance, std::vector<float>& parent_energy) {
  parent_mean.assign(size_t(g.px) * size_t(g.py), 0.0f);
  parent_variance.assign(size_t(g.px) * size_t(g.py), 0.0f);
  parent_energy.assign(size_t(g.px) * size_t(g.py), 0.0f);
  const int full = 1 << g.level;  // a texel's extent along an axis, but for the last one
  // Each parent row is independent; small levels run inline (one chunk).
  const size_t grain = std::max<size_t>(1, size_t(16384) / size_t(std::max(1, g.nx)));
  tbb::parallel_for(tbb::blocked_range<int>(0, g.py, grain), [&](const tbb::blocked_range<int>& range) {
    std::vector<float> scratch[3];
    for (int py = range.begin(); py < range.end(); ++py) {
      int y0, y1;
      children(py, g.py, g.ny, y0, y1);
      const float* lum_row[3] = {};
      const float* var_row[3] = {};
      for (int y = y0; y < y1; ++y) {
        const auto [l, v] = rows(y, scratch[y - y0]);
        lum_row[y - y0] = l;
        var_row[y - y0] = v;
      }
      const bool rows_full = y1 - y0 == 2 && texel_extent(g.size0_y, g.ny, g.level, y0 + 1) == full;
      const size_t row = size_t(py) * size_t(g.px);
      // Every parent but a row's last has two children of full extent along x.
      int px = rows_full ? reduce_full_parents(lum_row[0], lum_row[1], var_row[0], var_row[1], g.px - 1, &parent_mean[row],
                                               &parent_variance[row], &parent_energy[row])
                         : 0;
      for (; px < g.px; ++px) {
        int x0, x1;
        children(px, g.px, g.nx, x0, x1);
        double l[9] = {}, v[9] = {}, a[9] = {};
        int k = 0;
        double area = 0.0;
        for (int y = y0; y < y1; ++y) {
          const double ay = texel_extent(g.size0_y, g.ny, g.level, y);
          for (int x = x0; x < x1; ++x, ++k) {
            l[k] = lum_row[y - y0][x];
            v[k] = var_row[y - y0] ? double(var_row[y - y0][x]) : 0.0;
            a[k] = ay * double(texel_extent(g.size0_x, g.nx, g.level, x));
            area += a[k];
          }
        }
        // Offsets from the first child: equal children give exactly that child's value and
        // exactly zero variance, and large means do not swamp small variations.
        const double ref = l[0];
        double shift = 0.0;
        for (int i = 0; i < k; ++i) shift += a[i] * (l[i] - ref);
        const double mean = ref + shift / area;
        double energy = 0.0, inner = 0.0;
        for (int i = 0; i < k; ++i) {
          const double d = l[i] - mean;
          energy += a[i] * d * d;
          inner += a[i] * v[i];
        }
        energy /= area;
        inner /= area;
        const size_t p = size_t(py) * size_t(g.px) + size_t(px);
        parent_mean[p] = float(mean);
        parent_variance[p] = float(inner + energy);
        parent_energy[p] = float(energy);
      }
    }
  });
}

// Max of `fine` (level with nx x ny texels) over each texel of the next coarser level.
std::vector<float> reduce_max(const std::vector<float>& fine, int nx, int ny, int px, int py) {
  std::vector<float> coarse(size_t(px) * size_t(py), 0.0f);
  for (int cy = 0; cy < py; ++cy) {
    int y0, y1;
    children(cy, py, ny, y0, y1);
    for (int cx = 0; cx < px; ++cx) {
      int x0, x1;
      children(cx, px, nx, x0, x1);
      float m = 0.0f;
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) m = std::max(m, fine[size_t(y) * size_t(nx) + size_t(x)]);
      }
      coarse[size_t(cy) * size_t(px) + size_t(cx)] = m;
    }
  }
  return coarse;
}

// Level `m`'s texels that the footprint touches along one axis: 1 or 2 distinct indices.
struct Span {
  int index[2] = {0, 0};
  int count = 1;
};

// coordinate: uv component; footprint_texels: side of the footprint (>= 0, and <= 2^m unless
// the level has a single texel along the axis).
Span footprint_span(float coordinate, float footprint_texels, int size0, int n, int m) {
  Span span;
  if (n <= 1) return span;
  const double u = std::isfinite(coordinate) ? double(coordinate) : 0.0;
  const double centre = (u - std::floor(u)) * double(size0);
  const double half = 0.5 * double(footprint_texels);
  // Level-0 texels the square overlaps with positive length; a point still touches its texel.
  const double first = std::floor(centre - half);
  const double last = std::max(first, std::ceil(centre + half) - 1.0);
  auto level_index = [&](double texel) {
    const double wrapped = texel - double(size0) * std::floor(texel / double(size0));
    const int x = std::clamp(int(wrapped), 0, size0 - 1);
    return std::min(x >> m, n - 1);
  };
  span.index[0] = level_index(first);
  span.index[1] = level_index(last);
  span.count = span.index[0] == span.index[1] ? 1 : 2;
  return span;
}

// Finest level whose texels span the footprint, capped at the top level.
int footprint_level(int levels, float footprint_texels) {
  int m = 0;
  while (m < levels - 1 && double(1 << m) < double(footprint_texels)) ++m;
  return m;
}

float sanitized_footprint(float footprint_texels) {
  return footprint_texels > 0.0f ? footprint_texels : 0.0f;  // NaN and negatives: a point
}

}  // namespace

float detail_level_bandwidth(int level) { return std::ldexp(0.5f, -level); }

TextureBandwidth make_texture_bandwidth(const Texture& texture) {
  TextureBandwidth bw;
  if (texture.width <= 0 || texture.height <= 0) return bw;
  if (size_t(texture.width) * size_t(texture.height) > kMaxTexels) {
    throw InputError(texture.name, "texture bandwidth",
                     "texture of " + std::to_string(texture.width) + "x" + std::to_string(texture.height) +
                         " texels is larger than 2^28 texels");
  }
  const int w = texture.width, h = texture.height;
  bw.width = w;
  bw.height = h;
  for (int l = 0;; ++l) {
    const int lw = std::max(1, w >> l), lh = std::max(1, h >> l);
    bw.level_width.push_back(lw);
    bw.level_height.push_back(lh);
    if (lw == 1 && lh == 1) break;
  }
  const int levels = int(bw.level_width.size());
  bw.detail_energy.resize(size_t(levels));
  bw.level_mean.resize(size_t(levels));
  bw.level_variance.resize(size_t(levels));
  bw.max_energy.resize(size_t(levels));
  bw.detail_energy[size_t(levels - 1)].assign(1, 0.0f);

  if (levels == 1) {
    texel_luminances(texture, 0, 1, &bw.mean_luminance);
    return bw;
  }

  for (int l = 0; l + 1 < levels; ++l) {
    const LevelGeometry g{w, h, bw.level_width[l], bw.level_height[l], bw.level_width[l + 1],
                          bw.level_height[l + 1], l};
    if (l == 0) {
      // Level 0: each child row read from the texture in one span.
      const auto rows = [&](int y, std::vector<float>& scratch) {
        scratch.resize(size_t(w));
        texel_luminances(texture, size_t(y) * size_t(w), size_t(w), scratch.data());
        return std::pair<const float*, const float*>(scratch.data(), nullptr);
      };
      reduce_level(g, rows, bw.level_mean[1], bw.level_variance[1], bw.detail_energy[0]);
    } else {
      const float* mean = bw.level_mean[size_t(l)].data();
      const float* variance = bw.level_variance[size_t(l)].data();
      const size_t nx = size_t(g.nx);
      const auto rows = [&](int y, std::vector<float>&) {
        return std::pair<const float*, const float*>(mean + size_t(y) * nx, variance + size_t(y) * nx);
      };
      reduce_level(g, rows, bw.level_mean[size_t(l + 1)], bw.level_variance[size_t(l + 1)], bw.detail_energy[size_t(l)]);
    }
  }
  bw.mean_luminance = bw.level_mean[size_t(levels - 1)][0];

  // Max pyramids, one per detail level, from level l + 2 up; the levels are independent.
  tbb::parallel_for(0, levels - 1, [&](int l) {
    const std::vector<float>* fine = &bw.detail_energy[size_t(l)];
    for (int m = l + 1; m + 1 < levels; ++m) {
      bw.max_energy[size_t(l)].push_back(
          reduce_max(*fine, bw.level_width[m], bw.level_height[m], bw.level_width[m + 1], bw.level_height[m + 1]));
      fine = &bw.max_energy[size_t(l)].back();
    }
  });
  return bw;
}

float detail_energy_at(const TextureBandwidth& bw, int level, int x, int y) {
  const int levels = int(bw.detail_energy.size());
  if (level < 0 || level >= levels) return 0.0f;
  if (level + 1 == levels) return bw.detail_energy[size_t(level)].empty() ? 0.0f : bw.detail_energy[size_t(level)][0];
  // Texel i of level l is a child of parent min(i / 2, parents - 1): the last parent takes the leftovers.
  const int pw = bw.level_width[size_t(level + 1)], ph = bw.level_height[size_t(level + 1)];
  const int px = std::clamp(x / 2, 0, pw - 1), py = std::clamp(y / 2, 0, ph - 1);
  return bw.detail_energy[size_t(level)][size_t(py) * size_t(pw) + size_t(px)];
}

float local_texture_bandwidth(const TextureBandwidth& bw, glm::vec2 uv, float footprint_texels,
                              float relative_threshold) {
  const int levels = int(bw.detail_energy.size());
  if (bw.width <= 0 || bw.height <= 0 || levels == 0) return 0.0f;
  const float footprint = sanitized_footprint(footprint_texels);
  const int m = footprint_level(levels, footprint);
  const int nx = bw.level_width[m], ny = bw.level_height[m];
  const Span sx = footprint_span(uv.x, footprint, bw.width, nx, m);
  const Span sy = footprint_span(uv.y, footprint, bw.height, ny, m);
  const float relative = relative_threshold > 0.0f ? relative_threshold : 0.0f;
  const float threshold = relative * bw.mean_luminance * bw.mean_luminance;

  for (int l = 0; l <= m; ++l) {
    for (int j = 0; j < sy.count; ++j) {
      for (int i = 0; i < sx.count; ++i) {
        const size_t x = size_t(sx.index[i]), y = size_t(sy.index[j]);
        float energy;
        if (l == m) {
          energy = detail_energy_at(bw, m, int(x), int(y));
        } else if (l + 1 == m) {
          energy = bw.detail_energy[size_t(l)][y * size_t(nx) + x];  // stored per texel of level l + 1 = m
        } else {
          energy = bw.max_energy[size_t(l)][size_t(m - l - 2)][y * size_t(nx) + x];
        }
        if (energy > threshold) return detail_level_bandwidth(l);
      }
    }
  }
  return 0.0f;
}

float local_texture_contrast(const TextureBandwidth& bw, glm::vec2 uv, float footprint_texels) {
  const int levels = int(bw.detail_energy.size());
  if (bw.width <= 0 || bw.height <= 0 || levels < 2) return 0.0f;
  const float footprint = sanitized_footprint(footprint_texels);
  const int m = std::max(1, footprint_level(levels, footprint));
  const int nx = bw.level_width[m], ny = bw.level_height[m];
  const Span sx = footprint_span(uv.x, footprint, bw.width, nx, m);
  const Span sy = footprint_span(uv.y, footprint, bw.height, ny, m);
  const std::vector<float>& means = bw.level_mean[size_t(m)];
  const std::vector<float>& variances = bw.level_variance[size_t(m)];

  double l[4] = {}, v[4] = {}, a[4] = {};
  int k = 0;
  double area = 0.0;
  for (int j = 0; j < sy.count; ++j) {
    for (int i = 0; i < sx.count; ++i, ++k) {
      const size_t p = size_t(sy.index[j]) * size_t(nx) + size_t(sx.index[i]);
      l[k] = means[p];
      v[k] = variances[p];
      a[k] = double(texel_extent(bw.width, nx, m, sx.index[i])) * double(texel_extent(bw.height, ny, m, sy.index[j]));
      area += a[k];
    }
  }
  const double ref = l[0];
  double shift = 0.0;
  for (int i = 0; i < k; ++i) shift += a[i] * (l[i] - ref);
  const double mean = ref + shift / area;
  double variance = 0.0;
  for (int i = 0; i < k; ++i) variance += a[i] * (v[i] + (l[i] - mean) * (l[i] - mean));
  variance = std::max(0.0, variance / area);
  return float(std::sqrt(variance) / (std::max(mean, 0.0) + 1e-4));
}

namespace {

// One axis of local_texture_variance's window, in texels of the level read: [lo, hi) around the
// centre, the first texel it overlaps (unwrapped), how many it overlaps (at most 5 for a window
// under 4 texels wide; at most 8 are read where the coarsest level, which has only one or two
// texels along an axis of a long texture, is narrower than the window), and the overlap of
// texels first + k, k < 8, as two registers of four (0 past the window).
struct WindowAxis {
  int first = 0, count = 0, centre = 0;
  __m128 overlap0, overlap1;
};

inline WindowAxis window_axis(float coordinate, float half, int n) {
  WindowAxis a;
  const float c = (coordinate - std::floor(coordinate)) * float(n);
  a.centre = std::min(int(c), n - 1);
  const float lo = c - half, hi = c + half;
  a.first = int(std::floor(lo));
  a.count = std::min(8, int(std::ceil(hi)) - a.first);
  const __m128 vlo = _mm_set1_ps(lo), vhi = _mm_set1_ps(hi), one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps();
  const __m128 k0 = _mm_add_ps(_mm_set1_ps(float(a.first)), _mm_setr_ps(0.0f, 1.0f, 2.0f, 3.0f));
  const __m128 k1 = _mm_add_ps(k0, _mm_set1_ps(4.0f));
  a.overlap0 = _mm_max_ps(zero, _mm_sub_ps(_mm_min_ps(vhi, _mm_add_ps(k0, one)), _mm_max_ps(vlo, k0)));
  a.overlap1 = _mm_max_ps(zero, _mm_sub_ps(_mm_min_ps(vhi, _mm_add_ps(k1, one)), _mm_max_ps(vlo, k1)));
  return a;
}

inline int wrapped(int i, int n) { return i >= 0 && i < n ? i : ((i % n) + n) % n; }

// The window's relative variance from its weighted sums (offsets from ref): the general path's
// tail, shared with the narrow one.
inline float window_relative_variance(float ref, float sum, float sum2, float weight) {
  if (!(weight > 0.0f)) return 0.0f;
  const float inv_weight = 1.0f / weight;
  const float mean_offset = sum * inv_weight;
  const float variance = std::max(0.0f, sum2 * inv_weight - mean_offset * mean_offset);
  const float mean = ref + mean_offset;
  const float relative = variance / (mean * mean + 1e-8f);
  return std::isfinite(relative) ? std::min(relative, 1e30f) : 0.0f;
}

// An axis of a window that overlaps at most two texels of its level (the two-texel window read
// from level 1, what most blurs under 2.3 texels ask): the two texels (wrapped) and their
// overlaps, computed as window_axis computes them, so that the narrow path gives its bits.
struct NarrowAxis {
  int index0 = 0, index1 = 0, centre = 0;
  float overlap0 = 0.0f, overlap1 = 0.0f;
};

inline bool narrow_axis(float coordinate, float half, int n, NarrowAxis& a) {
  const float c = (coordinate - std::floor(coordinate)) * float(n);
  const float lo = c - half, hi = c + half;
  const int first = int(std::floor(lo));
  if (hi > float(first + 2)) return false;
  a.centre = std::min(int(c), n - 1);
  a.index0 = wrapped(first, n);
  a.index1 = wrapped(first + 1, n);
  a.overlap0 = std::max(0.0f, std::min(hi, float(first) + 1.0f) - std::max(lo, float(first)));
  a.overlap1 = std::max(0.0f, std::min(hi, float(first + 1) + 1.0f) - std::max(lo, float(first + 1)));
  return true;
}

}  // namespace

float local_texture_variance(const TextureBandwidth& bw, glm::vec2 uv, float window_texels) {
  const int levels = int(bw.level_mean.size());
  if (bw.width <= 0 || bw.height <= 0 || levels < 2 || !(window_texels > 0.0f)) return 0.0f;
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) return 0.0f;
  const float window = std::min(std::max(window_texels, 2.0f), float(std::max(bw.width, bw.height)));
  // 2 to 4 texels of level l across the window: l = floor(log2(window)) - 1, read off the
  // exponent of the float (normal: window >= 2) rather than by a library call per lookup.
  uint32_t window_bits;
  std::memcpy(&window_bits, &window, 4);
  const int l = std::clamp(int((window_bits >> 23) & 0xffu) - 127 - 1, 1, levels - 1);
  const int nx = bw.level_width[size_t(l)], ny = bw.level_height[size_t(l)];
  const float* means = bw.level_mean[size_t(l)].data();
  const float* variances = bw.level_variance[size_t(l)].data();
  // A texel of level l spans width / nx level-0 texels.
  const float half_x = 0.5f * window * float(nx) / float(bw.width), half_y = 0.5f * window * float(ny) / float(bw.height);
  NarrowAxis nx_axis, ny_axis;
  if (narrow_axis(uv.x, half_x, nx, nx_axis) && narrow_axis(uv.y, half_y, ny, ny_axis)) {
    const float ref = means[size_t(ny_axis.centre) * size_t(nx) + size_t(nx_axis.centre)];
    const size_t rows[2] = {size_t(ny_axis.index0) * size_t(nx), size_t(ny_axis.index1) * size_t(nx)};
    const float row_weight[2] = {ny_axis.overlap0, ny_axis.overlap1};
    float sum0 = 0.0f, sum1 = 0.0f, sum2_0 = 0.0f, sum2_1 = 0.0f;  // per column, as the lanes below
    for (int j = 0; j < 2; ++j) {
      const float w0 = row_weight[j] * nx_axis.overlap0, w1 = row_weight[j] * nx_axis.overlap1;
      const float d0 = means[rows[j] + size_t(nx_axis.index0)] - ref, d1 = means[rows[j] + size_t(nx_axis.index1)] - ref;
      sum0 += w0 * d0;
      sum1 += w1 * d1;
      sum2_0 += w0 * (d0 * d0 + variances[rows[j] + size_t(nx_axis.index0)]);
      sum2_1 += w1 * (d1 * d1 + variances[rows[j] + size_t(nx_axis.index1)]);
    }
    const float weight = (nx_axis.overlap0 + nx_axis.overlap1) * (ny_axis.overlap0 + ny_axis.overlap1);
    return window_relative_variance(ref, sum0 + sum1, sum2_0 + sum2_1, weight);
  }
  const WindowAxis ax = window_axis(uv.x, half_x, nx);
  const WindowAxis ay = window_axis(uv.y, half_y, ny);
  // Offsets from the centre texel's mean keep a flat window at exactly 0.
  const float ref = means[size_t(ay.centre) * size_t(nx) + size_t(ax.centre)];
  const __m128 vref = _mm_set1_ps(ref);
  // A row's texels are read four or eight at a time where they lie side by side in the level
  // (not wrapped, not past its end); elsewhere gathered one by one.
  const bool eight = ax.count > 4;
  const bool side_by_side = ax.first >= 0 && ax.first + (eight ? 8 : 4) <= nx;
  alignas(16) float row_weight[8], gathered_means[8], gathered_variances[8];
  _mm_store_ps(row_weight, ay.overlap0);
  _mm_store_ps(row_weight + 4, ay.overlap1);
  __m128 sum = _mm_setzero_ps(), sum2 = _mm_setzero_ps();
  for (int j = 0; j < ay.count; ++j) {
    const size_t row = size_t(wrapped(ay.first + j, ny)) * size_t(nx);
    const float* m = gathered_means;
    const float* v = gathered_variances;
    if (side_by_side) {
      m = means + row + size_t(ax.first);
      v = variances + row + size_t(ax.first);
    } else {
      for (int k = 0; k < 8; ++k) {
        const size_t i = row + size_t(wrapped(ax.first + k, nx));
        gathered_means[k] = means[i];
        gathered_variances[k] = variances[i];
      }
    }
    // Each texel brings its offset from ref and, to the second moment, its own block's variance.
    const __m128 wy = _mm_set1_ps(row_weight[j]);
    const __m128 d0 = _mm_sub_ps(_mm_loadu_ps(m), vref), w0 = _mm_mul_ps(wy, ax.overlap0);
    sum = _mm_add_ps(sum, _mm_mul_ps(w0, d0));
    sum2 = _mm_add_ps(sum2, _mm_mul_ps(w0, _mm_add_ps(_mm_mul_ps(d0, d0), _mm_loadu_ps(v))));
    if (eight) {
      const __m128 d1 = _mm_sub_ps(_mm_loadu_ps(m + 4), vref), w1 = _mm_mul_ps(wy, ax.overlap1);
      sum = _mm_add_ps(sum, _mm_mul_ps(w1, d1));
      sum2 = _mm_add_ps(sum2, _mm_mul_ps(w1, _mm_add_ps(_mm_mul_ps(d1, d1), _mm_loadu_ps(v + 4))));
    }
  }
  const float weight = simd::horizontal_sum(_mm_add_ps(ax.overlap0, ax.overlap1)) * simd::horizontal_sum(_mm_add_ps(ay.overlap0, ay.overlap1));
  return window_relative_variance(ref, simd::horizontal_sum(sum), simd::horizontal_sum(sum2), weight);
}

}  // namespace fdof
