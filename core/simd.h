// SSE4.1 operations the analysis and the rasterizer use, with SSE2 equivalents for the baseline
// x86-64 build (FDOF_ARCH_FLAGS empty): the same results lane for lane.
#pragma once
#include <emmintrin.h>

#include <cstdint>
#if defined(__SSE4_1__)
#include <smmintrin.h>
#endif

namespace fdof::simd {

// b where `mask` is set, else a; each lane of `mask` all ones or all zeros (a comparison's).
inline __m128 select(__m128 a, __m128 b, __m128 mask) {
#if defined(__SSE4_1__)
  return _mm_blendv_ps(a, b, mask);
#else
  return _mm_or_ps(_mm_and_ps(mask, b), _mm_andnot_ps(mask, a));
#endif
}

// floor, lane by lane (-0 may come out as +0 without SSE4.1; NaN and |x| >= 2^23 unchanged).
inline __m128 floor(__m128 x) {
#if defined(__SSE4_1__)
  return _mm_floor_ps(x);
#else
  const __m128 truncated = _mm_cvtepi32_ps(_mm_cvttps_epi32(x));
  const __m128 floored = _mm_sub_ps(truncated, _mm_and_ps(_mm_cmpgt_ps(truncated, x), _mm_set1_ps(1.0f)));
  // Already whole (or NaN): cvttps would overflow there.
  const __m128 keep = _mm_or_ps(_mm_cmpge_ps(_mm_andnot_ps(_mm_set1_ps(-0.0f), x), _mm_set1_ps(8388608.0f)), _mm_cmpunord_ps(x, x));
  return select(floored, x, keep);
#endif
}

// (v0 + v2) + (v1 + v3).
inline float horizontal_sum(__m128 v) {
  const __m128 pairs = _mm_add_ps(v, _mm_movehl_ps(v, v));
  return _mm_cvtss_f32(_mm_add_ss(pairs, _mm_shuffle_ps(pairs, pairs, 1)));
}

// All ones in lane i where bit i of `bits` (0 to 15) is set, else zeros.
inline __m128 lane_mask(int bits) {
  alignas(16) static constexpr int32_t kLaneMasks[16][4] = {
      {0, 0, 0, 0},   {-1, 0, 0, 0},   {0, -1, 0, 0},   {-1, -1, 0, 0},   {0, 0, -1, 0},   {-1, 0, -1, 0},
      {0, -1, -1, 0}, {-1, -1, -1, 0}, {0, 0, 0, -1},   {-1, 0, 0, -1},   {0, -1, 0, -1},  {-1, -1, 0, -1},
      {0, 0, -1, -1}, {-1, 0, -1, -1}, {0, -1, -1, -1}, {-1, -1, -1, -1}};
  return _mm_load_ps(reinterpret_cast<const float*>(kLaneMasks[bits & 15]));
}

}  // namespace fdof::simd
