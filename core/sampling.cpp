#include "core/sampling.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numbers>

namespace fdof {

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// A direction table: word j is what index bit j contributes, the first output digit in the MSB.
using Directions = std::array<uint32_t, 32>;

// Sobol direction numbers from a primitive polynomial of degree `s` with inner coefficients `a`
// and initial values m_1..m_s, the recurrence of Joe & Kuo (new-joe-kuo-6.21201, Bratley-Fox).
constexpr Directions joe_kuo_directions(int s, uint32_t a, std::array<uint32_t, 8> m) {
  Directions v{};
  for (int k = 0; k < 32; ++k) {
    if (k < s) {
      v[k] = m[k] << (31 - k);
    } else {
      uint32_t x = v[k - s] ^ (v[k - s] >> s);
      for (int j = 1; j < s; ++j) {
        if ((a >> (s - 1 - j)) & 1u) x ^= v[k - j];
      }
      v[k] = x;
    }
  }
  return v;
}

constexpr Directions van_der_corput_directions() {
  Directions v{};
  for (int k = 0; k < 32; ++k) v[k] = 1u << (31 - k);
  return v;
}

// Joe-Kuo dimension 2 (s = 1, a = 0, m = {1}): the Pascal matrix mod 2. With van der Corput it
// is the classic (0, 2)-sequence.
constexpr Directions kDim0 = van_der_corput_directions();
constexpr Directions kDim1 = joe_kuo_directions(1, 0, {1});

// The lens pair (2, 3) cannot be Joe-Kuo dimensions 3 and 4: both begin m = {1, 3}, so their
// first two generator columns coincide and the first 4 points lie on the diagonal (no 2x2
// stratification); that pair is not a (0, 2)-sequence at any useful count. Instead dims (2, 3)
// are dims (0, 1) evaluated at the index T*i, where T is a fixed unit upper-triangular binary
// matrix. Such a T maps every aligned block of 2^m indices onto itself, so (2, 3) is a
// (0, 2)-sequence exactly like (0, 1); T only decides how the two pairs are correlated.
// T came from a greedy beam search over its columns (column j = image of index bit j) that
// required every "square" 4D stratum (2^a x 2^a pixel cells x 2^b x 2^b lens cells, 2a + 2b = m)
// to hold exactly one of the first 2^m points for m <= 16, and minimised the 4D t-value: it is
// <= 2 for m <= 9, 3 for m <= 14, 4 for m <= 20, 5 for m <= 25, 6 up to m = 32. Joe-Kuo dims
// 0..3 have t <= 3 throughout but fail squares at m = 2 (2x2 lens cells), 6 (2x2 pixel x 4x4
// lens) and 8 (16x16 lens; 4x4 pixel x 4x4 lens).
constexpr std::array<uint32_t, 32> kLensIndexMatrix = {
    0x00000001u, 0x00000002u, 0x00000005u, 0x0000000au, 0x00000010u, 0x00000021u, 0x00000064u,
    0x000000c2u, 0x00000135u, 0x0000020fu, 0x00000639u, 0x000008e7u, 0x00001862u, 0x000029b1u,
    0x00007d31u, 0x0000d123u, 0x00012be9u, 0x00031374u, 0x00059490u, 0x0009706cu, 0x0011bb3au,
    0x0034e7dcu, 0x005a60e7u, 0x00dcfc6fu, 0x01716cf1u, 0x03f36fc5u, 0x05227095u, 0x0e56618fu,
    0x1b9932c3u, 0x2902a77au, 0x6bfc2d71u, 0xe0c5fe18u};

// Directions of `base` composed with the index matrix, so evaluation stays one XOR per index bit.
constexpr Directions compose_with_index_matrix(const Directions& base) {
  Directions v{};
  for (int j = 0; j < 32; ++j) {
    uint32_t x = 0;
    for (int r = 0; r < 32; ++r) {
      if ((kLensIndexMatrix[j] >> r) & 1u) x ^= base[r];
    }
    v[j] = x;
  }
  return v;
}

constexpr std::array<Directions, kSobolDimensions> kDirections = {
    kDim0, kDim1, compose_with_index_matrix(kDim0), compose_with_index_matrix(kDim1)};

inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

// Laine-Karras style hash on the bit-reversed value: every step flips bit k by a function of
// the bits below it only (x ^= x * even, x += c, x *= odd), which is exactly a nested uniform
// (Owen) scramble of the digits, so every elementary interval maps onto one of the same shape.
// Constants from Vegdahl's improved LK hash (psychopath.io, 2021), which fixes the weak mixing
// of the high digits in Burley 2020's original constants.
inline uint32_t nested_uniform_scramble(uint32_t x, uint32_t seed) {
  x = reverse_bits(x);
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return reverse_bits(x);
}

// Truncating to 24 bits (rather than rounding) keeps every point inside its dyadic stratum
// down to 2^-24 and never yields 1.
inline float bits_to_unit_float(uint32_t x) { return static_cast<float>(x >> 8) * 0x1p-24f; }

}  // namespace

uint64_t mix_bits(uint64_t v) {
  v ^= v >> 30;
  v *= 0xbf58476d1ce4e5b9ULL;
  v ^= v >> 27;
  v *= 0x94d049bb133111ebULL;
  v ^= v >> 31;
  return v;
}

uint64_t hash_keys(uint64_t a, uint64_t b, uint64_t c, uint64_t d) {
  // The golden-ratio offsets keep zero keys from hashing to zero (mix_bits(0) == 0).
  constexpr uint64_t kGolden = 0x9e3779b97f4a7c15ULL;
  uint64_t h = mix_bits(a + kGolden);
  h = mix_bits(h ^ (b + 2 * kGolden));
  h = mix_bits(h ^ (c + 3 * kGolden));
  h = mix_bits(h ^ (d + 4 * kGolden));
  return h;
}

// PCG32 (O'Neill, pcg32_srandom_r / pcg32_random_r: XSH RR output of a 64-bit LCG).
Rng::Rng(uint64_t seed, uint64_t stream) {
  state = 0;
  inc = (stream << 1) | 1u;
  next_u32();
  state += seed;
  next_u32();
}

uint32_t Rng::next_u32() {
  const uint64_t old = state;
  state = old * 6364136223846793005ULL + inc;
  const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18) ^ old) >> 27);
  const uint32_t rot = static_cast<uint32_t>(old >> 59);
  return (xorshifted >> rot) | (xorshifted << ((32 - rot) & 31));
}

float Rng::next_float() { return bits_to_unit_float(next_u32()); }

uint32_t sobol_dimension_seed(int dim, uint64_t seed) {
  return static_cast<uint32_t>(hash_keys(seed, static_cast<uint64_t>(dim)) >> 32);
}

float sobol_owen_seeded(uint32_t index, int dim, uint32_t dimension_seed) {
  // Dimensions past the table wrap around; the scramble seed still differs, so they act as
  // independently scrambled copies rather than repeats.
  const Directions& v = kDirections[static_cast<unsigned>(dim) % kSobolDimensions];
  uint32_t x = 0;
  for (uint32_t i = index; i != 0; i &= i - 1) x ^= v[std::countr_zero(i)];
  return bits_to_unit_float(nested_uniform_scramble(x, dimension_seed));
}

float sobol_owen(uint32_t index, int dim, uint64_t seed) {
  return sobol_owen_seeded(index, dim, sobol_dimension_seed(dim, seed));
}

glm::vec2 square_to_concentric_disk(glm::vec2 u) {
  const glm::vec2 o = 2.0f * u - 1.0f;
  if (o.x == 0.0f && o.y == 0.0f) return glm::vec2(0.0f);
  float r, theta;
  if (std::abs(o.x) > std::abs(o.y)) {
    r = o.x;
    theta = (kPi / 4.0f) * (o.y / o.x);
  } else {
    r = o.y;
    theta = kPi / 2.0f - (kPi / 4.0f) * (o.x / o.y);
  }
  return r * glm::vec2(std::cos(theta), std::sin(theta));
}

glm::vec2 square_to_aperture(glm::vec2 u, int blades, float rotation) {
  if (blades < 3) return square_to_concentric_disk(u);
  // u.x picks the wedge (origin, vertex i, vertex i+1) and, rescaled, the distance from the
  // centre; sqrt makes it uniform in area. u.y runs along the outer edge.
  const float n = static_cast<float>(blades);
  const float x = u.x * n;
  const int wedge = std::min(static_cast<int>(x), blades - 1);
  const float radial = std::sqrt(std::clamp(x - static_cast<float>(wedge), 0.0f, 1.0f));
  const float step = 2.0f * kPi / n;
  const float a0 = rotation + step * static_cast<float>(wedge);
  const float a1 = a0 + step;
  const glm::vec2 v0(std::cos(a0), std::sin(a0));
  const glm::vec2 v1(std::cos(a1), std::sin(a1));
  return radial * ((1.0f - u.y) * v0 + u.y * v1);
}

float aperture_shape_area(int blades) {
  if (blades < 3) return kPi;
  const float n = static_cast<float>(blades);
  return 0.5f * n * std::sin(2.0f * kPi / n);
}

glm::vec3 square_to_cosine_hemisphere(glm::vec2 u) {
  const glm::vec2 d = square_to_concentric_disk(u);
  const float z = std::sqrt(std::max(0.0f, 1.0f - d.x * d.x - d.y * d.y));
  return glm::vec3(d.x, d.y, z);
}

glm::vec3 square_to_uniform_sphere(glm::vec2 u) {
  const float z = 1.0f - 2.0f * u.x;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 2.0f * kPi * u.y;
  return glm::vec3(r * std::cos(phi), r * std::sin(phi), z);
}

// Heitz 2019, "A Low-Distortion Map Between Triangle and Square": no sqrt, and neighbouring
// points of the square stay neighbours in the triangle (better stratification than sqrt).
glm::vec2 square_to_triangle(glm::vec2 u) {
  float b1, b2;
  if (u.x < u.y) {
    b1 = 0.5f * u.x;
    b2 = u.y - b1;
  } else {
    b2 = 0.5f * u.y;
    b1 = u.x - b2;
  }
  return glm::vec2(b1, b2);
}

float spherical_triangle_solid_angle(glm::vec3 a, glm::vec3 b, glm::vec3 c) {
  const float triple = std::abs(glm::dot(a, glm::cross(b, c)));
  const float denom = 1.0f + glm::dot(a, b) + glm::dot(b, c) + glm::dot(c, a);
  const float omega = 2.0f * std::atan2(triple, denom);
  return std::isfinite(omega) ? std::max(omega, 0.0f) : 0.0f;
}

glm::vec3 square_to_spherical_triangle(glm::vec3 a_f, glm::vec3 b_f, glm::vec3 c_f, float solid_angle, glm::vec2 u) {
  // In double: on a thin sliver (a strip light seen edge-on) the arc from a to c is short, and
  // in float cos(b_hat) then took only about a hundred distinct values next to 1, bunching the
  // samples across the strip's width (11% off on a 1 m x 1 mm strip 0.3 m away).
  const glm::dvec3 a(a_f), b(b_f), c(c_f);
  const auto unit_perpendicular_d = [](glm::dvec3 v, glm::dvec3 n) { return glm::normalize(v - glm::dot(v, n) * n); };
  // The angle alpha at vertex a, between the great arcs toward b and c, as its cosine and sine:
  // no inverse trigonometry (the area comes in as the solid angle, alpha + beta + gamma - pi).
  const glm::dvec3 n_ab = glm::cross(a, b), n_ac = glm::cross(a, c);
  const double len = glm::length(n_ab) * glm::length(n_ac);
  if (!(len > 0.0) || !(solid_angle > 0.0f)) return a_f;
  const double cos_alpha = std::clamp(glm::dot(n_ab, n_ac) / len, -1.0, 1.0);
  const double sin_alpha = std::sqrt(std::max(0.0, 1.0 - cos_alpha * cos_alpha));
  // The sub-triangle a, b, c_hat with c_hat on the arc from a to c has area u.x times the whole.
  const double area_hat = double(u.x) * double(solid_angle);
  const double sin_hat = std::sin(area_hat), cos_hat = std::cos(area_hat);
  const double s = sin_hat * cos_alpha - cos_hat * sin_alpha;  // sin(area_hat - alpha)
  const double t = cos_hat * cos_alpha + sin_hat * sin_alpha;  // cos(area_hat - alpha)
  const double p = t - cos_alpha;                              // Arvo's u
  const double q = s + sin_alpha * glm::dot(a, b);             // Arvo's v (cos of arc ab)
  const double denom = (q * s + p * t) * sin_alpha;
  const double cos_b_hat = denom != 0.0 ? std::clamp(((q * t - p * s) * cos_alpha - q) / denom, -1.0, 1.0) : 1.0;
  const glm::dvec3 c_hat =
      cos_b_hat * a + std::sqrt(std::max(0.0, 1.0 - cos_b_hat * cos_b_hat)) * unit_perpendicular_d(c, a);
  // Along the arc from b to c_hat, with z = cos of the arc from b uniform in the area.
  const double cos_bc = glm::dot(c_hat, b);
  if (cos_bc > 1.0 - 1e-14) return b_f;
  const double z = 1.0 - double(u.y) * (1.0 - cos_bc);
  const glm::dvec3 w = z * b + std::sqrt(std::max(0.0, 1.0 - z * z)) * unit_perpendicular_d(c_hat, b);
  return glm::vec3(glm::normalize(w));
}

}  // namespace fdof
