#include "core/depth_raster.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/simd.h"

namespace fdof {
namespace {

constexpr int kBandRows = 32;          // pixel rows a task draws
constexpr size_t kChunkTriangles = 4096;  // triangles a task bins
constexpr float kBoxMargin = 1e-2f;    // pixels: the projected box's rounding, against the exact test's
constexpr float kSpanMargin = 1e-2f;   // pixels: a row's span's rounding, likewise

// The pixels whose centres a triangle's projection may cover, inclusive; empty when x0 > x1.
struct Box {
  int32_t x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  float z_near = 0.0f;  // the least view depth of the part drawn
  bool empty() const { return x0 > x1 || y0 > y1; }
};

// Camera space: x right, y up, the view along -z; a pixel's ray is t (x_film, y_film, -1), so t
// is the view depth. `projected` holds the corners' continuous pixel coordinates, computed once
// per vertex (NaN for a vertex at or behind the camera's plane).
struct Projection {
  float scale_x, scale_y, centre_x, centre_y;  // pixel = centre + (x, -y) / -z * scale
  glm::vec2 operator()(const glm::vec3& p) const {
    const float inv = -1.0f / p.z;
    return {centre_x + p.x * inv * scale_x, centre_y - p.y * inv * scale_y};
  }
};

Box screen_box(const glm::vec3 (&v)[3], const glm::vec2 (&projected)[3], int width, int height) {
  Box box;
  for (const glm::vec3& p : v)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return box;
  const float z_min = std::min({v[0].z, v[1].z, v[2].z}), z_max = std::max({v[0].z, v[1].z, v[2].z});
  if (!(z_min < 0.0f)) return box;  // wholly at or behind the camera's plane
  bool projected_finite = z_max < 0.0f;
  for (const glm::vec2& q : projected) projected_finite = projected_finite && std::isfinite(q.x) && std::isfinite(q.y);
  if (!projected_finite) {
    // A triangle that crosses the camera's plane (its projection reaches to infinity), or one so
    // near it that a corner's projection overflows: every row, each row's span found from its
    // edges as for any triangle.
    box.x0 = 0;
    box.x1 = width - 1;
    box.y0 = 0;
    box.y1 = height - 1;
    box.z_near = 0.0f;
    return box;
  }
  float x_lo = projected[0].x, x_hi = x_lo, y_lo = projected[0].y, y_hi = y_lo;
  for (const glm::vec2& q : projected) {
    x_lo = std::min(x_lo, q.x);
    x_hi = std::max(x_hi, q.x);
    y_lo = std::min(y_lo, q.y);
    y_hi = std::max(y_hi, q.y);
  }
  // Pixel i's centre is i + 0.5; clamped in float before it becomes an integer.
  const auto first = [](float lo, int size) { return int(std::clamp(std::ceil(lo - 0.5f - kBoxMargin), 0.0f, float(size))); };
  const auto last = [](float hi, int size) { return int(std::clamp(std::floor(hi - 0.5f + kBoxMargin), -1.0f, float(size - 1))); };
  box.x0 = first(x_lo, width);
  box.x1 = last(x_hi, width);
  box.y0 = first(y_lo, height);
  box.y1 = last(y_hi, height);
  box.z_near = -z_max;  // z is negative in front: the nearest corner has the largest
  return box;
}

// Whether the pixel with film coordinates q lies on the inner side of edge k (from corner k to
// corner k + 1), from the corners' film coordinates f: the 2D edge function (f_k - q) x (f_k+1 - q)
// turned by `turn` to the triangle's side, a tie (0) going by the sign of its gradient
// (f_k.y - f_k+1.y, f_k+1.x - f_k.x) taken lexicographically, as if q moved by (eps, eps^2).
// The corners' differences from q are rounded once, each corner alike for every triangle that
// shares it, so the triangles around a vertex agree on where q lies among their edges however
// near q is to the vertex; see draw_triangle.
bool inside_edge_2d(const glm::vec2 (&f)[3], int k, glm::vec2 q, float turn) {
  const glm::vec2 &p = f[k], &r = f[(k + 1) % 3];
  const float ux = p.x - q.x, uy = p.y - q.y, vx = r.x - q.x, vy = r.y - q.y;
  const float e = turn * (ux * vy - uy * vx);
  if (e != 0.0f) return e > 0.0f;
  const float gx = turn * (p.y - r.y), gy = turn * (r.x - p.x);
  // Both corners on the pixel's ray (the edge points at the eye): in 2D the edge is a point and
  // constrains nothing, on either side (else both triangles across it dropped the pixel).
  if (gx == 0.0f && gy == 0.0f) return true;
  return gx > 0.0f || (gx == 0.0f && gy > 0.0f);
}

// One row's run of pixels that a triangle may cover, with what its blocks of pixels test.
struct RowSpan {
  // Per triangle: the edges' x coefficients (e_k = edge_x[k] x_film + row_e[k]), which edges take
  // a pixel exactly on them, their rounding bounds, the corners' film coordinates and the turn
  // (for the 2D test), and the plane: t = offset / (normal_x x_film + normal_row).
  float edge_x[3];
  bool takes_ties[3];
  float e_rounding[3];
  glm::vec2 corner_film[3];
  float turn, offset, normal_x, z_near;
  const float* film_x;  // per column, padded past the last by kFilmPadding zeros
  int width;
  // Per row.
  float row_e[3];
  int x_first, x_last;  // the columns to test, inclusive
  float film_y, normal_row;
  float* z_row;
};

// Columns film_x holds past the image's last: a block reads whole registers.
constexpr int kFilmPadding = 8;

// Whether the pixel at column x, with edge values e[k] of which one or more are within their
// rounding of 0, lies inside: those edges by the 2D test, the others by their sign.
bool inside_unsure(const RowSpan& s, int x, const float (&e)[3]) {
  const glm::vec2 q(s.film_x[x], s.film_y);
  for (int k = 0; k < 3; ++k) {
    const float ek = e[k];
    const bool in = std::abs(ek) < s.e_rounding[k] ? inside_edge_2d(s.corner_film, k, q, -s.turn)
                                                    : ek > 0.0f || (ek == 0.0f && s.takes_ties[k]);
    if (!in) return false;
  }
  return true;
}

// The block of N pixels from column x: `inside` (a bit per lane) with its unsure lanes decided
// again by inside_unsure, from the lanes' edge values. A few pixels in a thousand take this.
template <int N>
int decide_unsure_lanes(const RowSpan& s, int x, const float (&lane_e)[3][N], int unsure_lanes, int inside) {
  for (int i = 0; i < N; ++i) {
    if (!(unsure_lanes >> i & 1)) continue;
    const float ei[3] = {lane_e[0][i], lane_e[1][i], lane_e[2][i]};
    inside = inside_unsure(s, x + i, ei) ? inside | 1 << i : inside & ~(1 << i);
  }
  return inside;
}

// A block that runs past the row's last pixel, lane by lane: depth t where `drawn` and nearer.
template <int N>
void draw_partial_block(const RowSpan& s, int x, const float (&t)[N], int drawn) {
  for (int i = 0; i < N && x + i < s.width; ++i)
    if ((drawn >> i & 1) && t[i] < s.z_row[x + i]) s.z_row[x + i] = t[i];
}

// The row's pixels four at a time (SSE). Each pixel's test and depth are the same arithmetic,
// lane for lane, as draw_span_avx2's, so the two draw the same bits.
void draw_span_sse(const RowSpan& s) {
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)), zero = _mm_setzero_ps();
  const __m128 near4 = _mm_set1_ps(s.z_near), offset4 = _mm_set1_ps(s.offset), nx = _mm_set1_ps(s.normal_x);
  const __m128 normal_row = _mm_set1_ps(s.normal_row);
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3), end = _mm_set1_epi32(s.x_last + 1);
  __m128 ex[3], row[3], tie[3], rounding[3];
  for (int k = 0; k < 3; ++k) {
    ex[k] = _mm_set1_ps(s.edge_x[k]);
    row[k] = _mm_set1_ps(s.row_e[k]);
    tie[k] = _mm_castsi128_ps(_mm_set1_epi32(s.takes_ties[k] ? -1 : 0));
    rounding[k] = _mm_set1_ps(s.e_rounding[k]);
  }
  float* const z_row = s.z_row;
  for (int x = s.x_first; x <= s.x_last; x += 4) {
    const bool whole = x + 4 <= s.width;
    if (whole && _mm_movemask_ps(_mm_cmpgt_ps(_mm_loadu_ps(z_row + x), near4)) == 0) continue;
    const __m128 fx = _mm_loadu_ps(s.film_x + x);
    __m128 inside = _mm_castsi128_ps(_mm_cmplt_epi32(_mm_add_epi32(_mm_set1_epi32(x), lane), end));
    const __m128 in_span = inside;
    __m128 e[3], unsure = _mm_setzero_ps();
    for (int k = 0; k < 3; ++k) {
      e[k] = _mm_add_ps(_mm_mul_ps(ex[k], fx), row[k]);
      inside = _mm_and_ps(inside, _mm_or_ps(_mm_cmpgt_ps(e[k], zero), _mm_and_ps(_mm_cmpeq_ps(e[k], zero), tie[k])));
      unsure = _mm_or_ps(unsure, _mm_cmplt_ps(_mm_and_ps(e[k], abs_mask), rounding[k]));
    }
    int any = _mm_movemask_ps(inside);
    if (const int unsure_lanes = _mm_movemask_ps(_mm_and_ps(unsure, in_span)); unsure_lanes != 0) {
      alignas(16) float lane_e[3][4];
      for (int k = 0; k < 3; ++k) _mm_store_ps(lane_e[k], e[k]);
      any = decide_unsure_lanes(s, x, lane_e, unsure_lanes, any);
      inside = simd::lane_mask(any);
    }
    if (any == 0) continue;
    // A depth in front of the eye, no nearer than the triangle's nearest corner: its rounding
    // could put a pixel a few ulps in front of it, and the early-out above, which trusts z_near,
    // would then decide by how the pixels are grouped into blocks. (A NaN or a depth behind the
    // eye, from a plane nearly through it, is not drawn, as before.)
    const __m128 t_plane = _mm_div_ps(offset4, _mm_add_ps(_mm_mul_ps(nx, fx), normal_row));
    const __m128 ahead = _mm_and_ps(inside, _mm_cmpgt_ps(t_plane, zero));
    const __m128 t = _mm_max_ps(near4, t_plane);
    if (whole) {
      const __m128 current = _mm_loadu_ps(z_row + x);
      const __m128 nearer = _mm_and_ps(ahead, _mm_cmplt_ps(t, current));
      _mm_storeu_ps(z_row + x, simd::select(current, t, nearer));
    } else {
      alignas(16) float tv[4];
      _mm_store_ps(tv, t);
      draw_partial_block(s, x, tv, _mm_movemask_ps(ahead));
    }
  }
}

// The same eight at a time, where the processor has AVX2 (no fused multiply-adds: the products
// and sums round as the SSE path's).
__attribute__((target("avx2"))) void draw_span_avx2(const RowSpan& s) {
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff)), zero = _mm256_setzero_ps();
  const __m256 near8 = _mm256_set1_ps(s.z_near), offset8 = _mm256_set1_ps(s.offset), nx = _mm256_set1_ps(s.normal_x);
  const __m256 normal_row = _mm256_set1_ps(s.normal_row);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), end = _mm256_set1_epi32(s.x_last + 1);
  __m256 ex[3], row[3], tie[3], rounding[3];
  for (int k = 0; k < 3; ++k) {
    ex[k] = _mm256_set1_ps(s.edge_x[k]);
    row[k] = _mm256_set1_ps(s.row_e[k]);
    tie[k] = _mm256_castsi256_ps(_mm256_set1_epi32(s.takes_ties[k] ? -1 : 0));
    rounding[k] = _mm256_set1_ps(s.e_rounding[k]);
  }
  float* const z_row = s.z_row;
  for (int x = s.x_first; x <= s.x_last; x += 8) {
    const bool whole = x + 8 <= s.width;
    if (whole && _mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(z_row + x), near8, _CMP_GT_OQ)) == 0) continue;
    const __m256 fx = _mm256_loadu_ps(s.film_x + x);
    __m256 inside = _mm256_castsi256_ps(_mm256_cmpgt_epi32(end, _mm256_add_epi32(_mm256_set1_epi32(x), lane)));
    const __m256 in_span = inside;
    __m256 e[3], unsure = _mm256_setzero_ps();
    for (int k = 0; k < 3; ++k) {
      e[k] = _mm256_add_ps(_mm256_mul_ps(ex[k], fx), row[k]);
      inside = _mm256_and_ps(inside, _mm256_or_ps(_mm256_cmp_ps(e[k], zero, _CMP_GT_OQ),
                                                  _mm256_and_ps(_mm256_cmp_ps(e[k], zero, _CMP_EQ_OQ), tie[k])));
      unsure = _mm256_or_ps(unsure, _mm256_cmp_ps(_mm256_and_ps(e[k], abs_mask), rounding[k], _CMP_LT_OQ));
    }
    int any = _mm256_movemask_ps(inside);
    if (const int unsure_lanes = _mm256_movemask_ps(_mm256_and_ps(unsure, in_span)); unsure_lanes != 0) {
      alignas(32) float lane_e[3][8];
      for (int k = 0; k < 3; ++k) _mm256_store_ps(lane_e[k], e[k]);
      any = decide_unsure_lanes(s, x, lane_e, unsure_lanes, any);
      alignas(32) int32_t bits[8];
      for (int i = 0; i < 8; ++i) bits[i] = any >> i & 1 ? -1 : 0;
      inside = _mm256_castsi256_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(bits)));
    }
    if (any == 0) continue;
    const __m256 t_plane = _mm256_div_ps(offset8, _mm256_add_ps(_mm256_mul_ps(nx, fx), normal_row));
    const __m256 ahead = _mm256_and_ps(inside, _mm256_cmp_ps(t_plane, zero, _CMP_GT_OQ));
    const __m256 t = _mm256_max_ps(near8, t_plane);
    if (whole) {
      const __m256 current = _mm256_loadu_ps(z_row + x);
      const __m256 nearer = _mm256_and_ps(ahead, _mm256_cmp_ps(t, current, _CMP_LT_OQ));
      _mm256_storeu_ps(z_row + x, _mm256_blendv_ps(current, t, nearer));
    } else {
      alignas(32) float tv[8];
      _mm256_store_ps(tv, t);
      draw_partial_block(s, x, tv, _mm256_movemask_ps(ahead));
    }
  }
}

bool has_avx2() {
  static const bool avx2 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return avx2;
}

// Draws one triangle into rows y0..y1 of the band. e_k(d) = d . E_k is the signed volume of the
// ray d and edge k, E_k = v_k x v_k+1; d meets the interior where all three are positive (E_k
// turned to the triangle's side). For the two triangles on either side of an edge, E is the same
// cross product of the same floats with its sign changed, so each e is exactly the other's
// negative and at most one of them takes a pixel near their edge. Where |e| is within its
// rounding of 0 (pixel centres within about 1e-6 of an edge's plane), the edge is decided by
// inside_edge_2d instead: E's rounding tilts each edge's plane a little differently, so that
// near a vertex the planes through it no longer meet in one line and a pixel there could fall
// between all its triangles; the 2D test rounds relative to the pixel and breaks ties
// consistently, so that one triangle of a fan takes each pixel.
// column_scale and column_offset take a film x to a pixel column: x = x_film s + c. No pixel the
// triangle covers is nearer than z_near (its depths are clamped to it): a block of pixels already
// nearer than it is not tested.
void draw_triangle(const glm::vec3 (&v)[3], int x0, int x1, int y0, int y1, float z_near, const float* film_x,
                   const float* film_y, float column_scale, float column_offset, float max_film_x, float max_film_y,
                   int width, float* depth, bool eight_wide) {
  // E in double, rounded once: in float its rounding, relative to |v_k| |v_k+1| rather than to
  // |E|, tilted the edge's plane by about 1e-7 / sin(the angle the edge subtends), a tenth of a
  // pixel for a centimetre at 2.5 m. Still exactly antisymmetric: cross(b, a) = -cross(a, b).
  glm::vec3 edge[3];
  for (int k = 0; k < 3; ++k) edge[k] = glm::vec3(glm::cross(glm::dvec3(v[k]), glm::dvec3(v[(k + 1) % 3])));
  // The depth comes from the plane, t = (n . v0) / (n . d), n from the edges' differences; n . v0
  // is also the triple product v0 . (v1 x v2), whose sign tells the side of the triangle the eye
  // is on, here without the triple product's cancellation (terms D^3 for a triangle D away that
  // cancel to D s^2 for one of size s: for 2.5 m and 1 cm, 4e-3 of the depth in float).
  // Both in double, rounded once: in float the sign came out wrong for needle-thin triangles
  // nearly edge-on (3 in 10 of a fan of them), and a floor seen at a grazing angle from 1 cm
  // above lost 4e-5 of its depths (a review's experiments).
  const glm::dvec3 v0(v[0]);
  const glm::dvec3 normal_d = glm::cross(glm::dvec3(v[1]) - v0, glm::dvec3(v[2]) - v0);
  const glm::vec3 normal(normal_d);
  const float offset = float(glm::dot(normal_d, v0));
  if (!(offset != 0.0f) || !std::isfinite(offset) || !std::isfinite(normal.x) || !std::isfinite(normal.y) ||
      !std::isfinite(normal.z))
    return;  // the plane through the eye, or degenerate
  const float turn = offset > 0.0f ? 1.0f : -1.0f;
  for (glm::vec3& e : edge) e *= turn;
  // The corners' film coordinates, for the 2D test of an edge whose two corners are in front of
  // the camera; an edge that reaches behind it keeps the 3D test's sign. Decided per edge, from
  // its corners alone, so that the triangles on either side of it decide alike (per triangle, a
  // triangle crossing the camera's plane and its neighbour in front left holes along their edge).
  glm::vec2 corner_film[3];
  bool edge_in_front[3];
  for (int k = 0; k < 3; ++k) corner_film[k] = v[k].z < 0.0f ? glm::vec2(v[k].x / -v[k].z, v[k].y / -v[k].z) : glm::vec2(0.0f);
  for (int k = 0; k < 3; ++k) edge_in_front[k] = v[k].z < 0.0f && v[(k + 1) % 3].z < 0.0f;
  // e's rounding, per edge: E's to float and the evaluation's (a few ulps of |E.x| max |x_film| +
  // |E.y| max |y_film| + |E.z|), and the double cross product's (1e-15 of |v_k| |v_k+1| |d|).
  // The same for the triangle across the edge.
  const float max_d = max_film_x + max_film_y + 1.0f;  // |d|_1 bounds |d|
  const auto l1 = [](const glm::vec3& u) { return std::abs(u.x) + std::abs(u.y) + std::abs(u.z); };
  float e_rounding[3];
  for (int k = 0; k < 3; ++k) {
    const glm::vec3& e = edge[k];
    e_rounding[k] = edge_in_front[k] ? 3e-7f * (std::abs(e.x) * max_film_x + std::abs(e.y) * max_film_y + std::abs(e.z)) +
                                   1e-15f * (l1(v[k]) * l1(v[(k + 1) % 3]) * max_d)
                             : 0.0f;
  }
  bool takes_ties[3];
  for (int k = 0; k < 3; ++k) {
    const glm::vec3& e = edge[k];
    if (!std::isfinite(e.x) || !std::isfinite(e.y) || !std::isfinite(e.z)) return;
    takes_ties[k] = e.x > 0.0f || (e.x == 0.0f && (e.y > 0.0f || (e.y == 0.0f && e.z > 0.0f)));
  }
  // A row's span, the three edges in the lanes of one register (the fourth an edge no pixel is
  // outside of): edge k crosses row y where e_k = a_k x_film + r_k = 0, r_k = b_k y_film - c_k, at
  // pixel column -r_k / a_k s + c. The pixels whose e is within its rounding of 0 are tested, as
  // the neighbour across the edge tests them (its a and r are these negated, its bound the same).
  const __m128 a = _mm_setr_ps(edge[0].x, edge[1].x, edge[2].x, 0.0f);
  const __m128 b = _mm_setr_ps(edge[0].y, edge[1].y, edge[2].y, 0.0f);
  const __m128 c = _mm_setr_ps(edge[0].z, edge[1].z, edge[2].z, -1.0f);
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)), zero = _mm_setzero_ps();
  const __m128 rising = _mm_cmpgt_ps(a, zero), falling = _mm_cmplt_ps(a, zero), flat = _mm_cmpeq_ps(a, zero);
  const __m128 inv_a = _mm_andnot_ps(flat, _mm_div_ps(_mm_set1_ps(1.0f), a));
  const __m128 to_column = _mm_mul_ps(inv_a, _mm_set1_ps(-column_scale));
  // The columns within e's rounding (the 3D test's unsure band, and the evaluation's) of the
  // crossing, as many as the row holds for its flattest edge.
  const __m128 e_bound = _mm_setr_ps(e_rounding[0], e_rounding[1], e_rounding[2], 0.0f);
  const __m128 evaluation = _mm_mul_ps(_mm_set1_ps(5e-7f), _mm_add_ps(_mm_mul_ps(_mm_and_ps(a, abs_mask), _mm_set1_ps(max_film_x)),
                                                                      _mm_add_ps(_mm_and_ps(b, abs_mask), _mm_and_ps(c, abs_mask))));
  const __m128 band = _mm_add_ps(_mm_mul_ps(_mm_add_ps(e_bound, evaluation), _mm_and_ps(to_column, abs_mask)),
                                 _mm_set1_ps(kSpanMargin));
  const __m128 column_offset4 = _mm_set1_ps(column_offset);
  const __m128 minus_inf = _mm_set1_ps(-std::numeric_limits<float>::infinity());
  const __m128 plus_inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  RowSpan span;
  for (int k = 0; k < 3; ++k) {
    span.edge_x[k] = edge[k].x;
    span.takes_ties[k] = takes_ties[k];
    span.e_rounding[k] = e_rounding[k];
    span.corner_film[k] = corner_film[k];
  }
  span.turn = turn;
  span.offset = offset;
  span.normal_x = normal.x;
  span.z_near = z_near;
  span.film_x = film_x;
  span.width = width;
  for (int y = y0; y <= y1; ++y) {
    const __m128 r = _mm_sub_ps(_mm_mul_ps(b, _mm_set1_ps(film_y[y])), c);
    // Wholly and surely outside an edge that runs along the row.
    if (_mm_movemask_ps(_mm_and_ps(flat, _mm_cmplt_ps(r, _mm_sub_ps(zero, e_bound)))) != 0) continue;
    const __m128 crossing = _mm_add_ps(_mm_mul_ps(r, to_column), column_offset4);
    __m128 lo4 = simd::select(minus_inf, _mm_sub_ps(crossing, band), rising);
    __m128 hi4 = simd::select(plus_inf, _mm_add_ps(crossing, band), falling);
    lo4 = _mm_max_ps(lo4, _mm_movehl_ps(lo4, lo4));
    hi4 = _mm_min_ps(hi4, _mm_movehl_ps(hi4, hi4));
    const float lo = std::max(float(x0), _mm_cvtss_f32(_mm_max_ss(lo4, _mm_shuffle_ps(lo4, lo4, 1))));
    const float hi = std::min(float(x1), _mm_cvtss_f32(_mm_min_ss(hi4, _mm_shuffle_ps(hi4, hi4, 1))));
    if (!(lo <= hi)) continue;
    alignas(16) float row_r[4];
    _mm_store_ps(row_r, r);
    for (int k = 0; k < 3; ++k) span.row_e[k] = row_r[k];
    span.x_first = std::max(x0, int(std::floor(lo)));
    span.x_last = std::min(x1, int(std::ceil(hi)));
    span.film_y = film_y[y];
    span.normal_row = normal.y * film_y[y] - normal.z;
    span.z_row = depth + size_t(y) * size_t(width);
    if (eight_wide)
      draw_span_avx2(span);
    else
      draw_span_sse(span);
  }
}

}  // namespace

DepthRasterStats rasterize_depth(const Scene& scene, const Camera& camera, int width, int height, float* depth,
                                 tbb::task_arena& arena, RasterBlocks blocks) {
  DepthRasterStats stats;
  if (width <= 0 || height <= 0 || !(camera.tan_half_x > 0.0f) || !(camera.tan_half_y > 0.0f)) return stats;
  std::vector<size_t> vertex_base(scene.meshes.size() + 1, 0), triangle_base(scene.meshes.size() + 1, 0);
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    vertex_base[m + 1] = vertex_base[m] + scene.meshes[m].positions.size();
    triangle_base[m + 1] = triangle_base[m] + scene.meshes[m].triangles.size();
  }
  const size_t triangles = triangle_base.back();
  std::vector<glm::vec3> vertices(vertex_base.back());   // camera space
  std::vector<glm::vec2> projected(vertex_base.back());  // continuous pixel coordinates
  const Projection project{0.5f * float(width) / camera.tan_half_x, 0.5f * float(height) / camera.tan_half_y, 0.5f * float(width),
                           0.5f * float(height)};
  std::vector<Box> boxes(triangles);
  std::vector<float> film_x(size_t(width) + kFilmPadding, 0.0f), film_y(static_cast<size_t>(height));
  for (int x = 0; x < width; ++x) film_x[size_t(x)] = (2.0f * (float(x) + 0.5f) / float(width) - 1.0f) * camera.tan_half_x;
  for (int y = 0; y < height; ++y) film_y[size_t(y)] = (1.0f - 2.0f * (float(y) + 0.5f) / float(height)) * camera.tan_half_y;
  // World to camera space by the rotation's inverse (its transpose where it is orthonormal, as
  // scene cameras are made; a pixel's traced ray is rotation (x_film, y_film, -1) either way). In
  // double, so that a vertex far from the origin keeps its offset from a camera near it.
  const glm::dmat3 to_camera = glm::inverse(glm::dmat3(camera.rotation));
  const glm::dvec3 origin(camera.origin);
  // Triangle i of mesh m: its vertices' global indices, the count of vertices for one out of range.
  const auto corners = [&](size_t m, size_t i, size_t (&c)[3]) {
    const glm::uvec3 t = scene.meshes[m].triangles[i];
    const size_t base = vertex_base[m], count = scene.meshes[m].positions.size();
    const size_t none = vertex_base.back();
    c[0] = t.x < count ? base + t.x : none;
    c[1] = t.y < count ? base + t.y : none;
    c[2] = t.z < count ? base + t.z : none;
  };
  const glm::vec3 nan(std::numeric_limits<float>::quiet_NaN());
  const auto triangle = [&](size_t m, size_t i, glm::vec3 (&v)[3]) {
    size_t c[3];
    corners(m, i, c);
    for (int k = 0; k < 3; ++k) v[k] = c[k] < vertices.size() ? vertices[c[k]] : nan;
  };
  const float column_scale = 0.5f * float(width) / camera.tan_half_x, column_offset = 0.5f * float(width) - 0.5f;
  const int bands = (height + kBandRows - 1) / kBandRows;
  const bool eight_wide = blocks == RasterBlocks::widest && has_avx2();
  const size_t chunks = (triangles + kChunkTriangles - 1) / kChunkTriangles;
  // Per chunk of triangles and band: how many of the chunk's triangles the band meets, then where
  // they go in the band's list. Each band lists its triangles in the scene's order, so that of
  // two at the same depth the same one is drawn whatever the threads.
  std::vector<uint32_t> counts(chunks * size_t(bands), 0), listed;
  std::vector<uint64_t> offsets(chunks * size_t(bands)), band_start(size_t(bands) + 1);
  // A chunk's triangles by (mesh, index): the chunks cut across meshes.
  const auto for_chunk = [&](size_t c, auto&& f) {
    const size_t g0 = c * kChunkTriangles, g1 = std::min(triangles, g0 + kChunkTriangles);
    size_t m = size_t(std::upper_bound(triangle_base.begin(), triangle_base.end(), g0) - triangle_base.begin()) - 1;
    for (size_t g = g0; g < g1; ++g) {
      while (g >= triangle_base[m + 1]) ++m;
      f(m, g - triangle_base[m], g);
    }
  };
  arena.execute([&] {
    tbb::parallel_for(size_t(0), scene.meshes.size(), [&](size_t m) {
      const std::vector<glm::vec3>& p = scene.meshes[m].positions;
      tbb::parallel_for(tbb::blocked_range<size_t>(0, p.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          const glm::vec3 c(to_camera * (glm::dvec3(p[i]) - origin));
          vertices[vertex_base[m] + i] = c;
          // Used only where the triangle is in front (NaN otherwise, which the box test catches).
          projected[vertex_base[m] + i] = c.z < 0.0f ? project(c) : glm::vec2(std::numeric_limits<float>::quiet_NaN());
        }
      });
    });
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
      uint32_t* count = &counts[c * size_t(bands)];
      for_chunk(c, [&](size_t m, size_t i, size_t g) {
        size_t c[3];
        corners(m, i, c);
        glm::vec3 v[3];
        glm::vec2 q[3];
        for (int k = 0; k < 3; ++k) {
          v[k] = c[k] < vertices.size() ? vertices[c[k]] : nan;
          q[k] = c[k] < vertices.size() ? projected[c[k]] : glm::vec2(0.0f);
        }
        boxes[g] = screen_box(v, q, width, height);
        if (boxes[g].empty()) return;
        for (int b = boxes[g].y0 / kBandRows; b <= boxes[g].y1 / kBandRows; ++b) ++count[b];
      });
    });
    // Band by band, chunk by chunk: the offsets of each (band, chunk) in the lists.
    uint64_t total = 0;  // 64 bits: a list past 2^32 entries fails to allocate, not wraps
    for (int b = 0; b < bands; ++b) {
      band_start[size_t(b)] = total;
      for (size_t c = 0; c < chunks; ++c) {
        offsets[c * size_t(bands) + size_t(b)] = total;
        total += counts[c * size_t(bands) + size_t(b)];
      }
    }
    band_start[size_t(bands)] = total;
    listed.resize(total);
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
      uint64_t* next = &offsets[c * size_t(bands)];
      for_chunk(c, [&](size_t, size_t, size_t g) {
        if (boxes[g].empty()) return;
        for (int b = boxes[g].y0 / kBandRows; b <= boxes[g].y1 / kBandRows; ++b) listed[next[b]++] = uint32_t(g);
      });
    });
    tbb::parallel_for(0, bands, [&](int b) {
      const int row0 = b * kBandRows, row1 = std::min(height, row0 + kBandRows) - 1;
      // In the scene's order, so that of two triangles at the same depth the same one is drawn
      // whatever the threads. (Nearest first, sorted by their nearest depth, was slower: the
      // sort cost more than the pixels it spared.)
      size_t m = 0;
      for (uint64_t k = band_start[size_t(b)]; k < band_start[size_t(b) + 1]; ++k) {
        const size_t g = listed[k];
        while (g >= triangle_base[m + 1]) ++m;
        const Box& box = boxes[g];
        glm::vec3 v[3];
        triangle(m, g - triangle_base[m], v);
        draw_triangle(v, box.x0, box.x1, std::max(box.y0, row0), std::min(box.y1, row1), box.z_near, film_x.data(),
                      film_y.data(), column_scale, column_offset, camera.tan_half_x, camera.tan_half_y, width, depth,
                      eight_wide);
      }
    });
  });
  for (const Box& box : boxes) stats.triangles_drawn += box.empty() ? 0 : 1;
  const auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  stats.scratch_bytes = bytes(vertices) + bytes(projected) + bytes(boxes) + bytes(counts) + bytes(offsets) +
                        bytes(band_start) + bytes(listed) + bytes(film_x) + bytes(film_y);
  return stats;
}

}  // namespace fdof
