#include "core/reconstruction.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <emmintrin.h>
#if defined(__SSE4_1__)
#include <smmintrin.h>  // blendv, alignr (SSSE3): the x86-64-v2 build's
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "core/simd.h"

namespace fdof {
namespace {

constexpr int kLevels = 9;             // cells of 1 to 256 pixels
constexpr int kMaxNeighbours = 256;    // a pixel holding more samples than this fits its nearest 256
constexpr int kMaxOutputImages = 4;     // reconstruct_into's layers

// e^x for x <= 0, four at a time: Cephes' expf (x = n ln 2 + r, a quintic for e^r), within 1
// ulp (a review swept every float in [-87, 0]); 0 below -87, about where e^x leaves the normal
// floats (-87.34), far below any weight that counts.
__m128 exp_nonpositive(__m128 x) {
  const __m128 floor_x = _mm_set1_ps(-87.0f);
  const __m128 underflow = _mm_cmplt_ps(x, floor_x);
  x = _mm_max_ps(x, floor_x);
  const __m128i n = _mm_cvtps_epi32(_mm_mul_ps(x, _mm_set1_ps(1.44269504f)));  // nearest
  const __m128 nf = _mm_cvtepi32_ps(n);
  // ln 2 in two parts, so that r is exact to a few ulp.
  __m128 r = _mm_sub_ps(x, _mm_mul_ps(nf, _mm_set1_ps(0.693359375f)));
  r = _mm_sub_ps(r, _mm_mul_ps(nf, _mm_set1_ps(-2.12194440e-4f)));
  __m128 p = _mm_set1_ps(1.9875691500e-4f);
  for (const float c : {1.3981999507e-3f, 8.3334519073e-3f, 4.1665795894e-2f, 1.6666665459e-1f, 5.0000001201e-1f})
    p = _mm_add_ps(_mm_mul_ps(p, r), _mm_set1_ps(c));
  const __m128 e = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_mul_ps(p, r), r), r), _mm_set1_ps(1.0f));
  const __m128 scale = _mm_castsi128_ps(_mm_slli_epi32(_mm_add_epi32(n, _mm_set1_epi32(127)), 23));
  return _mm_andnot_ps(underflow, _mm_mul_ps(e, scale));
}

// erf by Abramowitz and Stegun 7.1.26 (1.5e-7 in exact arithmetic, 6.6e-7 evaluated in float,
// as the scalar version it replaced), four at a time: the weights need no more, and std::erf
// was most of the reconstruction's time.
__m128 erf4(__m128 x) {
  const __m128 sign_bit = _mm_set1_ps(-0.0f), one = _mm_set1_ps(1.0f);
  const __m128 ax = _mm_andnot_ps(sign_bit, x);
  const __m128 t = _mm_div_ps(one, _mm_add_ps(one, _mm_mul_ps(_mm_set1_ps(0.3275911f), ax)));
  __m128 poly = _mm_set1_ps(1.061405429f);
  for (const float c : {-1.453152027f, 1.421413741f, -0.284496736f, 0.254829592f})
    poly = _mm_add_ps(_mm_mul_ps(poly, t), _mm_set1_ps(c));
  poly = _mm_mul_ps(poly, t);
  const __m128 y = _mm_sub_ps(one, _mm_mul_ps(poly, exp_nonpositive(_mm_sub_ps(_mm_setzero_ps(), _mm_mul_ps(ax, ax)))));
  return _mm_or_ps(y, _mm_and_ps(x, sign_bit));
}

}  // namespace

SampleIndex::SampleIndex(std::span<const glm::vec2> positions, int width, int height, std::span<const float> confidence)
    : width_(width), height_(height), positions_(positions.begin(), positions.end()) {
  if (confidence.size() == positions.size()) {
    confidence_.assign(confidence.begin(), confidence.end());
    for (float& c : confidence_) c = std::isfinite(c) && c > 0.0f ? c : 0.0f;
  }
  for (glm::vec2& p : positions_) {
    // Keep every sample inside the image so that cell lookups never leave the grid.
    p.x = std::isfinite(p.x) ? std::clamp(p.x, 0.0f, std::nextafter(float(width), 0.0f)) : 0.0f;
    p.y = std::isfinite(p.y) ? std::clamp(p.y, 0.0f, std::nextafter(float(height), 0.0f)) : 0.0f;
  }
  // Levels up to the first whose one cell covers the whole image, built side by side.
  int level_count = 1;
  while (level_count < kLevels && ((width - 1) >> (level_count - 1) > 0 || (height - 1) >> (level_count - 1) > 0))
    ++level_count;
  levels_.resize(size_t(level_count));
  tbb::parallel_for(0, level_count, [&](int l) {
    Level& level = levels_[size_t(l)];
    level.cell = 1 << l;
    level.cells_x = (width + level.cell - 1) / level.cell;
    level.cells_y = (height + level.cell - 1) / level.cell;
    const size_t cells = size_t(level.cells_x) * size_t(level.cells_y);
    level.start.assign(cells + 1, 0);
    std::vector<uint32_t> cell_of(positions_.size());
    for (size_t i = 0; i < positions_.size(); ++i) {
      // A shift, not a division (the positions are clamped to >= 0): an integer division by the
      // cell size, unknown at compile time, was most of a level's build.
      const int cx = std::min(level.cells_x - 1, int(positions_[i].x) >> l);
      const int cy = std::min(level.cells_y - 1, int(positions_[i].y) >> l);
      cell_of[i] = uint32_t(size_t(cy) * level.cells_x + cx);
      ++level.start[cell_of[i] + 1];
    }
    for (size_t c = 0; c < cells; ++c) level.start[c + 1] += level.start[c];
    level.order.resize(positions_.size());
    // Padded, so that a group of four read from the last samples stays inside.
    level.sorted.assign(positions_.size() + 3, glm::vec2(0.0f));
    std::vector<uint32_t> fill(level.start.begin(), level.start.end() - 1);
    for (size_t i = 0; i < positions_.size(); ++i) {
      const uint32_t o = fill[cell_of[i]]++;
      level.order[o] = uint32_t(i);
      level.sorted[o] = positions_[i];
    }
    // Samples in each cell's 3x3 block, which picks a query's level.
    level.block.assign(cells, 0);
    for (int cy = 0; cy < level.cells_y; ++cy)
      for (int cx = 0; cx < level.cells_x; ++cx) {
        uint32_t n = 0;
        for (int y = std::max(0, cy - 1); y <= std::min(level.cells_y - 1, cy + 1); ++y) {
          const size_t row = size_t(y) * level.cells_x;
          n += level.start[row + size_t(std::min(level.cells_x - 1, cx + 1)) + 1] - level.start[row + size_t(std::max(0, cx - 1))];
        }
        level.block[size_t(cy) * level.cells_x + cx] = n;
      }
  });
}

int SampleIndex::cell_count(const Level& level, int cx, int cy) const {
  if (cx < 0 || cy < 0 || cx >= level.cells_x || cy >= level.cells_y) return 0;
  const size_t c = size_t(cy) * level.cells_x + cx;
  return int(level.start[c + 1] - level.start[c]);
}

int SampleIndex::count_in_pixel(int x, int y) const {
  if (levels_.empty()) return 0;
  return cell_count(levels_[0], x, y);
}

float SampleIndex::densest_spacing(int x0, int y0, int x1, int y1) const {
  // Blocks of 3 x 3 cells of 4 pixels. Smaller blocks also found a glint refined over two
  // pixels, but they found clusters of chance too where samples are about 2 pixels apart, whose
  // interpolation smooths the noise: with 6-pixel blocks snooker read 9.8% worse at 640x480 and
  // E = 0.1, with 3-pixel blocks 3-4% worse at 160x120 and 2M rays. A block cut by the image's
  // edge counts its own area.
  constexpr int kLevel = 2;
  float least_area_per_sample = std::numeric_limits<float>::infinity();
  if (levels_.size() <= size_t(kLevel)) return least_area_per_sample;
  const Level& level = levels_[kLevel];
  for (int cy = std::max(0, y0 >> kLevel); cy <= std::min(level.cells_y - 1, (y1 - 1) >> kLevel); ++cy) {
    const int rows = std::min(level.cells_y - 1, cy + 1) - std::max(0, cy - 1) + 1;
    for (int cx = std::max(0, x0 >> kLevel); cx <= std::min(level.cells_x - 1, (x1 - 1) >> kLevel); ++cx) {
      const uint32_t n = level.block[size_t(cy) * level.cells_x + cx];
      if (n == 0) continue;
      const int columns = std::min(level.cells_x - 1, cx + 1) - std::max(0, cx - 1) + 1;
      least_area_per_sample = std::min(least_area_per_sample, float(rows * columns * level.cell * level.cell) / float(n));
    }
  }
  return std::sqrt(least_area_per_sample);
}

namespace {

// The k best so far, ascending, +inf where none yet, ids as positions in the level's arrays:
// 4 x Chunks slots in Chunks SSE registers of distances and Chunks of ids, inserted without a
// branch: slot j takes b[j-1] if that exceeds d2, else min(b[j], d2) (b[-1] = -inf), so a new
// value goes after those equal to it, as in a sorted insertion. This is the reconstruction's
// inner loop: a sorted insertion's shifts mispredicted. In registers rather than in memory
// (where each insertion's unaligned loads read the last one's stores) the kitchen's first pass
// took 5% less.
template <int Chunks, int FixedK = 0>
struct RegisterBest {
  __m128 d[Chunks];
  __m128i id[Chunks];
  int k;
  explicit RegisterBest(int k_) : k(k_) {
    for (int c = 0; c < Chunks; ++c) {
      d[c] = _mm_set1_ps(std::numeric_limits<float>::infinity());
      id[c] = _mm_setzero_si128();
    }
  }
  // [a3, b0, b1, b2]: each slot's predecessor.
  static __m128 shifted(__m128 a, __m128 b) {
#if defined(__SSE4_1__)
    return _mm_castsi128_ps(_mm_alignr_epi8(_mm_castps_si128(b), _mm_castps_si128(a), 12));
#else
    return _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 3, 3)), b, _MM_SHUFFLE(2, 1, 2, 0));
#endif
  }
  // Lanes of `d2` under `mask` (the rest are +inf, whose insertion changes nothing), without a
  // branch: a branch for each lane (is it still under the k-th?) mispredicted (17% of a query).
  // Returns how many it added.
  int insert_lanes(__m128 d2, int mask, uint32_t o) {
    const __m128 keep = simd::lane_mask(mask);
    const __m128 v = _mm_or_ps(_mm_and_ps(keep, d2), _mm_andnot_ps(keep, _mm_set1_ps(std::numeric_limits<float>::infinity())));
    insert_broadcast(_mm_shuffle_ps(v, v, _MM_SHUFFLE(0, 0, 0, 0)), o);
    insert_broadcast(_mm_shuffle_ps(v, v, _MM_SHUFFLE(1, 1, 1, 1)), o + 1);
    insert_broadcast(_mm_shuffle_ps(v, v, _MM_SHUFFLE(2, 2, 2, 2)), o + 2);
    insert_broadcast(_mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 3, 3, 3)), o + 3);
    return __builtin_popcount(unsigned(mask));
  }
  // Inserts `value` (the same in every lane) as a sorted insertion would: after the entries equal
  // to it, and not at all if it is not under the k-th.
  void insert_broadcast(__m128 value, uint32_t o) {
    const __m128 id_value = _mm_castsi128_ps(_mm_set1_epi32(int32_t(o)));
    // From the last chunk down, so that each chunk's predecessor is read before it changes.
#pragma GCC unroll 4
    for (int c = Chunks - 1; c >= 0; --c) {
      const __m128 below = c > 0 ? d[c - 1] : _mm_set1_ps(-std::numeric_limits<float>::infinity());
      const __m128 below_id = c > 0 ? _mm_castsi128_ps(id[c - 1]) : _mm_setzero_ps();
      const __m128 prev = shifted(below, d[c]);
      const __m128 prev_id = shifted(below_id, _mm_castsi128_ps(id[c]));
      const __m128 cur_id = _mm_castsi128_ps(id[c]);
      const __m128 shift = _mm_cmpgt_ps(prev, value);
#if defined(__SSE4_1__)
      // A blend where the baseline needs three logic operations: 8% of a query.
      const __m128 greater = _mm_cmpgt_ps(d[c], value);
      d[c] = _mm_blendv_ps(_mm_min_ps(d[c], value), prev, shift);
      id[c] = _mm_castps_si128(_mm_blendv_ps(_mm_blendv_ps(cur_id, id_value, greater), prev_id, shift));
#else
      const __m128 here = _mm_andnot_ps(shift, _mm_cmpgt_ps(d[c], value));
      d[c] = _mm_or_ps(_mm_and_ps(shift, prev), _mm_andnot_ps(shift, _mm_min_ps(d[c], value)));
      const __m128 keep = _mm_andnot_ps(_mm_or_ps(shift, here), cur_id);
      id[c] = _mm_castps_si128(_mm_or_ps(_mm_or_ps(_mm_and_ps(shift, prev_id), _mm_and_ps(here, id_value)), keep));
#endif
    }
  }
  // The k-th best (+inf until k are found). For a k fixed at compile time, its lane read
  // from the register: through memory, every insertion waited on a store (8% of a query).
  float worst() const {
    if constexpr (FixedK > 0) {
      constexpr int c = (FixedK - 1) / 4, l = (FixedK - 1) % 4;
      return _mm_cvtss_f32(_mm_shuffle_ps(d[c], d[c], _MM_SHUFFLE(l, l, l, l)));
    }
    alignas(16) float v[4];
    _mm_store_ps(v, d[(k - 1) / 4]);
    return v[(k - 1) % 4];
  }
  void copy_out(int found, uint32_t* ids, float* dist2) const {
    alignas(16) float dv[4 * Chunks];
    alignas(16) int32_t iv[4 * Chunks];
    for (int c = 0; c < Chunks; ++c) {
      _mm_store_ps(dv + 4 * c, d[c]);
      _mm_store_si128(reinterpret_cast<__m128i*>(iv + 4 * c), id[c]);
    }
    for (int i = 0; i < found; ++i) {
      ids[i] = uint32_t(iv[i]);
      dist2[i] = dv[i];
    }
  }
};

// The k best in memory, by sorted insertion, for k above 4 x 4.
struct SortedBest {
  uint32_t* ids;
  float* d2s;
  int k, filled = 0;
  float worst_ = std::numeric_limits<float>::infinity();
  SortedBest(int k_, uint32_t* ids_, float* d2s_) : ids(ids_), d2s(d2s_), k(k_) {}
  void insert(float d2, uint32_t o) {
    int pos = filled < k ? filled++ : k - 1;
    while (pos > 0 && d2s[pos - 1] > d2) {
      d2s[pos] = d2s[pos - 1];
      ids[pos] = ids[pos - 1];
      --pos;
    }
    d2s[pos] = d2;
    ids[pos] = o;
    if (filled == k) worst_ = d2s[k - 1];
  }
  float worst() const { return worst_; }
  int insert_lanes(__m128 d2, int mask, uint32_t o) {
    alignas(16) float dv[4];
    _mm_store_ps(dv, d2);
    int added = 0;
    for (; mask != 0; mask &= mask - 1) {
      const int i = __builtin_ctz(unsigned(mask));
      if (dv[i] < worst_) {
        insert(dv[i], o + uint32_t(i));
        ++added;
      }
    }
    return added;
  }
};

}  // namespace

template <class Best>
int SampleIndex::scan(const Level& level, int li, glm::vec2 q, int k, Best& best) const {
  const int qx = std::clamp(int(q.x), 0, width_ - 1), qy = std::clamp(int(q.y), 0, height_ - 1);
  const int cx = qx >> li, cy = qy >> li;
  const int max_ring = std::max(level.cells_x, level.cells_y);
  const float cell = float(level.cell);
  const uint32_t* start = level.start.data();
  const glm::vec2* sorted = level.sorted.data();
  int found = 0;
  float worst = std::numeric_limits<float>::infinity();  // the k-th distance once k are found
  // Samples o to end, side by side in `sorted`, read four at a time: a sample's test against the
  // k-th distance so far was the scan's worst-predicted branch, and now a lane mask holds four.
  static_assert(sizeof(glm::vec2) == 2 * sizeof(float), "positions are read as pairs of floats");
  const __m128 qx4 = _mm_set1_ps(q.x), qy4 = _mm_set1_ps(q.y);
  // The lanes of a group of four from o that lie before `end` (`sorted` is padded for the last).
  const auto scan_span = [&](uint32_t o, uint32_t end) {
    for (; o < end; o += 4) {
      const float* p = &sorted[o].x;
      const __m128 a = _mm_loadu_ps(p), b = _mm_loadu_ps(p + 4);  // x0 y0 x1 y1, x2 y2 x3 y3
      const __m128 ex = _mm_sub_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)), qx4);
      const __m128 ey = _mm_sub_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1)), qy4);
      // ex * ex + ey * ey, product by product: the brute-force test compares the distances
      // exactly, so a build that fuses multiply-adds needs -ffp-contract=off.
      const __m128 d2 = _mm_add_ps(_mm_mul_ps(ex, ex), _mm_mul_ps(ey, ey));
      int mask = _mm_movemask_ps(_mm_cmplt_ps(d2, _mm_set1_ps(worst)));
      if (end - o < 4) mask &= (1 << (end - o)) - 1;
      if (mask == 0) continue;
      found = std::min(found + best.insert_lanes(d2, mask, o), k);
      worst = best.worst();
    }
  };
  // Cells x0 to x1 of row y (clamped to the grid), side by side in `sorted`.
  const auto scan_cells = [&](int y, int x0, int x1) {
    if (y < 0 || y >= level.cells_y) return;
    x0 = std::max(0, x0);
    x1 = std::min(level.cells_x - 1, x1);
    if (x0 > x1) return;
    const size_t row = size_t(y) * level.cells_x;
    scan_span(start[row + size_t(x0)], start[row + size_t(x1) + 1]);
  };
  // Squared distance from q to row y of cells, and to column x.
  const auto gap2_y = [&](int y) {
    const float g = std::max(0.0f, std::max(float(y) * cell - q.y, q.y - float(y + 1) * cell));
    return g * g;
  };
  const auto gap2_x = [&](int x) {
    const float g = std::max(0.0f, std::max(float(x) * cell - q.x, q.x - float(x + 1) * cell));
    return g * g;
  };
  // Rings 0 and 1 together: the 3x3 block of cells, a row at a time. The level was picked for
  // this block to hold k samples. The middle row first: its samples are the nearer, and the
  // k-th distance falls sooner.
  for (const int dy : {0, -1, 1}) scan_cells(cy + dy, cx - 1, cx + 1);
  // Samples in rings beyond r are at least this far from q (worst is +inf until k are found).
  const float lo_x = q.x - float(cx) * cell, hi_x = float(cx + 1) * cell - q.x;
  const float lo_y = q.y - float(cy) * cell, hi_y = float(cy + 1) * cell - q.y;
  const float inside = std::min(std::min(lo_x, hi_x), std::min(lo_y, hi_y));
  const auto none_beyond = [&](int r) {
    const float bound = float(r) * cell + inside;
    return bound * bound >= worst;
  };
  if (none_beyond(1)) return found;
  // Rings 2 and out (half the queries reach ring 2): the end cells of its inner rows, then its
  // top and bottom rows whole, each read as one span; a cell or row that lies wholly beyond the
  // k-th distance is skipped.
  for (int r = 2; r <= max_ring; ++r) {
    for (int dy = 1 - r; dy < r; ++dy)
      for (const int dx : {-r, r})
        if (gap2_x(cx + dx) + gap2_y(cy + dy) < worst) scan_cells(cy + dy, cx + dx, cx + dx);
    for (const int dy : {-r, r})
      if (gap2_y(cy + dy) < worst) scan_cells(cy + dy, cx - r, cx + r);
    if (none_beyond(r)) break;
  }
  return found;
}

void SampleIndex::nearest(glm::vec2 q, int k, std::vector<uint32_t>& indices, std::vector<float>& dist2) const {
  indices.clear();
  dist2.clear();
  if (positions_.empty() || k <= 0) return;
  k = std::min<int>(k, int(positions_.size()));
  // The finest level whose 3x3 block of cells around q holds k samples: the k nearest are then
  // within a few rings of cells.
  const int qx = std::clamp(int(q.x), 0, width_ - 1), qy = std::clamp(int(q.y), 0, height_ - 1);
  int li = 0;
  for (; li + 1 < int(levels_.size()); ++li) {
    const Level& level = levels_[size_t(li)];
    if (int(level.block[size_t(qy >> li) * level.cells_x + size_t(qx >> li)]) >= k) break;
  }
  const Level& level = levels_[size_t(li)];
  indices.resize(size_t(k));
  dist2.resize(size_t(k));
  int found = 0;
  const auto in_registers = [&](auto best) {
    found = scan(level, li, q, k, best);
    best.copy_out(found, indices.data(), dist2.data());
  };
  switch ((k + 3) / 4) {
    case 1: in_registers(RegisterBest<1>(k)); break;
    case 2: in_registers(RegisterBest<2>(k)); break;
    case 3:
      // The default K.
      if (k == 12)
        in_registers(RegisterBest<3, 12>(k));
      else
        in_registers(RegisterBest<3>(k));
      break;
    case 4: in_registers(RegisterBest<4>(k)); break;
    default: {
      SortedBest best(k, indices.data(), dist2.data());
      found = scan(level, li, q, k, best);
    }
  }
  indices.resize(size_t(found));
  dist2.resize(size_t(found));
  for (uint32_t& i : indices) i = level.order[i];
}

void reconstruction_filter(const SampleIndex& index, int x, int y, const ReconstructionParams& params, PixelFilter& filter,
                           std::vector<float>& dist2) {
  filter.samples.clear();
  filter.weights.clear();
  if (index.size() == 0) return;
  const int k_base = std::clamp(params.neighbours, 1, kMaxNeighbours);
  // A pixel holding many samples fits all of them and a margin, so that at high density the
  // filter becomes the pixel box, as in the stratified reference.
  const int k = std::clamp(std::max(k_base, 2 * index.count_in_pixel(x, y)), 1, kMaxNeighbours);
  const glm::vec2 centre(float(x) + 0.5f, float(y) + 0.5f);
  index.nearest(centre, k, filter.samples, dist2);
  const int n = int(filter.samples.size());
  filter.weights.assign(size_t(n), 0.0f);
  if (n <= 1) {
    if (n == 1) filter.weights[0] = 1.0f;
    return;
  }
  // Each neighbour's offset from the pixel centre, its squared distance and its confidence, read
  // once into lanes of four (padded with zeros): the weights are evaluated four neighbours at a
  // time (the exp and erf were a third of the filter's time), their moments summed in double.
  float* weight = filter.weights.data();
  const int groups = (n + 3) / 4;
  alignas(16) float lane_dx[kMaxNeighbours + 4], lane_dy[kMaxNeighbours + 4], lane_d2[kMaxNeighbours + 4],
      lane_w[kMaxNeighbours + 4];
  for (int i = 0; i < n; ++i) {
    const glm::vec2 offset = index.position(filter.samples[size_t(i)]) - centre;
    lane_dx[i] = offset.x;
    lane_dy[i] = offset.y;
    lane_d2[i] = dist2[size_t(i)];
    lane_w[i] = index.confidence(filter.samples[size_t(i)]);
  }
  for (int i = n; i < 4 * groups; ++i) lane_dx[i] = lane_dy[i] = lane_d2[i] = lane_w[i] = 0.0f;
  // Mean spacing of n samples within radius r: sqrt(pi r^2 / n).
  const float radius = std::sqrt(std::max(dist2.back(), 1e-12f));
  const float spacing = radius * std::sqrt(3.14159265f / float(n));
  const float sigma = std::max(1e-4f, std::max(params.width_in_spacings, 1e-3f) * spacing);
  if (sigma >= 0.5f) {
    // A Gaussian this wide convolved with the pixel box is, to within a percent, the Gaussian
    // of variance sigma^2 + 1/12 (the box's): one exp per sample instead of four erf.
    const __m128 inv = _mm_set1_ps(-0.5f / (sigma * sigma + 1.0f / 12.0f));
    for (int g = 0; g < groups; ++g) {
      const __m128 w = _mm_mul_ps(_mm_load_ps(lane_w + 4 * g), exp_nonpositive(_mm_mul_ps(_mm_load_ps(lane_d2 + 4 * g), inv)));
      _mm_store_ps(lane_w + 4 * g, w);
    }
  } else {
    const __m128 s = _mm_set1_ps(1.0f / (sigma * std::sqrt(2.0f))), half = _mm_set1_ps(0.5f);
    const auto box = [&](__m128 d) {
      return _mm_mul_ps(half, _mm_sub_ps(erf4(_mm_mul_ps(_mm_add_ps(d, half), s)), erf4(_mm_mul_ps(_mm_sub_ps(d, half), s))));
    };
    for (int g = 0; g < groups; ++g) {
      const __m128 b = _mm_mul_ps(box(_mm_load_ps(lane_dx + 4 * g)), box(_mm_load_ps(lane_dy + 4 * g)));
      _mm_store_ps(lane_w + 4 * g, _mm_mul_ps(_mm_load_ps(lane_w + 4 * g), b));
    }
  }
  // The weighted moments of the positions in double, two neighbours to a register (the padding
  // lanes weigh 0): the total and the mean, then the covariance about that mean, which needs no
  // difference of large sums. In float the fit's first moments, zero analytically, came out at
  // 3e-4 r_K where a pixel's 256 neighbours crowd into one corner.
  const auto horizontal_sum = [](__m128d v) { return _mm_cvtsd_f64(_mm_add_sd(v, _mm_unpackhi_pd(v, v))); };
  const auto halves = [](const float* lanes, int g, __m128d& lo, __m128d& hi) {
    const __m128 v = _mm_load_ps(lanes + 4 * g);
    lo = _mm_cvtps_pd(v);
    hi = _mm_cvtps_pd(_mm_movehl_ps(v, v));
  };
  // f(weights, dx, dy, first) for each pair of neighbours: their weights and their offsets from
  // (cx, cy) in double, and the index of the first of them.
  const auto for_each_pair = [&](double cx, double cy, auto&& f) {
    const __m128d c_x = _mm_set1_pd(cx), c_y = _mm_set1_pd(cy);
    for (int g = 0; g < groups; ++g) {
      __m128d w[2], x[2], y[2];
      halves(lane_w, g, w[0], w[1]);
      halves(lane_dx, g, x[0], x[1]);
      halves(lane_dy, g, y[0], y[1]);
      for (int j = 0; j < 2; ++j) f(w[j], _mm_sub_pd(x[j], c_x), _mm_sub_pd(y[j], c_y), 4 * g + 2 * j);
    }
  };
  __m128d s_w = _mm_setzero_pd(), s_wx = _mm_setzero_pd(), s_wy = _mm_setzero_pd();
  for_each_pair(0.0, 0.0, [&](__m128d w, __m128d dx, __m128d dy, int) {
    s_w = _mm_add_pd(s_w, w);
    s_wx = _mm_add_pd(s_wx, _mm_mul_pd(w, dx));
    s_wy = _mm_add_pd(s_wy, _mm_mul_pd(w, dy));
  });
  const double sw = horizontal_sum(s_w);
  if (!(sw > 1e-30)) {
    // Every sample far in the Gaussian's tail: the nearest one.
    std::fill(filter.weights.begin(), filter.weights.end(), 0.0f);
    filter.weights[0] = 1.0f;
    return;
  }
  const double inv_sw = 1.0 / sw;
  const double mean_x = horizontal_sum(s_wx) * inv_sw, mean_y = horizontal_sum(s_wy) * inv_sw;
  __m128d s_xx = _mm_setzero_pd(), s_xy = _mm_setzero_pd(), s_yy = _mm_setzero_pd();
  for_each_pair(mean_x, mean_y, [&](__m128d w, __m128d ex, __m128d ey, int) {
    s_xx = _mm_add_pd(s_xx, _mm_mul_pd(w, _mm_mul_pd(ex, ex)));
    s_xy = _mm_add_pd(s_xy, _mm_mul_pd(w, _mm_mul_pd(ex, ey)));
    s_yy = _mm_add_pd(s_yy, _mm_mul_pd(w, _mm_mul_pd(ey, ey)));
  });
  // Covariance of the positions: the fit is well posed only if the samples span two directions.
  const double cxx = horizontal_sum(s_xx) * inv_sw, cyy = horizontal_sum(s_yy) * inv_sw, cxy = horizontal_sum(s_xy) * inv_sw;
  const double det_cov = cxx * cyy - cxy * cxy;
  const double trace = cxx + cyy;
  // Also spread by more than rounding: where one neighbour holds nearly all the weight (a
  // Gaussian far narrower than the spacing) the covariance is of order 1e-16 r_K^2, which the
  // scale-free test alone let through to a determinant of about 0 (every weight NaN).
  const bool linear = det_cov > 1e-3 * 0.25 * trace * trace && trace > 1e-8 * double(dist2.back());
  const auto weighted_mean = [&] {
    for (int i = 0; i < n; ++i) weight[i] = float(double(lane_w[i]) * inv_sw);
  };
  if (!linear) {
    weighted_mean();
    return;
  }
  // The local-linear fit v ~ a + b . (p - mean) by weighted least squares has b = C^-1 sum_i w_i
  // (p_i - mean) v_i / sw, so its value at the pixel centre (offset 0) is sum_i w_i / sw
  // (1 - mean . C^-1 (p_i - mean)) v_i: these weights, which sum to one.
  const double gx = (cyy * mean_x - cxy * mean_y) / det_cov, gy = (cxx * mean_y - cxy * mean_x) / det_cov;
  const __m128d gx2 = _mm_set1_pd(gx), gy2 = _mm_set1_pd(gy), one = _mm_set1_pd(1.0), scale = _mm_set1_pd(inv_sw);
  __m128d s_total = _mm_setzero_pd();
  alignas(16) double fit[kMaxNeighbours + 4];
  for_each_pair(mean_x, mean_y, [&](__m128d w, __m128d ex, __m128d ey, int first) {
    const __m128d lin = _mm_sub_pd(one, _mm_add_pd(_mm_mul_pd(gx2, ex), _mm_mul_pd(gy2, ey)));
    const __m128d wg = _mm_mul_pd(_mm_mul_pd(w, scale), lin);
    _mm_store_pd(fit + first, wg);
    s_total = _mm_add_pd(s_total, wg);
  });
  const double total = horizontal_sum(s_total);
  // The weights sum to one analytically; renormalise away the rounding. A fit that still came
  // out singular (not finite) falls back to the weighted mean.
  if (!std::isfinite(total) || !std::isfinite(gx) || !std::isfinite(gy)) {
    weighted_mean();
    return;
  }
  const double renormalise = std::abs(total) > 1e-6 ? 1.0 / total : 1.0;
  for (int i = 0; i < n; ++i) weight[i] = float(fit[i] * renormalise);
}

namespace {

// The local spacing of the samples a query found, as the filter measures it: sqrt(pi r_K^2 / K),
// r_K the distance to the farthest; if_none where it found none.
float query_spacing(const std::vector<float>& dist2, float if_none) {
  return dist2.empty() ? if_none : std::sqrt(3.14159265f * dist2.back() / float(dist2.size()));
}

// value[c] = the weighted sum of the neighbours' channel c, clamped to their range (the linear
// term may overshoot at an edge), 0 if not finite. Where `scale` is given, a neighbour's first
// `limited` channels enter multiplied by its factor. Four channels to an SSE register: this
// runs for every evaluated pixel, over 10 channels in the render. The same sums, term for term,
// as one channel at a time.
void accumulate_channels(const float* values, size_t value_count, int channels, const uint32_t* ids, const float* weights,
                         size_t n, const float* scale, int limited, float* value) {
  constexpr int kMaxChunks = 4;
  const int chunks = (channels + 3) / 4;
  if (chunks > kMaxChunks) {
    for (int c = 0; c < channels; ++c) {
      float sum = 0.0f, lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
      for (size_t i = 0; i < n; ++i) {
        const float v = values[size_t(ids[i]) * size_t(channels) + size_t(c)] * (c < limited ? scale[i] : 1.0f);
        sum += weights[i] * v;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      const float clamped = std::clamp(sum, lo, hi);
      value[c] = std::isfinite(clamped) ? clamped : 0.0f;
    }
    return;
  }
  __m128 sum[kMaxChunks], lo[kMaxChunks], hi[kMaxChunks];
  for (int q = 0; q < chunks; ++q) {
    sum[q] = _mm_setzero_ps();
    lo[q] = _mm_set1_ps(std::numeric_limits<float>::max());
    hi[q] = _mm_set1_ps(std::numeric_limits<float>::lowest());
  }
  // Lanes of the chunk that the factor multiplies.
  __m128 scaled_lanes[kMaxChunks];
  for (int q = 0; q < chunks; ++q) {
    alignas(16) int32_t mask[4];
    for (int j = 0; j < 4; ++j) mask[j] = 4 * q + j < limited ? -1 : 0;
    scaled_lanes[q] = _mm_castsi128_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(mask)));
  }
  const size_t span = size_t(chunks) * 4;
  for (size_t i = 0; i < n; ++i) {
    const size_t first = size_t(ids[i]) * size_t(channels);
    const float* v = values + first;
    alignas(16) float tail[4 * kMaxChunks];
    if (first + span > value_count) {
      // The last sample's last chunk would read past the values: a copy, padded.
      std::fill(tail, tail + span, 0.0f);
      std::copy(v, v + channels, tail);
      v = tail;
    }
    const __m128 w = _mm_set1_ps(weights[i]);
    const __m128 factor = _mm_set1_ps(scale ? scale[i] : 1.0f), one = _mm_set1_ps(1.0f);
    for (int q = 0; q < chunks; ++q) {
      __m128 x = _mm_loadu_ps(v + 4 * q);
      if (scale) x = _mm_mul_ps(x, _mm_or_ps(_mm_and_ps(scaled_lanes[q], factor), _mm_andnot_ps(scaled_lanes[q], one)));
      sum[q] = _mm_add_ps(sum[q], _mm_mul_ps(w, x));
      // Operands as std::min and std::max take them: a NaN value leaves the bound as it was.
      lo[q] = _mm_min_ps(x, lo[q]);
      hi[q] = _mm_max_ps(x, hi[q]);
    }
  }
  alignas(16) float out[4 * kMaxChunks], out_lo[4 * kMaxChunks], out_hi[4 * kMaxChunks];
  for (int q = 0; q < chunks; ++q) {
    _mm_store_ps(out + 4 * q, sum[q]);
    _mm_store_ps(out_lo + 4 * q, lo[q]);
    _mm_store_ps(out_hi + 4 * q, hi[q]);
  }
  for (int c = 0; c < channels; ++c) {
    const float clamped = std::clamp(out[c], out_lo[c], out_hi[c]);
    value[c] = std::isfinite(clamped) ? clamped : 0.0f;
  }
}

// The output images as one pixel of `channels` values: each image holds the next of them.
class Outputs {
 public:
  explicit Outputs(std::span<Image* const> images) {
    for (Image* image : images) {
      base_[count_] = image->pixels.data();
      channels_[count_] = image->channels;
      ++count_;
    }
  }
  void store(size_t pixel, const float* value) const {
    for (int i = 0; i < count_; ++i)
      dispatch(i, [&](auto width) {
        // Unrolled for the usual widths (this runs for every pixel), and no memmove call.
        constexpr int kN = decltype(width)::value;
        const int n = kN > 0 ? kN : channels_[i];
        float* const o = base_[i] + pixel * size_t(n);
        for (int c = 0; c < n; ++c) o[c] = value[c];
        value += n;
      });
  }
  int count() const { return count_; }
  int channels(int layer) const { return channels_[layer]; }
  float* base(int layer) const { return base_[layer]; }
  // f(std::integral_constant<int, N>) with N the layer's channels where it is a usual width (the
  // loops unrolled), else 0.
  template <class F>
  void dispatch(int layer, F&& f) const {
    switch (channels_[layer]) {
      case 1: f(std::integral_constant<int, 1>()); break;
      case 3: f(std::integral_constant<int, 3>()); break;
      case 4: f(std::integral_constant<int, 4>()); break;
      default: f(std::integral_constant<int, 0>());
    }
  }

 private:
  float* base_[kMaxOutputImages] = {};
  int channels_[kMaxOutputImages] = {};
  int count_ = 0;
};

}  // namespace

Image reconstruct_image(const SampleIndex& index, std::span<const float> values, int channels,
                        const ReconstructionParams& params) {
  Image out(index.width(), index.height(), std::max(channels, 1), 0.0f);
  if (channels <= 0) return out;
  Image* const outputs[1] = {&out};
  reconstruct_into(index, values, channels, params, outputs);
  return out;
}

void reconstruct_into(const SampleIndex& index, std::span<const float> values, int channels,
                      const ReconstructionParams& params, std::span<Image* const> images, std::span<const float> witness,
                      std::span<const float> low_witness) {
  const int w = index.width(), h = index.height();
  int total = 0;
  for (Image* image : images) {
    if (!image || image->width != w || image->height != h || image->channels <= 0 ||
        image->pixels.size() != size_t(w) * size_t(h) * size_t(image->channels))
      throw std::invalid_argument("reconstruct_into: every output must be an image of the index's size");
    total += image->channels;
  }
  if (total != channels || images.size() > size_t(kMaxOutputImages))
    throw std::invalid_argument("reconstruct_into: the outputs' channels must add up to the values' (in at most 4 images)");
  if (!witness.empty() && witness.size() != index.size())
    throw std::invalid_argument("reconstruct_into: the witness needs one value per sample");
  if (!low_witness.empty() && low_witness.size() != index.size())
    throw std::invalid_argument("reconstruct_into: the low witness needs one value per sample");
  if (index.size() == 0 || channels <= 0 || values.size() < index.size() * size_t(channels)) {
    for (Image* image : images) std::fill(image->pixels.begin(), image->pixels.end(), 0.0f);
    return;
  }
  const Outputs out(images);
  // The samples that may be fireflies, which the fits of other pixels limit to their median
  // neighbour: they are above the limit from the mean of the samples around them (a 24-pixel
  // block), as they would be from the median, and either one path may carry them (their low
  // witness is under half their luminance) or nothing says the pixels around them are bright
  // (no bright region of sure samples around them). Found once, so that a fit looks for a
  // median only where one of them is among its neighbours (for every fit, the reconstruction
  // took 25% longer).
  const bool radiance = params.radiance_channels == 3 && channels >= 3;
  const bool fireflies = !low_witness.empty() && radiance;
  // Per sample, where the first channels are radiance: the luminance the limits compare.
  std::vector<float> luminance;
  if (radiance) {
    luminance.resize(index.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, index.size(), 8192), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const float* v = &values[i * size_t(channels)];
        luminance[i] = 0.2126f * v[0] + 0.7152f * v[1] + 0.0722f * v[2];
      }
    });
  }
  std::vector<uint8_t> doubtful;
  if (fireflies) {
    constexpr int kCell = 8;
    const int cx_n = (w + kCell - 1) / kCell, cy_n = (h + kCell - 1) / kCell;
    const auto cell_of = [&](glm::vec2 p) {
      return size_t(std::min(cy_n - 1, int(p.y) / kCell)) * size_t(cx_n) + size_t(std::min(cx_n - 1, int(p.x) / kCell));
    };
    std::vector<double> sum(size_t(cx_n) * cy_n, 0.0);
    std::vector<uint32_t> count(size_t(cx_n) * cy_n, 0);
    for (size_t i = 0; i < index.size(); ++i) {
      const size_t c = cell_of(index.position(uint32_t(i)));
      if (!std::isfinite(luminance[i])) continue;  // one NaN would free its whole block
      sum[c] += double(luminance[i]);
      ++count[c];
    }
    std::vector<float> block_limit(sum.size());
    for (int cy = 0; cy < cy_n; ++cy)
      for (int cx = 0; cx < cx_n; ++cx) {
        double s = 0.0;
        uint32_t n = 0;
        for (int y = std::max(0, cy - 1); y <= std::min(cy_n - 1, cy + 1); ++y)
          for (int x = std::max(0, cx - 1); x <= std::min(cx_n - 1, cx + 1); ++x) {
            s += sum[size_t(y) * cx_n + x];
            n += count[size_t(y) * cx_n + x];
          }
        block_limit[size_t(cy) * cx_n + cx] = params.bright_limit * float(n > 0 ? s / n : 0.0) + params.bright_floor;
      }
    // A sample over its block's limit is no firefly where its paths are sure of it and it lies
    // in a bright region: of its 4 nearest samples, 2 or more that lie in other pixels are over
    // their limit and sure too, or one is that has 2 or more itself (3 samples or more, over 2
    // pixels or more; samples of one glint inside one pixel, or uncertain ones, vouch for
    // nothing). Sure paths alone spared a glint's sample, sure of a point smaller than its
    // pixel, and its neighbours read 46 to 158 times the truth (the kitchen at 160x120 and 88k
    // rays: relMSE 1.14, now 0.077); two such samples on one glint confirmed each other where one
    // bright neighbour sufficed (0.28 at 27k rays, now 0.17); and where every sample over the
    // limit was a firefly, a mirror's in-focus reflections lost 6.8% of their mean
    // (tests/stability_test.cpp; 4.2% before, 4.9% now). docs/adaptive.md, "Fireflies".
    constexpr int kNearest = 4, kRegion = 2;
    std::vector<uint8_t> sure_bright(index.size(), 0);
    doubtful.resize(index.size());
    for (size_t i = 0; i < index.size(); ++i) {
      if (!(luminance[i] > block_limit[cell_of(index.position(uint32_t(i)))])) continue;
      if (low_witness[i] >= 0.5f * luminance[i])
        sure_bright[i] = 1;
      else
        doubtful[i] = 1;  // one path may carry it
    }
    // Per sure bright sample: how many of its nearest in other pixels are sure and bright too,
    // and one of them.
    std::vector<uint8_t> bright_nearest(index.size(), 0);
    std::vector<uint32_t> a_bright_nearest(index.size(), 0);
    const auto pixel_of = [](glm::vec2 p) { return glm::ivec2(int(p.x), int(p.y)); };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, index.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<uint32_t> ids;
      std::vector<float> dist2;
      for (size_t i = r.begin(); i != r.end(); ++i) {
        if (!sure_bright[i]) continue;
        const glm::vec2 p = index.position(uint32_t(i));
        index.nearest(p, kNearest + 1, ids, dist2);
        for (const uint32_t j : ids)
          if (j != uint32_t(i) && sure_bright[j] && pixel_of(index.position(j)) != pixel_of(p)) {
            ++bright_nearest[i];
            a_bright_nearest[i] = j;
          }
      }
    });
    for (size_t i = 0; i < index.size(); ++i) {
      if (!sure_bright[i]) continue;
      const int n = bright_nearest[i];
      doubtful[i] = !(n >= kRegion || (n == 1 && bright_nearest[a_bright_nearest[i]] >= kRegion));
    }
  }
  constexpr int kTile = 16;  // pixels: one level-4 cell of the index
  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile, tile_count = tiles_x * tiles_y;
  // Where samples are 2 or more pixels apart the fit varies over several pixels: evaluate it on
  // a lattice every `stride` pixels and interpolate bilinearly (previews and very sparse
  // regions). The stride from the local spacing at the tile's centre, as the filter measures it
  // (sqrt(pi r_K^2 / K)), never more than the spacing.
  std::vector<uint8_t> strides(size_t(tile_count), 1);
  constexpr float kDenseBlockMargin = 1.41421356f;
  tbb::parallel_for(tbb::blocked_range<int>(0, tile_count), [&](const tbb::blocked_range<int>& tiles) {
    std::vector<uint32_t> ids;
    std::vector<float> dist2;
    const int k = std::clamp(params.neighbours, 1, kMaxNeighbours);
    for (int t = tiles.begin(); t != tiles.end(); ++t) {
      const int x0 = (t % tiles_x) * kTile, y0 = (t / tiles_x) * kTile;
      const glm::vec2 centre(0.5f * float(x0 + std::min(w, x0 + kTile)), 0.5f * float(y0 + std::min(h, y0 + kTile)));
      index.nearest(centre, k, ids, dist2);
      // Samples denser somewhere in the tile than at its centre (a refined highlight or edge)
      // set the stride there: a lattice over them spread a highlight's sample over pixels it
      // does not cover (the default scene at 160x120: one 4-pixel block read 50-107 against
      // 0.004-0.3).
      const float spacing = std::min(query_spacing(dist2, 0.0f),
                                     kDenseBlockMargin * index.densest_spacing(x0, y0, std::min(w, x0 + kTile), std::min(h, y0 + kTile)));
      strides[size_t(t)] = uint8_t(spacing >= 8.0f ? 8 : spacing >= 4.0f ? 4 : spacing >= 2.0f ? 2 : 1);
    }
  });
  // A tile's lattice starts at its corner and, with strides that are powers of two dividing the
  // tile, meets the next tiles' corners and first column and row: neighbouring tiles share
  // those nodes. A tile evaluates its left column and top row at the finer of its own stride
  // and its neighbour's, so that the neighbour finds every node it interpolates from.
  struct TileNodes {
    int x0, y0, x1, y1, stride, left_stride, top_stride;
  };
  const auto tile_nodes = [&](int t) {
    const int tx = t % tiles_x, ty = t / tiles_x;
    TileNodes n;
    n.x0 = tx * kTile;
    n.y0 = ty * kTile;
    n.x1 = std::min(w, n.x0 + kTile);
    n.y1 = std::min(h, n.y0 + kTile);
    n.stride = strides[size_t(t)];
    const int left = tx > 0 ? strides[size_t(t - 1)] : 1, top = ty > 0 ? strides[size_t(t - tiles_x)] : 1;
    n.left_stride = left > 1 ? std::min(left, n.stride) : n.stride;
    n.top_stride = top > 1 ? std::min(top, n.stride) : n.stride;
    return n;
  };
  std::vector<uint8_t> is_node(size_t(w) * size_t(h), 0);
  // A fit's scratch, one per task: the filter, and per neighbour the factor its radiance enters
  // the fit with (empty where none is limited), its luminance for the median, and whether its
  // position lies in the pixel.
  struct FitScratch {
    PixelFilter filter;
    std::vector<float> scratch, scale, typical;
    std::vector<uint8_t> inside;
  };
  // The fit at pixel (x, y), clamped to the neighbours' range (the linear term may overshoot at
  // an edge), into `value`. A lattice node (as_node) stands for the pixels about it, so a firefly
  // is limited there even in its own pixel, which is fitted again afterwards.
  const auto evaluate = [&](FitScratch& f, int x, int y, bool as_node, float* value) {
    reconstruction_filter(index, x, y, params, f.filter, f.scratch);
    const size_t n = f.filter.samples.size();
    const uint32_t* ids = f.filter.samples.data();
    f.scale.clear();
    // The neighbours' median luminance, found once per fit where a limit asks for it (both may).
    bool have_median = false;
    float median = 0.0f;
    const auto median_neighbour = [&] {
      if (!have_median) {
        f.typical.resize(n);
        for (size_t i = 0; i < n; ++i) f.typical[i] = luminance[ids[i]];
        const auto middle = f.typical.begin() + ptrdiff_t(n / 2);
        std::nth_element(f.typical.begin(), middle, f.typical.end());
        median = *middle;
        have_median = true;
      }
      return median;
    };
    // Only where the samples are denser than one per pixel (spacing below a pixel) are a
    // pixel's own samples a witness of it; sparser, a dark sample may sit in a pixel that a
    // bright feature half covers (magnified single texels then lost 9% of their mean,
    // `tests/stability_test.cpp`; with this condition 4.5%).
    if (radiance && query_spacing(f.scratch, 1e30f) < 1.0f) {
      f.inside.resize(n);
      float brightest = -1.0f, plausible = -1.0f;
      int own = 0;
      for (size_t i = 0; i < n; ++i) {
        const glm::vec2 p = index.position(ids[i]);
        f.inside[i] = int(p.x) == x && int(p.y) == y;
        if (f.inside[i]) {
          brightest = std::max(brightest, luminance[ids[i]]);
          plausible = std::max(plausible, witness.empty() ? luminance[ids[i]] : witness[ids[i]]);
          ++own;
        }
      }
      if (own >= 1) {
        // A sample of a path or two that found its light blocked reads 0, and held every
        // neighbour to 0.01: its pixel came out black (a pinhole's kitchen was speckled with
        // them). Where some neighbour is over the limit, the limit rises toward the median
        // neighbour, as far as the own samples' noise allows (their witness): a noisy dark
        // sample amid bright ones is no evidence, while a dark line with clean samples, an
        // emitter's edge and a lone firefly (above the median) are still held back.
        float limit = params.bright_limit * brightest + params.bright_floor;
        bool over = false;
        for (size_t i = 0; i < n && !over; ++i) over = luminance[ids[i]] > limit && !f.inside[i];
        if (over && plausible > brightest) {
          limit = params.bright_limit * std::max(brightest, std::min(median_neighbour(), plausible)) + params.bright_floor;
        }
        for (size_t i = 0; i < n && over; ++i)
          if (luminance[ids[i]] > limit && !f.inside[i]) {
            f.scale.resize(n, 1.0f);
            f.scale[i] = limit / luminance[ids[i]];
          }
      }
    }
    if (fireflies) {
      bool any = false;
      for (size_t i = 0; i < n && !any; ++i)
        if (doubtful[ids[i]]) {
          const glm::vec2 p = index.position(ids[i]);
          any = as_node || !(int(p.x) == x && int(p.y) == y);
        }
      if (any) {
        const float limit = params.bright_limit * median_neighbour() + params.bright_floor;
        for (size_t i = 0; i < n; ++i) {
          const float y_i = luminance[ids[i]];
          if (!doubtful[ids[i]] || !(y_i > limit)) continue;
          const glm::vec2 p = index.position(ids[i]);
          if (!as_node && int(p.x) == x && int(p.y) == y) continue;
          f.scale.resize(n, 1.0f);
          f.scale[i] = std::min(f.scale[i], limit / y_i);
        }
      }
    }
    // Every channel in one pass over the neighbours, four at a time; float sums (at most 256
    // terms whose weights sum to one).
    const int limited = f.scale.empty() ? 0 : std::min(params.radiance_channels, channels);
    accumulate_channels(values.data(), values.size(), channels, ids, f.filter.weights.data(), n,
                        limited > 0 ? f.scale.data() : nullptr, limited, value);
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, tile_count), [&](const tbb::blocked_range<int>& tiles) {
    FitScratch scratch;
    std::vector<float> pixel(static_cast<size_t>(channels));
    for (int t = tiles.begin(); t != tiles.end(); ++t) {
      const TileNodes nodes = tile_nodes(t);
      const auto fit = [&](int x, int y, bool as_node) {
        evaluate(scratch, x, y, as_node, pixel.data());
        out.store(size_t(y) * size_t(w) + size_t(x), pixel.data());
      };
      if (nodes.stride == 1) {
        for (int y = nodes.y0; y < nodes.y1; ++y)
          for (int x = nodes.x0; x < nodes.x1; ++x) fit(x, y, false);
        continue;
      }
      const auto node = [&](int x, int y) {
        fit(x, y, true);
        is_node[size_t(y) * size_t(w) + size_t(x)] = 1;
      };
      for (int y = nodes.y0; y < nodes.y1; y += nodes.stride)
        for (int x = nodes.x0; x < nodes.x1; x += nodes.stride) node(x, y);
      // The image's last column and row close the lattice where the tile holds them.
      const bool last_x = nodes.x1 == w && (w - 1 - nodes.x0) % nodes.stride != 0;
      const bool last_y = nodes.y1 == h && (h - 1 - nodes.y0) % nodes.stride != 0;
      if (last_x)
        for (int y = nodes.y0; y < nodes.y1; y += nodes.stride) node(w - 1, y);
      if (last_y)
        for (int x = nodes.x0; x < nodes.x1; x += nodes.stride) node(x, h - 1);
      if (last_x && last_y) node(w - 1, h - 1);
      // The left column and top row at the neighbour's finer stride, which it interpolates from
      // (the image's last row and column are nodes already).
      if (nodes.left_stride < nodes.stride)
        for (int y = nodes.y0; y < nodes.y1; y += nodes.left_stride) node(nodes.x0, y);
      if (nodes.top_stride < nodes.stride)
        for (int x = nodes.x0; x < nodes.x1; x += nodes.top_stride) node(x, nodes.y0);
    }
  });
  // Every other pixel of a sparse tile: bilinear between the lattice nodes around it, which
  // lie in this tile or on the first column or row of the next ones.
  tbb::parallel_for(tbb::blocked_range<int>(0, tile_count), [&](const tbb::blocked_range<int>& tiles) {
    for (int t = tiles.begin(); t != tiles.end(); ++t) {
      const TileNodes nodes = tile_nodes(t);
      const int s = nodes.stride;
      if (s == 1) continue;
      // By lattice cell: nodes (xa, ya) to (xb, yb), the last ones closed by the image's edge;
      // one layer at a time, each a pair of rows in memory.
      for (int layer = 0; layer < out.count(); ++layer)
        out.dispatch(layer, [&](auto channels) {
          constexpr int kN = decltype(channels)::value;
          const size_t n = kN > 0 ? size_t(kN) : size_t(out.channels(layer));
          float* const base = out.base(layer);
          for (int ya = nodes.y0; ya < nodes.y1; ya += s) {
            const int yb = std::min(ya + s, h - 1);
            const size_t row_a = size_t(ya) * size_t(w), row_b = size_t(yb) * size_t(w);
            for (int y = ya; y < std::min(ya + s, nodes.y1); ++y) {
              const float v = yb > ya ? float(y - ya) / float(yb - ya) : 0.0f;
              for (int xa = nodes.x0; xa < nodes.x1; xa += s) {
                const int xb = std::min(xa + s, w - 1);
                const float* const pa = base + (row_a + size_t(xa)) * n;
                const float* const pb = base + (row_a + size_t(xb)) * n;
                const float* const pc = base + (row_b + size_t(xa)) * n;
                const float* const pd = base + (row_b + size_t(xb)) * n;
                for (int x = xa; x < std::min(xa + s, nodes.x1); ++x) {
                  const size_t p = size_t(y) * size_t(w) + size_t(x);
                  if (is_node[p]) continue;
                  const float u = xb > xa ? float(x - xa) / float(xb - xa) : 0.0f;
                  float* const o = base + p * n;
                  for (size_t k = 0; k < n; ++k)
                    o[k] = (1 - v) * ((1 - u) * pa[k] + u * pb[k]) + v * ((1 - u) * pc[k] + u * pd[k]);
                }
              }
            }
          }
        });
    }
  });
  // A firefly's own pixel in a sparse tile: its nodes limited it as they limit it for the pixels
  // about them, so its pixel is fitted again, where it enters as it is (a dot, not lost).
  if (fireflies) {
    std::vector<uint32_t> refit;
    for (size_t i = 0; i < index.size(); ++i) {
      if (!doubtful[i]) continue;
      const glm::vec2 p = index.position(uint32_t(i));
      const int x = std::min(w - 1, int(p.x)), y = std::min(h - 1, int(p.y));
      if (strides[size_t((y / kTile) * tiles_x + x / kTile)] > 1) refit.push_back(uint32_t(y) * uint32_t(w) + uint32_t(x));
    }
    std::sort(refit.begin(), refit.end());
    refit.erase(std::unique(refit.begin(), refit.end()), refit.end());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, refit.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
      FitScratch scratch;
      std::vector<float> pixel(static_cast<size_t>(channels));
      for (size_t k = r.begin(); k != r.end(); ++k) {
        const int x = int(refit[k] % uint32_t(w)), y = int(refit[k] / uint32_t(w));
        evaluate(scratch, x, y, false, pixel.data());
        out.store(refit[k], pixel.data());
      }
    });
  }
}

}  // namespace fdof
