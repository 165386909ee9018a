#include "core/analysis.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <emmintrin.h>
#include <ctime>
#include <initializer_list>
#include <limits>

#include "core/aperture_spectrum.h"
#include "core/depth_raster.h"
#include "core/material.h"
#include "core/occlusion.h"
#include "core/sampling.h"
#include "core/simd.h"
#include "core/texture_bandwidth.h"
#include "core/threads.h"

namespace fdof {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

constexpr float kPi = 3.14159265358979f;
// Angular bandwidth of a Lambertian reflector: the clamped cosine's spectrum lies within about one
// cycle per radian (Ramamoorthi and Hanrahan 2001: three spherical-harmonic bands).
constexpr float kDiffuseAngularBandwidth = 1.0f;  // cycles per radian
// Relative energy of the slow variation of diffuse shading over a surface.
constexpr float kShadingContrast2 = 0.01f;
constexpr int kMaxLightPoints = 4;
constexpr int kMaxSpectrumSamples = 1024;
constexpr int kBins = 64;  // of the 98th-percentile search: 16 octaves below b_max
// Cosine between shading normals below which two cells on one surface meet at a crease (18 deg).
constexpr float kCreaseCos = 0.95f;
// The neighbours a cell's crease bits refer to.
constexpr uint8_t kCreaseRight = 1, kCreaseDown = 2, kCreaseDiagonal = 4, kCreaseAntiDiagonal = 8;

// A light as seen by the illumination stage: a point (or a direction) and its size.
struct LightPoint {
  bool directional = false;
  glm::vec3 position{0.0f};   // or the direction toward the light for directional lights
  glm::vec3 radiant{0.0f};    // intensity (W/sr) for points, irradiance for directional, L*area for areas
  float size = 0.0f;          // metres across (0 = point)
  bool area = false;
  glm::vec3 normal{0.0f};     // area lights: emitting side
  int mesh = -1;              // area lights: the emitting mesh (it does not light itself)
  // Spot cone and range window, as the renderer's lights apply them (KHR_lights_punctual).
  bool spot = false;
  glm::vec3 spot_direction{0.0f};  // the direction the light travels
  float cos_inner = 1.0f, cos_outer = -1.0f;
  float range = 0.0f;              // metres, 0 = infinite
  float falloff(glm::vec3 to_surface, float distance) const {
    float f = 1.0f;
    if (spot) {
      const float t = std::clamp((glm::dot(spot_direction, to_surface) - cos_outer) / std::max(cos_inner - cos_outer, 1e-4f), 0.0f, 1.0f);
      f = t * t;
    }
    if (range > 0.0f) {
      const float r = distance / range;
      const float wr = std::clamp(1.0f - r * r * r * r, 0.0f, 1.0f);
      f *= wr * wr;
    }
    return f;
  }
};

std::vector<LightPoint> collect_light_points(const Scene& scene, const LightSet& lights) {
  std::vector<std::pair<float, LightPoint>> all;
  for (const PunctualLight& l : scene.lights) {
    LightPoint p;
    p.directional = l.type == LightType::directional;
    p.position = p.directional ? -l.direction : l.position;
    p.radiant = l.color * l.intensity;
    if (!p.directional) {
      p.spot = l.type == LightType::spot;
      p.spot_direction = l.direction;
      p.cos_inner = std::cos(l.inner_cone_angle);
      p.cos_outer = std::cos(l.outer_cone_angle);
      p.range = l.range;
    }
    all.push_back({luminance(p.radiant) * (p.directional ? 100.0f : 1.0f), p});
  }
  // Emissive meshes as one light each, at their area-weighted centroid.
  std::vector<glm::vec3> centroid(scene.meshes.size(), glm::vec3(0.0f)), normal(scene.meshes.size(), glm::vec3(0.0f));
  std::vector<float> area(scene.meshes.size(), 0.0f);
  std::vector<Bounds> extent(scene.meshes.size());
  for (const EmissiveTriangle& t : lights.triangles) {
    const glm::vec3 c = t.p0 + (t.e1 + t.e2) / 3.0f;
    centroid[t.mesh] += c * t.area;
    normal[t.mesh] += t.front * t.area;
    area[t.mesh] += t.area;
    extent[t.mesh].extend(t.p0);
    extent[t.mesh].extend(t.p0 + t.e1);
    extent[t.mesh].extend(t.p0 + t.e2);
  }
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    if (area[m] <= 0.0f) continue;
    const Material& mat = scene.materials[scene.meshes[m].material];
    LightPoint p;
    p.area = true;
    p.mesh = int(m);
    p.position = centroid[m] / area[m];
    p.normal = glm::length(normal[m]) > 0.0f ? glm::normalize(normal[m]) : glm::vec3(0, 0, 1);
    p.radiant = mat.emissive_factor * mat.emissive_strength * area[m];
    p.size = glm::length(extent[m].max - extent[m].min);
    all.push_back({luminance(p.radiant), p});
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<LightPoint> out;
  for (size_t i = 0; i < all.size() && int(i) < kMaxLightPoints; ++i) out.push_back(all[i].second);
  return out;
}

// What the analysis knows about the surface seen through one grid cell.
struct CellPoint {
  bool hit = false;
  float depth = 0.0f;        // view depth, metres
  float cos_view = 1.0f;     // |cos| between the shading normal and the view ray
  float curvature = 0.0f;    // 1/m, from the variation of the vertex normals
  float texture_bandwidth = 0.0f;  // cycles per metre on the surface
  float texture_contrast = 0.0f;   // std / mean
  // Variance of the texture over the blur's footprint on the surface, over its local mean
  // squared: what the lens sees of the texture (0 without a lens).
  float texture_lens_variance = 0.0f;
  // The texture's local spectrum by octave: relative detail energy (over the mean luminance
  // squared) and the octave's top frequency in cycles per metre; octave l spans [hi/2, hi].
  static constexpr int kOctaves = 10;
  float octave_energy[kOctaves] = {};
  float octave_top[kOctaves] = {};
  float specular_share = 0.0f;     // of the reflectance
  float alpha = 1.0f;              // GGX alpha
  float radiance = 0.0f;           // luminance of a direct-light estimate
  float light_contrib[kMaxLightPoints] = {};  // luminance each light point adds, unshadowed
  uint8_t visible = 0;             // bit j: light point j visible
  uint8_t facing = 0;              // bit j: light point j lights the surface's side, unshadowed (a shadow ray was wanted)
  float shadow_distance[kMaxLightPoints] = {};  // distance from the surface to what blocks light j
  glm::vec3 normal{0.0f};          // shading normal, facing the viewer
  float light_distance[kMaxLightPoints] = {};   // distance from the surface to light j
};

// What the splat needs to read, per pixel, the texture a cell's surface carries: the pixel's
// ray meets the cell's triangle plane at a point whose uv the plane's affine uv map gives.
struct CellTexel {
  int texture = -1;             // the texture whose variance over the blur is largest at the cell
  float texels_per_metre = 0.0f;
  float rel = 0.0f;             // L^2 / (L^2 + 0.01) at the cell: the relMSE normalisation
  float inv_cos = 1.0f;
  glm::vec3 p{0.0f}, n{0.0f};   // the plane: a point (the cell's hit) and its normal
  float plane_offset = 0.0f;    // dot(p - camera origin, n): a view ray dir meets it at t = offset / dot(dir, n)
  bool textured_around = true;  // some variance within a cell of p, the blur included
  bool one_lens_texture = false;  // the only texture the lens sees here (else `texture` may change with the blur)
  glm::vec2 uv{0.0f};           // at p
  glm::vec3 grad_u{0.0f}, grad_v{0.0f};  // du = dot(grad_u, P - p) on the plane
};

// Detail energy of each pyramid level at the texel of that level containing uv (repeat wrap).
void add_texture_octaves(const TextureBandwidth& tb, glm::vec2 uv, float texels_per_metre, float* energy, float* top) {
  const float mean = std::max(tb.mean_luminance, 1e-4f);
  const float u = uv.x - std::floor(uv.x), v = uv.y - std::floor(uv.y);
  const int levels = std::min<int>(CellPoint::kOctaves, int(tb.detail_energy.size()));
  for (int l = 0; l < levels; ++l) {
    const int lw = tb.level_width[size_t(l)], lh = tb.level_height[size_t(l)];
    if (lw <= 0 || lh <= 0 || tb.detail_energy[size_t(l)].empty()) continue;
    const int x = std::min(int(u * float(lw)), lw - 1), y = std::min(int(v * float(lh)), lh - 1);
    const float e = detail_energy_at(tb, l, x, y) / (mean * mean);
    if (!(e > 0.0f) || !std::isfinite(e)) continue;
    // Octave l holds frequencies up to 0.5 / 2^l cycles per texel.
    energy[l] = std::max(energy[l], e);
    top[l] = std::max(top[l], 0.5f / float(1 << l) * texels_per_metre);
  }
}

// What texture_variance_over reads for a blur: the window (the square of the disk's area, at
// least two texels) and the factor on its variance, (blur / 2)^2 below two texels, where an
// interpolated texture varies about linearly across the blur.
struct TextureBlur {
  float window_texels, scale;
};
inline TextureBlur texture_blur(float blur_texels) {
  const float side = 0.886f * blur_texels;  // sqrt(pi) / 2
  const float small = std::min(side * 0.5f, 1.0f);
  return {std::max(side, 2.0f), small * small};
}

// Relative variance of a texture over a disk `blur_texels` across around uv. 0 in focus.
float texture_variance_over(const TextureBandwidth& tb, glm::vec2 uv, float blur_texels) {
  if (!(blur_texels > 0.0f)) return 0.0f;
  const TextureBlur blur = texture_blur(blur_texels);
  const float v = local_texture_variance(tb, uv, blur.window_texels) * blur.scale;
  return std::isfinite(v) ? v : 0.0f;
}

// A pixel's lens-texture code (AnalysisCacheData::lens_texture_codes), for the pose: in the top
// two bits which of the four cells around the pixel its ray lies on the plane of, in the other
// 14 the texture's variance over the two-texel window there (a float's exponent and top six
// mantissa bits, rounded: within 0.8%; a call that computes the value rounds it the same way,
// so that a call with the pose kept gives a fresh call's maps bit for bit).
constexpr uint16_t kCodeUnfilled = 0xffff, kCodeNoPlane = 0xfffe;
constexpr uint16_t kValueUnread = 0x3fff;  // the cell known, the value not (pick 3: unfilled)
inline uint16_t two_texel_value_bits(float v) {  // v finite, >= 0
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  return uint16_t(std::min<uint32_t>((bits + (1u << 16)) >> 17, 0x3fbf));  // below exponent 255
}
inline float two_texel_value(uint16_t code) {
  const uint32_t bits = uint32_t(code & 0x3fffu) << 17;
  float v;
  std::memcpy(&v, &bits, 4);
  return v;
}

// Texels per metre on a triangle along the direction where the texture is most compressed: the
// largest singular value of the map from the surface (metres) to the texture (texels). Before,
// sqrt(uv area * texels / world area), the geometric mean of the two singular values: a texture
// stretched 768:1 (16384 x 16 texels on a 4:3 plane) was seen 28 times too coarse along its
// fine axis (its single texels and a 400-texel band went unseen: 16 rays on a 32x24 image), and
// a strip mapping (collinear uvs, zero uv area) was seen as untextured. Equal for a conformal
// mapping.
float texels_per_metre(const Mesh& mesh, glm::uvec3 tri, const Texture& tex) {
  if (mesh.uvs.empty()) return 0.0f;
  const glm::dvec3 e1 = glm::dvec3(mesh.positions[tri.y] - mesh.positions[tri.x]);
  const glm::dvec3 e2 = glm::dvec3(mesh.positions[tri.z] - mesh.positions[tri.x]);
  const double len1 = glm::length(e1);
  const glm::dvec3 n = glm::cross(e1, e2);
  const double twice_area = glm::length(n);
  if (!(len1 > 0.0) || !(twice_area > 0.0) || !std::isfinite(twice_area)) return 0.0f;
  // The triangle in a frame of its plane: e1 = (len1, 0), e2 = (x2, y2) with y2 = 2 area / len1.
  const double x2 = glm::dot(e2, e1) / len1, y2 = twice_area / len1;
  const glm::dvec2 size(double(tex.width), double(tex.height));
  const glm::dvec2 t1 = glm::dvec2(mesh.uvs[tri.y] - mesh.uvs[tri.x]) * size;
  const glm::dvec2 t2 = glm::dvec2(mesh.uvs[tri.z] - mesh.uvs[tri.x]) * size;
  // J = [t1 t2] [e1 e2]^-1 in that frame: texels per metre along the plane's two axes.
  const glm::dvec2 jx = t1 / len1, jy = (t2 - x2 * jx) / y2;
  const double s = glm::dot(jx, jx) + glm::dot(jy, jy), det = jx.x * jy.y - jy.x * jx.y;
  const double v = std::sqrt(0.5 * (s + std::sqrt(std::max(0.0, s * s - 4.0 * det * det))));
  return std::isfinite(v) && v < 1e30 ? float(v) : 0.0f;
}

float mesh_curvature(const Mesh& mesh, glm::uvec3 tri) {
  const unsigned idx[3] = {tri.x, tri.y, tri.z};
  float k = 0.0f;
  for (int e = 0; e < 3; ++e) {
    const unsigned a = idx[e], b = idx[(e + 1) % 3];
    const float dp = glm::length(mesh.positions[a] - mesh.positions[b]);
    if (dp > 0.0f) k = std::max(k, glm::length(mesh.normals[a] - mesh.normals[b]) / dp);
  }
  return std::isfinite(k) ? k : 0.0f;
}

// A small inline generator (PCG32's output on a 64-bit LCG): the spectra loop draws about a
// hundred numbers per cell, and an out-of-line call per number cost more than the arithmetic.
// v^(2/3) for v >= 0 (the lens sample count's sigma^(4/3) of a variance), per pixel and without a
// division: v times v^(-1/3), the inverse cube root from a bit-level first guess and two
// Newton steps (relative error below 1e-5 over 1e-30 to 1e30).
inline float pow_two_thirds(float v) {
  if (!(v > 0.0f)) return 0.0f;
  if (!(v < 1e30f)) return std::pow(v, 2.0f / 3.0f);
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  bits = 0x54a2fa8cu - bits / 3u;
  float r;
  std::memcpy(&r, &bits, 4);
  for (int i = 0; i < 2; ++i) r = r * (4.0f - v * r * r * r) * (1.0f / 3.0f);
  return v * r;
}

// A row's lens sample counts, n_l = k (sigma^2)^(2/3) clamped to [1, n_l_max], four at a time
// (pow_two_thirds' operations lane by lane, so the same bits): per pixel, its chain of eight
// dependent multiplications held up the splat's loop. Variances are finite and >= 0.
void lens_sample_counts(const float* variance, float* counts, int n, float k, float n_l_max) {
  const __m128 zero = _mm_setzero_ps(), big = _mm_set1_ps(1e30f), four = _mm_set1_ps(4.0f),
               third = _mm_set1_ps(1.0f / 3.0f), vk = _mm_set1_ps(k), lo = _mm_set1_ps(1.0f), hi = _mm_set1_ps(n_l_max);
  const __m128i magic = _mm_set1_epi32(0x54a2fa8c), inverse3 = _mm_set1_epi32(int(0xaaaaaaabu));
  int x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m128 v = _mm_loadu_ps(variance + x);
    if (_mm_movemask_ps(_mm_cmpge_ps(v, big))) {  // pow_two_thirds' std::pow range: one by one
      for (int i = x; i < x + 4; ++i) counts[i] = std::clamp(k * pow_two_thirds(variance[i]), 1.0f, n_l_max);
      continue;
    }
    // bits / 3 as (bits * 0xaaaaaaab) >> 33, in the 64-bit products of the even and the odd lanes.
    const __m128i bits = _mm_castps_si128(v);
    const __m128i even = _mm_srli_epi64(_mm_mul_epu32(bits, inverse3), 33);
    const __m128i odd = _mm_slli_epi64(_mm_srli_epi64(_mm_mul_epu32(_mm_srli_epi64(bits, 32), inverse3), 33), 32);
    __m128 r = _mm_castsi128_ps(_mm_sub_epi32(magic, _mm_or_si128(even, odd)));
    for (int i = 0; i < 2; ++i)
      r = _mm_mul_ps(_mm_mul_ps(r, _mm_sub_ps(four, _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(v, r), r), r))), third);
    const __m128 p = _mm_and_ps(_mm_cmpgt_ps(v, zero), _mm_mul_ps(v, r));  // 0 for v = 0
    _mm_storeu_ps(counts + x, _mm_min_ps(_mm_max_ps(_mm_mul_ps(vk, p), lo), hi));
  }
  for (; x < n; ++x) counts[x] = std::clamp(k * pow_two_thirds(variance[x]), 1.0f, n_l_max);
}

struct Sampler {
  uint64_t state;
  explicit Sampler(uint64_t seed) : state(seed * 6364136223846793005ULL + 1442695040888963407ULL) {}
  float uniform() {
    const uint64_t old = state;
    state = old * 6364136223846793005ULL + 1442695040888963407ULL;
    const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = uint32_t(old >> 59u);
    const uint32_t r = (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    return float(r >> 8) * (1.0f / 16777216.0f);
  }
  float symmetric(float bound) { return (2.0f * uniform() - 1.0f) * bound; }
  // |nu| log-uniform in [1e-3 hi, hi] with a random sign: the 1/|nu| spectrum of an edge.
  float edge(float hi) {
    const float m = hi * std::exp2(-9.9657843f * uniform());  // 2^-9.97 = 1e-3
    return negated_if(m, uniform() < 0.5f);
  }
  // The sign by a bit flip: a coin-flip branch mispredicts on every other sample.
  static float negated_if(float v, bool negate) {
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    bits ^= uint32_t(negate) << 31;
    std::memcpy(&v, &bits, 4);
    return v;
  }
};

// log2 of a positive finite float from its exponent and a quartic in the mantissa (error below
// 3e-4): the tables below index with it, several times per cell.
inline float fast_log2(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  const float e = float(int((bits >> 23) & 0xffu) - 127);
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, 4);  // in [1, 2)
  return e + (-2.4968461f + (4.0285482f + (-2.0812144f + (0.62887372f - 0.079158177f * m) * m) * m) * m);
}

// (sin x / x)^2 for x >= 0, the pixel box's power transfer, within 4e-7 of it (and 1e-4 of
// itself where it exceeds 1e-6; swept over every 4e-6th step of x from 1e-3 to 1e6): sin^2 has
// period pi, so x is reduced to r in [-pi/2, pi/2] (pi in two parts) and sin r is its Taylor
// series to r^11 (error 6e-8). libm's sinf, called for every spectrum sample, was a tenth of
// the spectra stage.
inline float box_power(float x) {
  if (!(x > 1e-3f)) return 1.0f;
  if (!(x < 1e6f)) return 0.0f;  // below 1e-12: nothing any percentile or sum sees
  const float k = std::nearbyint(x * 0.318309886f);
  const float r = (x - k * 3.14159274f) + k * 8.74227766e-8f;  // pi = 3.14159274 - 8.74e-8
  const float r2 = r * r;
  const float s = r * (1.0f + r2 * (-1.66666667e-1f + r2 * (8.33333333e-3f + r2 * (-1.98412698e-4f + r2 * (2.75573192e-6f - r2 * 2.50521084e-8f)))));
  return (s * s) / (x * x);
}

// |a_hat|^2 tabulated over x = pi A |u| (and, for a polygon, over the direction): the spectra loop
// calls it for every sample, in single precision.
class ApertureTable {
 public:
  explicit ApertureTable(const ApertureSpectrum& a) {
    if (!(a.diameter > 0.0)) return;
    angles_ = a.blades ? 32 : 1;
    table_.resize(size_t(angles_) * kSteps + 1);
    for (int j = 0; j < angles_; ++j)
      for (int i = 0; i < kSteps; ++i) {
        const double x = kMaxX * double(i) / double(kSteps - 1);
        table_[size_t(j) * kSteps + i] = float(aperture_power(a, x / (M_PI * a.diameter), M_PI * (j + 0.5) / angles_));
      }
    x_per_u_ = float(M_PI * a.diameter);
    steps_per_u_ = float(M_PI * a.diameter * double(kSteps - 1) / kMaxX);
  }
  bool polygon() const { return angles_ > 1; }
  // u: cycles per metre; angle01: the direction as a fraction of a half turn (the power is even in u).
  float power(float u, float angle01) const {
    if (table_.empty()) return 1.0f;
    const float f = std::abs(u) * steps_per_u_;
    if (!(f < float(kSteps - 1))) {
      // Far tail: the jinc^2 envelope 32 / (pi x^3).
      const float x = std::abs(u) * x_per_u_;
      return x < 3e12f ? float(32.0 / M_PI) / (x * x * x) : 0.0f;
    }
    const int i = int(f);
    const int j = angles_ > 1 ? std::min(int(angle01 * float(angles_)), angles_ - 1) : 0;
    const float* row = &table_[size_t(j) * kSteps];
    const float t = f - float(i);
    return row[i] + (row[i + 1] - row[i]) * t;
  }

 private:
  static constexpr int kSteps = 2048;
  static constexpr double kMaxX = 64.0;
  int angles_ = 0;
  float x_per_u_ = 0.0f, steps_per_u_ = 0.0f;
  std::vector<float> table_;
};

}  // namespace

// The share of an edge's variance the aperture removes, in closed form over a tabulated
// integral: a step's power falls as 1/nu^2, so over [lo, hi] (x = pi A |u| units) the mean of
// 1 - |a_hat|^2 is (H(lo) - H(hi)) / (1/lo - 1/hi), H(t) the integral of (1 - |a_hat(s)|^2) / s^2
// from t to infinity (averaged over the blade directions for a polygon).
class EdgeTable {
 public:
  EdgeTable(const ApertureTable& table, float diameter) {
    if (!(diameter > 0.0f)) return;
    x_per_u_ = float(M_PI) * diameter;
    // H on a log grid, integrated from the top down (the tail past kTop is 1 / t).
    h_.resize(kSize);
    double acc = 1.0 / double(kTop);
    auto integrand = [&](double x) {
      double p = 0.0;
      for (int j = 0; j < 8; ++j) p += table.power(float(x / x_per_u_), (j + 0.5f) / 8.0f);
      return (1.0 - p / 8.0) / (x * x);
    };
    h_[kSize - 1] = float(acc);
    for (int i = kSize - 2; i >= 0; --i) {
      const double x0 = at(i), x1 = at(i + 1);
      // Simpson over the log-spaced step.
      acc += (x1 - x0) / 6.0 * (integrand(x0) + 4.0 * integrand(0.5 * (x0 + x1)) + integrand(x1));
      h_[size_t(i)] = float(acc);
    }
    h0_ = float(acc);
  }
  // lo, hi: the edge's band in cycles per metre; u_per_nu: aperture cycles per metre per cycle.
  float removed(float lo, float hi, float u_per_nu) const {
    if (h_.empty() || !(hi > lo) || !(lo > 0.0f)) return 0.0f;
    const float s = std::abs(u_per_nu) * x_per_u_;
    // A blur that overflowed upstream (NaN from inf * 0) is taken as total; before, the
    // arithmetic below gave 0 / 0.
    if (std::isnan(s)) return 1.0f;
    const float t_lo = s * lo, t_hi = s * hi;
    if (!(t_lo > 0.0f)) return 0.0f;
    // Past the grid H(t) = 1 / t: the aperture removes the whole band (t_lo = inf too).
    if (!(t_lo < float(kTop))) return 1.0f;
    const bool bounded = t_hi < 3e38f;  // else H(t_hi) = 1 / t_hi = 0
    const float r = (h(t_lo) - (bounded ? h(t_hi) : 0.0f)) / (1.0f / t_lo - (bounded ? 1.0f / t_hi : 0.0f));
    return std::clamp(r, 0.0f, 1.0f);
  }

 private:
  static constexpr int kSize = 512;
  static constexpr double kBottom = 1e-4, kTop = 1e5;
  static double at(int i) { return kBottom * std::pow(kTop / kBottom, double(i) / double(kSize - 1)); }
  float h(float t) const {
    if (t >= float(kTop)) return 1.0f / t;
    // Below the grid 1 - |a_hat|^2 ~ t^2 / 8, so H is flat there to first order.
    if (t <= float(kBottom)) return h0_;
    const float f = std::max(0.0f, fast_log2(t / float(kBottom)) * float((kSize - 1) / std::log2(kTop / kBottom)));
    const int i = std::min(int(f), kSize - 2);
    const float w = f - float(i);
    return h_[size_t(i)] + (h_[size_t(i) + 1] - h_[size_t(i)]) * w;
  }
  float x_per_u_ = 0.0f, h0_ = 0.0f;
  std::vector<float> h_;
};

// The share of a band's energy the aperture removes when its frequencies are spread uniformly:
// over |x| in [lo, hi] (x = pi A |u|) the mean of 1 - |a_hat|^2 is (C(hi) - C(lo)) / (hi - lo),
// C(t) the integral of 1 - |a_hat(s)|^2 from 0 to t (averaged over the blade directions).
class UniformTable {
 public:
  UniformTable(const ApertureTable& table, float diameter) {
    if (!(diameter > 0.0f)) return;
    x_per_u_ = float(M_PI) * diameter;
    auto integrand = [&](double x) {
      double p = 0.0;
      for (int j = 0; j < 8; ++j) p += table.power(float(x / x_per_u_), (j + 0.5f) / 8.0f);
      return 1.0 - p / 8.0;
    };
    c_.resize(kSize);
    // Below the grid 1 - |a_hat|^2 ~ x^2 / 4: C = t^3 / 12.
    double acc = kBottom * kBottom * kBottom / 12.0;
    c_[0] = float(acc);
    for (int i = 1; i < kSize; ++i) {
      const double x0 = at(i - 1), x1 = at(i);
      acc += (x1 - x0) / 6.0 * (integrand(x0) + 4.0 * integrand(0.5 * (x0 + x1)) + integrand(x1));
      c_[size_t(i)] = float(acc);
    }
  }
  // The band |u| in [lo, hi], cycles per metre across the aperture.
  float removed(float lo, float hi) const {
    if (c_.empty()) return 0.0f;
    const float t_lo = capped(lo), t_hi = capped(hi);
    if (!(t_hi > t_lo)) {
      // A single frequency.
      const float t = std::max(t_lo, t_hi);
      const float d = std::max(t * 1e-3f, 1e-6f);
      return std::clamp((c(t + d) - c(std::max(t - d, 0.0f))) / (t + d - std::max(t - d, 0.0f)), 0.0f, 1.0f);
    }
    return std::clamp((c(t_hi) - c(t_lo)) / (t_hi - t_lo), 0.0f, 1.0f);
  }

 private:
  static constexpr int kSize = 512;
  static constexpr double kBottom = 1e-3, kTop = 1e4;
  static double at(int i) { return kBottom * std::pow(kTop / kBottom, double(i) / double(kSize - 1)); }
  // Capped, NaN (inf * 0 upstream) taken as the cap: past the grid the aperture removes all,
  // and c() and the differences in removed() stay finite (before, an infinite band gave inf / inf).
  float capped(float v) const { return std::isnan(v) ? 1e30f : std::min(std::abs(v) * x_per_u_, 1e30f); }
  float c(float t) const {
    if (t <= float(kBottom)) return t * t * t / 12.0f;
    if (t >= float(kTop)) return c_.back() + (t - float(kTop));  // past the grid the aperture removes all
    const float f = std::max(0.0f, fast_log2(t / float(kBottom)) * float((kSize - 1) / std::log2(kTop / kBottom)));
    const int i = std::min(int(f), kSize - 2);
    const float w = f - float(i);
    return c_[size_t(i)] + (c_[size_t(i) + 1] - c_[size_t(i)]) * w;
  }
  float x_per_u_ = 0.0f;
  std::vector<float> c_;
};

namespace {

// Single-channel images filled with their values. Each map's fresh memory is faulted in and
// filled as it is made, about a millisecond per map at 1280x720: one after the other on the
// calling thread that was a serial stretch of the analysis, so they are made in parallel.
void make_images(tbb::task_arena& arena, std::initializer_list<std::pair<Image*, float>> images, int w, int h) {
  const std::vector<std::pair<Image*, float>> list(images);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), list.size(), [&](size_t i) { *list[i].first = Image(w, h, 1, list[i].second); });
  });
}

// A cell's analysis ray: the depth map's ray through the cell's centre pixel, and its hit.
struct CellRay {
  Hit hit;
  glm::vec3 direction{0.0f};
};

// A cell's shadow rays, set up by the shading and traced in two passes.
struct ShadowQuery {
  glm::vec3 origin{0.0f};
  glm::vec3 wi[kMaxLightPoints];
  float tmax[kMaxLightPoints] = {};
};

}  // namespace

struct AnalysisCacheData {
  const Scene* scene = nullptr;
  std::vector<TextureBandwidth> textures;  // built on the first call on a scene with textures
  // Per-cell scratch, kept so that a later call reuses the memory instead of faulting in fresh
  // pages (about 17 MB at 1280x720, grid 4). A cache serves one call at a time.
  std::vector<CellRay> cell_rays;
  std::vector<CellPoint> points;
  // What depends only on where the camera is and looks (the depth map, each cell's visible point,
  // its shading and shadows), kept for the next call with the same pose, image and grid: a drag
  // of the focus or the aperture then traces no ray.
  struct Pose {
    glm::vec3 origin{0.0f};
    glm::mat3 rotation{0.0f};
    int width = 0, height = 0, grid = 0;
    float tan_half_x = 0.0f, tan_half_y = 0.0f;
    bool operator==(const Pose&) const = default;
  };
  bool pose_valid = false;
  Pose pose;
  Image depth;
  // Per pixel, for the pose: which of the cells around it the pixel's ray lies on the textured
  // plane of, and the texture's variance over the smallest window (two texels), which every
  // blur under 2.26 texels reads (see lens_texture_code).
  std::vector<uint16_t> lens_texture_codes;
};

namespace {

// Whether the depth map is drawn by rasterize_depth rather than traced: drawing costs about a
// fixed time per triangle of the scene and traced rays a time per pixel, and drawing was the
// faster from about one triangle per pixel (`fdof_bench analysis`: the kitchen's 186,520
// triangles at 1280x720, 9.3 against 18.6 ms; at 640x480, 5.9 against 7.9 ms; at 320x240, 4.1
// against 2.8 ms). The two give the same depths to within rounding.
bool rasterize_depth_map(const Scene& scene, int width, int height) {
  size_t triangles = 0;
  for (const Mesh& mesh : scene.meshes) triangles += mesh.triangles.size();
  return triangles <= size_t(width) * size_t(height);
}

}  // namespace

std::vector<std::pair<std::string, const Image*>> analysis_layers(const AnalysisMaps& m) {
  return {{"Z", &m.depth},           {"coc.Y", &m.coc},           {"bandwidth.Y", &m.bandwidth}, {"density.Y", &m.density},
          {"lens_variance.Y", &m.lens_variance}, {"lens_spp.Y", &m.lens_spp}, {"occlusion.Y", &m.occlusion}};
}

AnalysisMaps analyze(const SceneContext& context, const Camera& camera, const AnalysisParams& params) {
  AnalysisCache cache;
  cache.keep_pose = false;  // no later call to serve
  return analyze(context, camera, params, cache);
}

AnalysisMaps analyze(const SceneContext& context, const Camera& camera, const AnalysisParams& params, AnalysisCache& cache) {
  const auto t_start = Clock::now();
  const Scene& scene = *context.scene;
  const int w = camera.width, h = camera.height;
  const int grid = std::clamp(params.grid, 1, 64);
  const int n_s = std::clamp(params.spectrum_samples, 4, kMaxSpectrumSamples);
  // The command line refuses what is out of range; callers that pass it anyway (the viewer, the
  // library's users) get the nearest valid value, and NaN its default, rather than NaN maps.
  const auto clamp_or = [](float v, float lo, float hi, float fallback) { return std::isnan(v) ? fallback : std::clamp(v, lo, hi); };
  const float n_s_max = clamp_or(params.max_image_spp, 1e-6f, 1e6f, AnalysisParams{}.max_image_spp);
  const float rho_min = clamp_or(params.min_image_spp, 1e-9f, n_s_max, std::min(AnalysisParams{}.min_image_spp, n_s_max));
  const float n_l_max = float(std::clamp(params.max_lens_spp, 1, 1 << 24));
  const float target = clamp_or(params.target_error, kMinTargetError, kMaxTargetError, AnalysisParams{}.target_error);
  const float k = std::pow(target, -4.0f / 3.0f);
  const bool lens = camera.aperture_radius > 0.0f;
  const float aperture = 2.0f * camera.aperture_radius;
  // Past these the analysis' answers no longer change (at 1e-15 m every circle of confusion is
  // 1e15 times the aperture in pixels, beyond any image; at 1e30 m, 1 / z_f is 0 against any
  // depth a scene holds), while 1 / z_f and z / z_f stay finite in float. Before, a focus of
  // 1.2e-38 m (or 0 or negative from a Camera filled in by hand) made the circles of confusion
  // infinite and the lens variance NaN.
  const float z_f = std::clamp(valid_focus_distance(camera.focus_distance), 1e-15f, 1e30f);
  const float ppr = pixels_per_radian(camera);
  // Image angular frequencies past what N_s samples per pixel can represent are not worth telling apart.
  const float b_max = ppr * std::sqrt(n_s_max) * 0.5f * 2.0f;  // cycles per radian, with a factor 2 of margin
  tbb::task_arena arena(arena_concurrency(params.threads));
  const int cx_n = (w + grid - 1) / grid, cy_n = (h + grid - 1) / grid;
  const size_t cells = size_t(cx_n) * size_t(cy_n);
  // The pixel whose view ray is a cell's analysis ray: the one at the cell's centre (clamped to
  // the image for the partial cells of the last row and column).
  auto rep_x = [&](int cx) { return std::min(cx * grid + grid / 2, w - 1); };
  auto rep_y = [&](int cy) { return std::min(cy * grid + grid / 2, h - 1); };

  AnalysisMaps maps;
  maps.width = w;
  maps.height = h;
  // Each stage's wall seconds, and the process CPU seconds it took (all threads, and anything
  // else the process ran meanwhile): on a shared machine the CPU time is the steadier figure.
  double cpu_mark = process_cpu_seconds();
  auto stage = [&](const char* name, Clock::time_point t0) {
    maps.stages.push_back({name, seconds_since(t0)});
    const double now = process_cpu_seconds();
    maps.stage_cpu_seconds.push_back({name, now - cpu_mark});
    cpu_mark = now;
  };

  // Stage: the full-resolution depth map, drawn by rasterization where the scene has no more
  // triangles than the image has pixels (rasterize_depth_map), else traced in coherent 4x4
  // packets (the rays of render_depth_map, the same depths up to rounding); the circles of
  // confusion; and each cell's analysis ray, the ray through the cell's centre pixel (traced
  // alone where the map is drawn, else taken from the map's rays).
  auto t0 = Clock::now();
  size_t raster_bytes = 0;  // the depth map's rasterizer's scratch, held during the stage
  if (cache.data == nullptr || cache.data->scene != &scene) {
    cache.data = std::make_shared<AnalysisCacheData>();
    cache.data->scene = &scene;
  }
  const AnalysisCacheData::Pose pose{camera.origin, camera.rotation, w, h, grid, camera.tan_half_x, camera.tan_half_y};
  // The same pose as the call before: its depth map, visible points and shadows hold.
  const bool posed = cache.data->pose_valid && cache.data->pose == pose;
  cache.data->pose_valid = false;  // until this call has filled them in
  if (!posed) cache.data->lens_texture_codes.clear();
  std::vector<CellRay>& cell_rays = cache.data->cell_rays;
  // coc = A ppr |1/z - 1/z_f|, in double and capped at 1e30 pixels: A ppr / z_f overflows a
  // float for a 1e15 m aperture at a 1e-15 m focus. Seen nothing: the blur of a point at infinity.
  const double a_ppr = lens ? double(aperture) * double(ppr) : 0.0, inv_zf = 1.0 / double(z_f);
  const float miss_coc = float(std::min(a_ppr * inv_zf, 1e30));
  const auto coc_of = [&](float z) {
    if (!(z < kMissDepth)) return miss_coc;
    return z > 0.0f ? float(std::min(a_ppr * std::abs(1.0 / double(z) - inv_zf), 1e30)) : 0.0f;
  };
  // The circles of confusion from a depth map already filled (kept with the pose, or drawn).
  const auto fill_coc = [&] {
    if (!lens) return;
    arena.execute([&] {
      tbb::parallel_for(0, h, [&](int y) {
        const float* z_row = &maps.depth.pixels[size_t(y) * w];
        float* coc_row = &maps.coc.pixels[size_t(y) * w];
        for (int x = 0; x < w; ++x) coc_row[x] = coc_of(z_row[x]);
      });
    });
  };
  // The film coordinates of each column and row, divided once rather than per pixel.
  std::vector<float> film_x, film_y;
  if (!posed) {
    film_x.resize(static_cast<size_t>(w));
    film_y.resize(static_cast<size_t>(h));
    for (int x = 0; x < w; ++x) film_x[size_t(x)] = (2.0f * (float(x) + 0.5f) / float(w) - 1.0f) * camera.tan_half_x;
    for (int y = 0; y < h; ++y) film_y[size_t(y)] = (1.0f - 2.0f * (float(y) + 0.5f) / float(h)) * camera.tan_half_y;
  }
  if (posed) {
    maps.depth = cache.data->depth;
    make_images(arena, {{&maps.coc, 0.0f}}, w, h);
    fill_coc();
  } else if (rasterize_depth_map(scene, w, h)) {
    // The depth map drawn triangle by triangle, and only the cells' analysis rays traced.
    make_images(arena, {{&maps.depth, kMissDepth}, {&maps.coc, 0.0f}}, w, h);
    cell_rays.assign(cells, CellRay{});
    // Its scratch (the triangles in camera space, their boxes and the bands' lists: 6.4 MB for
    // the kitchen) is freed once drawn: kept, with the pose kept too, it took the memory the
    // analysis holds past the 64 B per pixel asked (70.6 at 1280x720, grid 4).
    raster_bytes = rasterize_depth(scene, camera, w, h, maps.depth.pixels.data(), arena).scratch_bytes;
    maps.depth_drawn = true;
    fill_coc();
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, cells, 16), [&](const tbb::blocked_range<size_t>& r) {
        set_ftz_daz();
        RayPacket16 packet;
        Hit hits[16];
        for (size_t c0 = r.begin(); c0 < r.end(); c0 += 16) {
          const int n = int(std::min<size_t>(16, r.end() - c0));
          for (int i = 0; i < n; ++i) {
            const int cx = int((c0 + size_t(i)) % size_t(cx_n)), cy = int((c0 + size_t(i)) / size_t(cx_n));
            packet.origin[i] = camera.origin;
            packet.direction[i] = camera.rotation * glm::vec3(film_x[size_t(rep_x(cx))], film_y[size_t(rep_y(cy))], -1.0f);
            packet.tmin[i] = 0.0f;
          }
          packet.active = n;
          context.tracer->intersect16(packet, hits);
          for (int i = 0; i < n; ++i) cell_rays[c0 + size_t(i)] = {hits[i], glm::normalize(packet.direction[i])};
        }
      });
    });
    maps.depth_rays = uint64_t(cells);
    maps.analysis_rays += maps.depth_rays;
  } else {
    make_images(arena, {{&maps.depth, kMissDepth}, {&maps.coc, 0.0f}}, w, h);
    cell_rays.assign(cells, CellRay{});
    {
      const int bands = (h + 3) / 4;
      // Per column and row: the cell whose centre pixel it holds, or -1.
      std::vector<int> rep_col(size_t(w), -1), rep_row(size_t(h), -1);
      for (int cx = 0; cx < cx_n; ++cx) rep_col[size_t(rep_x(cx))] = cx;
      for (int cy = 0; cy < cy_n; ++cy) rep_row[size_t(rep_y(cy))] = cy;
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& r) {
          set_ftz_daz();
          RayPacket16 packet;
          Hit hits[16];
          int px[16], py[16];
          for (int band = r.begin(); band != r.end(); ++band) {
            const int y0 = band * 4, y1 = std::min(h, y0 + 4);
            for (int bx = 0; bx < w; bx += 4) {
              int n = 0;
              for (int y = y0; y < y1; ++y)
                for (int x = bx; x < std::min(bx + 4, w); ++x) {
                  const float fx = film_x[size_t(x)], fy = film_y[size_t(y)];
                  // Not normalised: the camera-space z of the direction is -1, so the hit's
                  // distance t is its view depth (the tracer does not need unit directions).
                  packet.origin[n] = camera.origin;
                  packet.direction[n] = camera.rotation * glm::vec3(fx, fy, -1.0f);
                  packet.tmin[n] = 0.0f;
                  px[n] = x;
                  py[n] = y;
                  ++n;
                }
              packet.active = n;
              context.tracer->intersect16(packet, hits);
              for (int i = 0; i < n; ++i) {
                const size_t p = size_t(py[i]) * size_t(w) + size_t(px[i]);
                float z = kMissDepth;
                if (hits[i].valid()) z = std::isfinite(hits[i].t) ? std::max(hits[i].t, 0.0f) : kMissDepth;
                maps.depth.pixels[p] = z;
                if (lens) maps.coc.pixels[p] = coc_of(z);
                if (rep_col[size_t(px[i])] >= 0 && rep_row[size_t(py[i])] >= 0) {
                  CellRay& cr = cell_rays[size_t(rep_row[size_t(py[i])]) * cx_n + size_t(rep_col[size_t(px[i])])];
                  cr.hit = hits[i];
                  cr.direction = glm::normalize(packet.direction[i]);
                }
              }
            }
          }
        });
      });
    }
    maps.depth_rays = uint64_t(w) * uint64_t(h);
    maps.analysis_rays += maps.depth_rays;
  }
  stage(posed ? "coc" : "depth", t0);

  // Stage: occluders from the depth map's discontinuities (skipped where none). With a pinhole
  // no ray is partly blocked, but the discontinuities still are silhouettes: edges that raise
  // the image bandwidth of their own cell (their circle of confusion is 0).
  t0 = Clock::now();
  OcclusionGrid occ = find_occluders(maps.depth, camera, grid, params.threads);
  stage(lens ? "occlusion" : "edges", t0);

  // Stage: texture pyramids (only scenes with textures; cached across calls).
  if (!scene.textures.empty() && cache.data->textures.empty()) {
    t0 = Clock::now();
    cache.data->textures.resize(scene.textures.size());
    // Only the textures the analysis reads (base colour, metallic-roughness, normal, emission):
    // an occlusion map, say, changes no radiance the lens sees. The others stay empty.
    std::vector<size_t> read;
    {
      std::vector<bool> wanted(scene.textures.size(), false);
      for (const Material& m : scene.materials)
        for (int t : {m.base_color_texture, m.metallic_roughness_texture, m.normal_texture, m.emissive_texture})
          if (t >= 0 && size_t(t) < wanted.size()) wanted[size_t(t)] = true;
      for (size_t i = 0; i < wanted.size(); ++i)
        if (wanted[i]) read.push_back(i);
    }
    arena.execute([&] {
      tbb::parallel_for(size_t(0), read.size(),
                        [&](size_t i) { cache.data->textures[read[i]] = make_texture_bandwidth(scene.textures[read[i]]); });
    });
    stage("texture", t0);
  }

  // Stage: the visible point of each cell: material, curvature, texture, direct light and shadows.
  t0 = Clock::now();
  const std::vector<LightPoint> light_points = collect_light_points(scene, context.lights);
  const int n_lights = int(light_points.size());
  std::vector<CellPoint>& points = cache.data->points;
  if (!posed) points.assign(cells, CellPoint{});
  const RayTracer& tracer = *context.tracer;
  // The shadow rays go in two passes: first the cells on even rows and columns, then the others,
  // which trace a light only where the even cells around them (same surface) disagree on its
  // visibility, and otherwise take their visibility. Shadow edges are curves, so the second pass
  // traces few rays; a shadow narrower than two cells can be missed (one cell could miss it too).
  // Not kept between calls: once the shadows are traced, nothing reads them.
  std::vector<ShadowQuery> queries(posed ? 0 : cells);
  // With a lens and textures, each cell's plane and uv map, for the per-pixel texture variance.
  std::vector<CellTexel> cell_texels(lens && !scene.textures.empty() ? cells : 0);
  if (!posed || !cell_texels.empty()) arena.execute([&] {
    tbb::parallel_for(0, cy_n, [&](int cy) {
      set_ftz_daz();
      // Neighbouring cells mostly see the same triangle: its curvature, texel densities
      // (double-precision geometry) and, for the per-pixel texture read, its plane's unit normal
      // and affine uv map are kept from the cell before.
      struct TriangleFacts {
        uint32_t mesh = kNoHit, triangle = 0;
        float curvature = 0.0f;
        float texels_per_metre[4] = {};
        bool uv_map = false;  // the triangle has uvs and a non-degenerate plane
        glm::vec3 normal{0.0f}, grad_u{0.0f}, grad_v{0.0f};  // du = dot(grad_u, P - P0) on the plane
      } facts;
      for (int cx = 0; cx < cx_n; ++cx) {
        const size_t c = size_t(cy) * cx_n + cx;
        CellPoint& cp = points[c];
        const Hit& hit = cell_rays[c].hit;
        if (!hit.valid()) {
          cp.radiance = luminance(scene.environment);
          continue;
        }
        const Mesh& mesh = scene.meshes[hit.mesh];
        const glm::uvec3 tri = mesh.triangles[hit.triangle];
        const Material& mat = scene.materials[mesh.material];
        const int textures[4] = {mat.base_color_texture, mat.metallic_roughness_texture, mat.normal_texture, mat.emissive_texture};
        if (hit.mesh != facts.mesh || hit.triangle != facts.triangle) {
          facts.mesh = hit.mesh;
          facts.triangle = hit.triangle;
          facts.curvature = mesh_curvature(mesh, tri);
          for (int i = 0; i < 4; ++i)
            facts.texels_per_metre[i] = textures[i] >= 0 ? texels_per_metre(mesh, tri, scene.textures[size_t(textures[i])]) : 0.0f;
          facts.uv_map = false;
          if (!cell_texels.empty() && !mesh.uvs.empty()) {
            // The dual basis of the edges turns uv differences into gradients.
            const glm::vec3 e1 = mesh.positions[tri.y] - mesh.positions[tri.x], e2 = mesh.positions[tri.z] - mesh.positions[tri.x];
            const glm::vec3 nn = glm::cross(e1, e2);
            const float n2 = glm::dot(nn, nn);
            if (n2 > 0.0f && std::isfinite(n2)) {
              const glm::vec3 b1 = glm::cross(e2, nn) / n2, b2 = glm::cross(nn, e1) / n2;
              const glm::vec2 d1 = mesh.uvs[tri.y] - mesh.uvs[tri.x], d2 = mesh.uvs[tri.z] - mesh.uvs[tri.x];
              facts.uv_map = true;
              facts.normal = nn / std::sqrt(n2);
              facts.grad_u = d1.x * b1 + d2.x * b2;
              facts.grad_v = d1.y * b1 + d2.y * b2;
            }
          }
        }
        const float b0 = 1.0f - hit.b1 - hit.b2;
        const glm::vec3 p = b0 * mesh.positions[tri.x] + hit.b1 * mesh.positions[tri.y] + hit.b2 * mesh.positions[tri.z];
        glm::vec3 ng = glm::cross(mesh.positions[tri.y] - mesh.positions[tri.x], mesh.positions[tri.z] - mesh.positions[tri.x]);
        const glm::vec3 dir = cell_rays[c].direction;
        ng = glm::length(ng) > 0.0f ? glm::normalize(ng) : -dir;
        if (glm::dot(ng, dir) > 0.0f) ng = -ng;
        glm::vec3 ns = b0 * mesh.normals[tri.x] + hit.b1 * mesh.normals[tri.y] + hit.b2 * mesh.normals[tri.z];
        ns = glm::length(ns) > 0.0f ? glm::normalize(ns) : ng;
        if (glm::dot(ns, ng) < 0.0f) ns = -ns;
        glm::vec2 uv(0.0f);
        if (!mesh.uvs.empty()) uv = b0 * mesh.uvs[tri.x] + hit.b1 * mesh.uvs[tri.y] + hit.b2 * mesh.uvs[tri.z];
        cp.hit = true;
        cp.depth = std::max(view_depth(camera, p), 1e-30f);
        cp.cos_view = std::max(std::abs(glm::dot(ns, dir)), 1e-3f);
        cp.normal = ns;
        cp.curvature = facts.curvature;
        glm::vec3 base = mat.base_color;
        float metallic = mat.metallic, roughness = mat.roughness;
        // Texture: local bandwidth around uv over the cell's footprint, for every texture the
        // material reads (base colour, metallic-roughness, normal, emission).
        if (!cache.data->textures.empty()) {
          // With the pose kept, only what the lens sees of the texture is computed again.
          if (posed) cp.texture_lens_variance = 0.0f;
          const float footprint_m = float(grid) * cp.depth / ppr / cp.cos_view;  // metres on the surface
          // The lens's rays through the point's pixel cross the surface within a disk of
          // diameter A |1 - z / z_f| (metres across the ray), stretched by 1 / cos on it.
          const float blur_m = aperture * std::abs(1.0f - cp.depth / z_f) / cp.cos_view;
          int lens_texture = -1, lens_textures = 0;
          float lens_tpm = 0.0f;
          for (int i = 0; i < 4; ++i) {
            const int tex = textures[i];
            const float tpm = facts.texels_per_metre[i];
            if (tex < 0 || tpm <= 0.0f) continue;
            const TextureBandwidth& tb = cache.data->textures[size_t(tex)];
            const float footprint_texels = std::max(footprint_m * tpm, 1.0f);
            if (!posed) {
              cp.texture_bandwidth = std::max(cp.texture_bandwidth, local_texture_bandwidth(tb, uv, footprint_texels) * tpm);
              cp.texture_contrast = std::max(cp.texture_contrast, local_texture_contrast(tb, uv, footprint_texels));
            }
            // The lens sees the radiance vary with the albedo and the emission; the luminance of a
            // normal or metallic-roughness map is no radiance (with them, no Spearman changed by
            // more than 0.002).
            if (lens && (i == 0 || i == 3)) {
              ++lens_textures;
              const float v = texture_variance_over(tb, uv, blur_m * tpm);
              if (lens_texture < 0 || v > cp.texture_lens_variance) {
                cp.texture_lens_variance = v;
                lens_texture = tex;
                lens_tpm = tpm;
              }
            }
            if (!posed) add_texture_octaves(tb, uv, tpm, cp.octave_energy, cp.octave_top);
          }
          if (lens_texture >= 0 && facts.uv_map) {
            CellTexel& ct = cell_texels[c];
            ct.texture = lens_texture;
            ct.one_lens_texture = lens_textures == 1;
            ct.texels_per_metre = lens_tpm;
            ct.textured_around =
                local_texture_variance(cache.data->textures[size_t(lens_texture)], uv, (blur_m + 2.0f * footprint_m) * lens_tpm) > 0.0f;
            ct.inv_cos = 1.0f / cp.cos_view;
            ct.p = p;
            ct.n = facts.normal;
            ct.plane_offset = glm::dot(p - camera.origin, ct.n);
            ct.uv = uv;
            ct.grad_u = facts.grad_u;
            ct.grad_v = facts.grad_v;
          }
          if (posed) continue;
          if (mat.base_color_texture >= 0) base *= glm::vec3(eval_texture(scene.textures[size_t(mat.base_color_texture)], uv));
          if (mat.metallic_roughness_texture >= 0) {
            const glm::vec4 t = eval_texture(scene.textures[size_t(mat.metallic_roughness_texture)], uv);
            roughness *= t.y;
            metallic *= t.z;
          }
        }
        const Bsdf bsdf = make_bsdf(mat, base, metallic, roughness);
        const float spec = luminance(bsdf.f0), diff = luminance(bsdf.diffuse);
        cp.specular_share = spec + diff > 0.0f ? spec / (spec + diff) : 0.0f;
        cp.alpha = bsdf.alpha;
        // Direct light: each light point's unshadowed contribution; the shadow rays come next.
        const ShadingFrame frame = make_frame(ns);
        const glm::vec3 wo = -dir;
        cp.radiance = luminance(eval_emission(scene, mat, uv)) + luminance(scene.environment) * (diff + spec);
        ShadowQuery& q = queries[c];
        q.origin = offset_ray_origin(p, ng, ng, tracer.min_offset());
        for (int j = 0; j < n_lights; ++j) {
          const LightPoint& lp = light_points[size_t(j)];
          if (lp.mesh == int(hit.mesh)) continue;
          glm::vec3 wi;
          float dist, scale;
          if (lp.directional) {
            wi = glm::normalize(lp.position);
            dist = 3e38f;
            scale = 1.0f;
          } else {
            const glm::vec3 d = lp.position - p;
            dist = glm::length(d);
            if (!(dist > 0.0f)) continue;
            wi = d / dist;
            scale = 1.0f / (dist * dist);
            if (lp.area) scale *= std::max(0.0f, -glm::dot(lp.normal, wi));
            else scale *= lp.falloff(-wi, dist);
            if (!(scale > 0.0f)) continue;  // outside the spot's cone or the light's range: no light, no shadow
          }
          cp.light_distance[j] = dist;
          const float contrib = luminance(eval_bsdf_cos(bsdf, frame, wo, wi) * lp.radiant) * scale;
          cp.light_contrib[j] = std::isfinite(contrib) ? contrib : 0.0f;
          if (glm::dot(wi, ng) <= 0.0f) continue;
          q.wi[j] = wi;
          q.tmax[j] = dist >= 3e38f ? 3e38f : dist * (1.0f - 1e-3f) - (lp.area ? 0.5f * lp.size * 1e-3f : 0.0f);
          cp.facing |= uint8_t(1u << j);
        }
      }
    });
  });
  std::atomic<uint64_t> shadow_rays{0};
  auto trace_shadow = [&](size_t c, int j) {
    const ShadowQuery& q = queries[c];
    CellPoint& cp = points[c];
    // Only an area light's penumbra needs the blocker's distance.
    bool blocked;
    if (light_points[size_t(j)].size > 0.0f) {
      const Hit blocker = tracer.intersect(q.origin, q.wi[j], 0.0f, q.tmax[j]);
      blocked = blocker.valid();
      if (blocked) cp.shadow_distance[j] = blocker.t;
    } else {
      blocked = tracer.occluded(q.origin, q.wi[j], 0.0f, q.tmax[j]);
    }
    if (!blocked) cp.visible |= uint8_t(1u << j);
  };
  if (n_lights > 0 && !posed) {
    for (int pass = 0; pass < 2; ++pass) {
      arena.execute([&] {
        tbb::parallel_for(0, cy_n, [&](int cy) {
          set_ftz_daz();
          uint64_t local = 0;
          for (int cx = 0; cx < cx_n; ++cx) {
            const bool even = (cx % 2 == 0) && (cy % 2 == 0);
            if (even != (pass == 0)) continue;
            const size_t c = size_t(cy) * cx_n + cx;
            if (points[c].facing == 0) continue;
            // The even cells around this one: 2 along a row or column, 4 diagonally.
            size_t around[4];
            int na = 0;
            for (int ny = cy - (cy % 2); ny <= cy + (cy % 2); ny += 2)
              for (int nx = cx - (cx % 2); nx <= cx + (cx % 2); nx += 2)
                if (pass == 1 && nx < cx_n && ny < cy_n) around[na++] = size_t(ny) * cx_n + nx;
            const float z = points[c].depth;
            bool coherent = pass == 1 && na > 0;
            for (int i = 0; i < na && coherent; ++i) {
              const CellPoint& e = points[around[i]];
              coherent = e.hit && std::abs(e.depth - z) <= kDepthJump * z;
            }
            for (int j = 0; j < n_lights; ++j) {
              const uint8_t bit = uint8_t(1u << j);
              if (!(points[c].facing & bit)) continue;
              bool agree = coherent;
              for (int i = 0; i < na && agree; ++i) {
                agree = (points[around[i]].facing & bit) && ((points[around[i]].visible ^ points[around[0]].visible) & bit) == 0;
              }
              if (agree) {
                CellPoint& cp = points[c];
                cp.visible |= uint8_t(points[around[0]].visible & bit);
                cp.shadow_distance[j] = points[around[0]].shadow_distance[j];
              } else {
                trace_shadow(c, j);
                ++local;
              }
            }
          }
          shadow_rays += local;
        });
      });
    }
  }
  for (size_t c = 0; c < cells && !posed; ++c) {
    CellPoint& cp = points[c];
    if (!cp.hit) continue;
    float radiance = cp.radiance;
    for (int j = 0; j < n_lights; ++j)
      if (cp.visible & (1u << j)) radiance += cp.light_contrib[j];
    cp.radiance = std::isfinite(radiance) ? radiance : 0.0f;
  }
  auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  // The most the analysis holds beyond the maps is here or at the splat.
  const size_t illumination_bytes = bytes(cell_rays) + bytes(points) + bytes(queries) + bytes(cell_texels);
  std::vector<ShadowQuery>().swap(queries);
  maps.analysis_rays += shadow_rays.load();
  if (!posed) {
    stage(light_points.empty() ? "visible-points" : "illumination", t0);
  } else if (!cell_texels.empty()) {
    stage("lens-texture", t0);
  }

  // Stage: spectra. Each cell draws n_s frequency samples (omega_s cycles/m across the ray,
  // omega_a cycles/rad) from its local light field, carries them to the lens (shear, occluders),
  // and, with a lens, weights them by the aperture's transfer; then the 98th percentile of the
  // kept angular frequencies is the image bandwidth and the energy the aperture removes is the
  // variance over the lens (Parseval).
  t0 = Clock::now();
  const ApertureTable aperture_table(make_aperture_spectrum(aperture, camera.blades, camera.blade_rotation));
  const EdgeTable edge_table(aperture_table, aperture);
  const UniformTable uniform_table(aperture_table, aperture);
  // cell_xi: the image's bandwidth (through the pixel box); cell_xi_sampled: the light field's,
  // which the sample density follows.
  std::vector<float> cell_xi(cells, 0.0f), cell_xi_sampled(cells, 0.0f), cell_var(cells, 0.0f), cell_occ_var(cells, 0.0f), cell_tex_var(lens ? cells : 0, 0.0f);
  // Per cell and light with a shadow edge there (lens only): its contrast squared (relative, as
  // the spectra's) and the penumbra's width in pixels (0 for a point light). The splat places
  // the edge between the cells that disagree.
  struct CellShadow {
    float contrast2[kMaxLightPoints] = {};
    float penumbra_px[kMaxLightPoints] = {};
  };
  std::vector<CellShadow> cell_shadow(lens ? cells : 0);
  // Per cell and occluder (nearest, widest): the relative contrast squared D of the blocker
  // against the cell's surface; a pixel whose lens sees a fraction f of it has variance
  // D f (1 - f). At least 0.04: a silhouette against a like background still has texture and
  // shading (the spectra's floor of 0.01 at f = 1/2).
  std::vector<std::array<float, 2>> cell_occ_contrast(lens ? cells : 0);
  arena.execute([&] {
    tbb::parallel_for(0, cy_n, [&](int cy) {
      float freq[kMaxSpectrumSamples], weight[kMaxSpectrumSamples], image_weight[kMaxSpectrumSamples];
      for (int cx = 0; cx < cx_n; ++cx) {
        const size_t c = size_t(cy) * cx_n + cx;
        const CellPoint& cp = points[c];
        if (!cp.hit) continue;
        Sampler rng(hash_keys(params.seed, uint64_t(cx), uint64_t(cy), 0xa7a1ULL));
        const float z = cp.depth;
        const float norm = cp.radiance * cp.radiance + 0.01f;  // relMSE normalisation
        const float rel = cp.radiance * cp.radiance / norm;
        // Spatial frequencies past what reaches the image or the lens are not told apart.
        const float nu_max = 2.0f * b_max / z;
        // The BRDF's angular bandwidth, clamped to what N_l lens samples can resolve.
        const float omega_clamp = lens ? std::max(kDiffuseAngularBandwidth, std::sqrt(n_l_max) * z_f / aperture) : b_max;
        const float omega_spec = std::min(0.5f / cp.alpha, omega_clamp);
        // Components of the local light field with their relative energies.
        struct Component {
          int kind;  // 0 shading, 1 texture octave, 6 texture bound, 2 specular, 3 shadow edge, 4/5 occluders
          float energy;
          float bound;   // spatial bound (kinds 1,3,4,5,6) or angular bound (kind 2), natural units
          float depth;   // occluders: their depth
        };
        Component comps[24];
        int nc = 0;
        comps[nc++] = {0, kShadingContrast2 * rel, 0.0f, 0.0f};
        // Texture: the finest octave with significant detail over the cell (the local bandwidth)
        // bounds the spectrum; below it, each octave carries the detail energy the pyramid holds
        // at P, so a texture whose energy sits at low frequencies keeps it through mild defocus.
        if (cp.texture_bandwidth > 0.0f) {
          for (int l = 0; l < CellPoint::kOctaves; ++l) {
            if (cp.octave_energy[l] <= 0.0f || cp.octave_top[l] > 1.001f * cp.texture_bandwidth) continue;
            comps[nc++] = {1, cp.octave_energy[l] * rel, std::min(cp.octave_top[l], nu_max), 0.0f};
          }
          // The local bandwidth's own octave, so that it is never lost to a texel-sized sample.
          comps[nc++] = {6, std::max(cp.texture_contrast * cp.texture_contrast * 0.1f, 0.001f) * rel,
                         std::min(cp.texture_bandwidth, nu_max), 0.0f};
        }
        if (cp.specular_share > 0.0f && omega_spec > kDiffuseAngularBandwidth)
          comps[nc++] = {2, cp.specular_share * cp.specular_share * std::min(0.1f / cp.alpha, 10.0f) * rel, omega_spec, 0.0f};
        // Shadow edges: a light whose visibility differs from a neighbouring cell's on the same
        // surface, both facing the light. Across a depth step, or where one side turns away from
        // the light, the difference is the geometry's, not a shadow on this surface: before,
        // every cube's silhouette on the floor counted as a shadow edge of full contrast.
        int shadow_edges = 0;
        for (int j = 0; j < n_lights; ++j) {
          const uint8_t bit = uint8_t(1u << j);
          if (!(cp.facing & bit)) continue;
          bool edge = false;
          for (const auto& [dx, dy] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
            const int nx = cx + dx, ny = cy + dy;
            if (nx < 0 || ny < 0 || nx >= cx_n || ny >= cy_n) continue;
            const size_t n = size_t(ny) * cx_n + nx;
            const CellPoint& q = points[n];
            if (q.hit && (q.facing & bit) && std::abs(q.depth - z) <= kDepthJump * z && ((q.visible ^ cp.visible) & bit))
              edge = true;
          }
          if (!edge) continue;
          const float contrast = std::max(cp.light_contrib[j], cp.radiance) / std::sqrt(norm);
          // Penumbra of an area light: size * (blocker distance) / (light-to-blocker distance).
          float bound = nu_max;
          const LightPoint& lp = light_points[size_t(j)];
          const float t = cp.shadow_distance[j], d_light = cp.light_distance[j];
          if (lp.size > 0.0f && t > 0.0f && d_light > t) {
            const float penumbra = lp.size * t / (d_light - t);  // metres on the surface
            bound = std::min(nu_max, 1.0f / std::max(penumbra, 1e-9f));
          }
          if (lens) {
            cell_shadow[c].contrast2[j] = contrast * contrast;
            cell_shadow[c].penumbra_px[j] = bound < nu_max ? ppr * cp.cos_view / (bound * z) : 0.0f;
          }
          if (shadow_edges < 3) {
            comps[nc++] = {3, contrast * contrast, bound, 0.0f};
            ++shadow_edges;
          }
        }
        const uint16_t occluders = occ.count[c];
        if (lens && occluders > 0) {
          const OccluderRef* refs[2] = {&occ.nearest[c], &occ.widest[c]};
          for (int i = 0; i < 2; ++i) {
            if (refs[i]->source_cell < 0) continue;
            const float l_occ = points[size_t(refs[i]->source_cell)].radiance;
            cell_occ_contrast[c][size_t(i)] = std::max((l_occ - cp.radiance) * (l_occ - cp.radiance) / norm, 0.04f);
          }
        }
        if (occluders > 0) {
          for (const OccluderRef* o : {&occ.widest[c], &occ.sharpest[c]}) {
            if (o->source_cell < 0) continue;
            const float l_occ = points[size_t(o->source_cell)].radiance;
            // A partly covering blocker: variance f (1 - f) (L_occ - L)^2 <= (L_occ - L)^2 / 4; and
            // a silhouette against a similar background still has texture and shading: floor 0.01.
            const float delta = (l_occ - cp.radiance) * (l_occ - cp.radiance) / norm;
            comps[nc++] = {o == &occ.widest[c] ? 4 : 5, std::max(0.25f * delta, 0.01f), 2.0f * b_max / o->depth, o->depth};
            if (o == &occ.widest[c] && occ.sharpest[c].source_cell == o->source_cell) break;
          }
        }
        float total_energy = 0.0f;
        for (int i = 0; i < nc; ++i) total_energy += comps[i].energy;
        // The variance over the lens in closed form per component (no sampling noise): the
        // mean of 1 - |a_hat(u)|^2 over each component's band, u = a - b / z_f. The angular
        // parts (shading, specular lobe) see the lens's angle: u = omega_a (2 kappa (1 - z /
        // z_f) / cos - 1 / z_f), curvature turning directions into positions. An occluder's
        // edge is a step, whose power falls as 1/nu^2 from nu_lo = 0.6 / L (L the cell's width
        // where the edge lies: the variance of a step at a uniform position in a window of
        // length L is 1/6 of its contrast squared, and the share of it above nu_c is
        // 6 / (pi^2 nu_c L)) up to the component's bound. The texture (kinds 1 and 6 serve the
        // bandwidth only) and the shadow edges are placed per pixel by the splat instead.
        float cell_variance = 0.0f;
        if (lens) {
          // The texture's share is kept apart: the splat reads it again per pixel where it can.
          cell_tex_var[c] = cp.texture_lens_variance * rel;
          if (!cell_texels.empty()) cell_texels[c].rel = rel;
        }
        // The occluders' share, kept apart: it belongs only to the pixels within their reach.
        float occluder_variance = 0.0f;
        const float defocus = (1.0f - z / z_f) / cp.cos_view;
        const float angular_u = 2.0f * cp.curvature * defocus - 1.0f / z_f;
        if (lens)
          for (int i = 0; i < nc; ++i) {
            const Component& e = comps[i];
            if (e.kind == 0) {
              cell_variance += e.energy * uniform_table.removed(0.0f, kDiffuseAngularBandwidth * angular_u);
            } else if (e.kind == 2) {
              cell_variance += e.energy * uniform_table.removed(0.0f, e.bound * angular_u);
            } else if (e.kind == 4 || e.kind == 5) {
              const float cell_m = float(grid) * e.depth / ppr;  // metres across the ray at the occluder
              occluder_variance += e.energy * edge_table.removed(0.6f / cell_m, e.bound, 1.0f - e.depth / z_f);
            }
          }
        if (!(total_energy > 0.0f) || !std::isfinite(total_energy)) continue;
        // Draw the samples: the components in proportion to their energies (systematic: sample s
        // takes the component at cumulative energy (s + u) / n_s of the total, which follows
        // the summed spectrum with less noise than independent picks).
        const float offset = rng.uniform();
        const float curv2 = 2.0f * cp.curvature, inv_cos = 1.0f / cp.cos_view, inv_zf = 1.0f / z_f;
        const float inv_ppr = 1.0f / ppr;
        float kept = 0.0f, image_kept = 0.0f, cumulative = comps[0].energy;
        int ci = 0, ns = 0;
        for (int s = 0; s < n_s; ++s) {
          const float pick = (float(s) + offset) * (total_energy / float(n_s));
          while (ci + 1 < nc && pick >= cumulative) cumulative += comps[++ci].energy;
          const Component& comp = comps[ci];
          float omega_s = 0.0f;                                      // cycles per metre, on the surface
          float omega_a = rng.symmetric(kDiffuseAngularBandwidth);   // cycles per radian
          float nu = 0.0f, nu_depth = 0.0f;                          // an occluder's spatial sample
          switch (comp.kind) {
            case 1: {  // an octave [bound / 2, bound]
              const float r = rng.uniform();
              const bool negative = r < 0.5f;
              const float m = comp.bound * (0.5f + 0.5f * (2.0f * r - float(!negative)));
              omega_s = Sampler::negated_if(m, negative);
              break;
            }
            case 6: omega_s = rng.symmetric(comp.bound); break;
            case 2: omega_a = rng.symmetric(comp.bound); break;
            case 3: omega_s = rng.edge(comp.bound); break;
            case 4:
            case 5:
              nu = rng.edge(comp.bound);
              nu_depth = comp.depth;
              break;
            default: break;
          }
          // Curvature shears the angular part into space (a curved mirror maps directions onto
          // positions at 2 kappa per metre); the spatial frequency across the ray grows as the
          // surface turns away (1 / cos).
          omega_s = (omega_s + curv2 * omega_a) * inv_cos;
          // Free-space transport from P to the lens: the angular part shears by the distance;
          // an occluder at depth z_o adds its own sample there, sheared over the rest of the way.
          const float a = omega_s + nu;
          const float b_lens = omega_a + z * omega_s + nu_depth * nu;
          if (!std::isfinite(a) || !std::isfinite(b_lens)) continue;
          // The image frequency past b_max is not told apart (the clamp is for the percentile
          // only: the aperture sees the true frequency).
          const float b = std::clamp(b_lens, -b_max, b_max);
          float keep = 1.0f;
          if (lens) {
            // The frequency across the aperture: the focal-plane spatial frequency a - b / z_f.
            keep = aperture_table.power(a - b_lens * inv_zf, aperture_table.polygon() ? rng.uniform() : 0.0f);
          }
          // Weighting by |a_hat|^2 is the paper's rejection without its noise.
          freq[ns] = std::abs(b);
          weight[ns] = keep;
          // The pixel integrates its area: the image a render makes (and the reference measures)
          // is the light field's times the box's transfer, sinc^2 of the frequency in cycles
          // per pixel. The sample density keeps the unfiltered weight: energy past the pixel
          // Nyquist (a glint, a sub-pixel texture) is what more samples per pixel integrate.
          const float box2 = box_power(3.14159265f * (std::abs(b_lens) * inv_ppr));
          image_weight[ns] = keep * box2;
          ++ns;
          kept += keep;
          image_kept += keep * box2;
        }
        // xi: the 98th percentile of the kept energy over |b|: the largest |b| such that the
        // samples at or above it hold more than 2% of the kept weight. Without a sort: the
        // weights go into bins of a quarter octave below b_max (read off the float's exponent
        // and top mantissa bits), the bins are scanned from the top to the one where the tail's
        // weight is crossed, and only that bin's few samples are sorted.
        uint32_t top_bits;
        std::memcpy(&top_bits, &b_max, 4);
        uint8_t bin[kMaxSpectrumSamples];
        for (int i = 0; i < ns; ++i) {
          uint32_t fb;
          std::memcpy(&fb, &freq[i], 4);
          const uint32_t d = fb >= top_bits ? 0u : (top_bits - fb) >> 21;  // 4 bins per octave
          bin[i] = uint8_t(std::min<uint32_t>(d, kBins - 1));
        }
        const auto percentile98 = [&](const float* wt, float total) {
          float xi = 0.0f;
          if (!(total > 0.0f) || ns == 0) return xi;
          const float tail = 0.02f * total;
          float hist[kBins] = {};
          for (int i = 0; i < ns; ++i) hist[bin[i]] += wt[i];
          float acc = 0.0f;
          int crossing = 0;
          for (; crossing < kBins - 1 && acc + hist[crossing] <= tail; ++crossing) acc += hist[crossing];
          int members[kMaxSpectrumSamples];
          int nm = 0;
          for (int i = 0; i < ns; ++i)
            if (bin[i] == crossing) {
              int j = nm++;
              for (; j > 0 && freq[members[j - 1]] < freq[i]; --j) members[j] = members[j - 1];
              members[j] = i;
            }
          for (int m = 0; m < nm; ++m) {
            acc += wt[members[m]];
            xi = freq[members[m]];
            if (acc > tail) break;
          }
          return xi;
        };
        cell_xi[c] = percentile98(image_weight, image_kept);
        cell_xi_sampled[c] = percentile98(weight, kept);
        cell_var[c] = lens ? cell_variance : 0.0f;
        cell_occ_var[c] = lens ? occluder_variance : 0.0f;
      }
    });
  });
  stage(lens ? "spectra+aperture" : "spectra", t0);

  // Stage: from the grid to the pixels. Bandwidth and density: the max over the four cells whose
  // centres bracket the pixel (a frequency the analysis ray saw may lie anywhere between them).
  // Lens variance, per pixel: the shading's an edge-aware bilinear blend of those cells (the
  // variance belongs to the surface the pixel sees), and the texture, creases, shadow edges
  // and occluders each read or placed where the pixel is.
  t0 = Clock::now();
  make_images(arena, {{&maps.bandwidth, 0.0f}, {&maps.density, rho_min}, {&maps.lens_variance, 0.0f}, {&maps.lens_spp, 1.0f},
                      {&maps.occlusion, 0.0f}},
              w, h);
  const double fov_h = 2.0 * std::atan(double(camera.tan_half_x)), fov_v = 2.0 * std::atan(double(camera.tan_half_y));
  std::vector<float> cell_bw(cells), cell_rho(cells);
  struct CellSplat {
    float variance, texture_variance, depth, inv_tolerance;
    float radiance;
    uint8_t visible;
    uint8_t creases;  // kCrease* bits: its normal and a neighbour's meet at a crease
  };
  std::vector<CellSplat> cell_splat(cells);
  arena.execute([&] {
    tbb::parallel_for(0, cy_n, [&](int cy) {
      for (int cx = 0; cx < cx_n; ++cx) {
        // Cell (cx, cy) here stands for the pixels between its centre and the next cells'
        // centres: the max over the four cells whose centres bracket them.
        float xi = 0.0f, xi_sampled = 0.0f;
        for (int ny = cy; ny <= std::min(cy_n - 1, cy + 1); ++ny)
          for (int nx = cx; nx <= std::min(cx_n - 1, cx + 1); ++nx) {
            xi = std::max(xi, cell_xi[size_t(ny) * cx_n + nx]);
            xi_sampled = std::max(xi_sampled, cell_xi_sampled[size_t(ny) * cx_n + nx]);
          }
        // Past sqrt(N_s)/2 cycles per pixel no sampling rate on offer resolves the image.
        xi = std::min(xi, 0.5f * std::sqrt(n_s_max) * ppr);
        xi_sampled = std::min(xi_sampled, 0.5f * std::sqrt(n_s_max) * ppr);
        const double rho = 4.0 * double(xi_sampled) * double(xi_sampled) * fov_h * fov_v / (double(w) * double(h));
        const size_t c = size_t(cy) * cx_n + cx;
        cell_bw[c] = xi / ppr;
        cell_rho[c] = float(std::clamp(rho, double(rho_min), double(n_s_max)));
        const float depth = points[c].hit ? points[c].depth : kMissDepth;
        uint8_t creases = 0;
        const auto crease_with = [&](int nx, int ny, uint8_t bit) {
          if (nx >= 0 && nx < cx_n && ny < cy_n && glm::dot(points[c].normal, points[size_t(ny) * cx_n + nx].normal) < kCreaseCos)
            creases |= bit;
        };
        crease_with(cx + 1, cy, kCreaseRight);
        crease_with(cx, cy + 1, kCreaseDown);
        crease_with(cx + 1, cy + 1, kCreaseDiagonal);
        crease_with(cx - 1, cy + 1, kCreaseAntiDiagonal);
        cell_splat[c] = {cell_var[c], lens ? cell_tex_var[c] : 0.0f, depth, 1.0f / (kDepthJump * depth),
                         points[c].radiance, points[c].visible, creases};
      }
    });
  });
  // The variance over the lens of a unit step between the cells around a pixel, the step placed
  // d pixels away by the blend of the cells and seen through a blur of radius r: a step at
  // distance d' covers the fraction f of the blur's disk, with f (1 - f) ~ (1 - (d'/r)^2)^1.5 / 4.
  // The blend places the step only to within half a cell; the profile widens by a tenth of a
  // cell, keeping its area, so that an in-focus pixel that happens to sit on the estimated place
  // does not take a step's whole variance (widening by the whole half cell ranked worse on the
  // kitchen: Spearman 0.80 against 0.83; docs/method.md). 0 in focus.
  const auto step_variance = [&](float d, float r) {
    if (!(r > 0.0f)) return 0.0f;
    const float r_e = r + 0.1f * float(grid);
    if (d >= r_e) return 0.0f;
    const float s = 1.0f - (d / r_e) * (d / r_e);
    return 0.25f * (r / r_e) * s * std::sqrt(s);
  };
  std::vector<double> row_samples(size_t(h), 0.0), row_rays(size_t(h), 0.0);
  const float inv_grid = 1.0f / float(grid);
  // The pixels' lens-texture codes, kept with the pose (a focus drag then finds each pixel's
  // plane and two-texel variance without a lookup), filled as pixels first need them.
  uint16_t* lens_texture_codes = nullptr;
  if (cache.keep_pose && !cell_texels.empty()) {
    std::vector<uint16_t>& kept = cache.data->lens_texture_codes;
    if (kept.size() != size_t(w) * size_t(h)) kept.assign(size_t(w) * size_t(h), kCodeUnfilled);
    lens_texture_codes = kept.data();
  } else {
    cache.data->lens_texture_codes = {};
  }
  // Per column: its cell, the cells whose centres bracket it and the bilinear weight.
  struct Column {
    int cell, c0, c1;
    float t;
  };
  std::vector<Column> columns(static_cast<size_t>(w));
  for (int x = 0; x < w; ++x) {
    const float fx = (float(x) - float(grid / 2)) * inv_grid;
    const int c0 = std::clamp(int(std::floor(fx)), 0, cx_n - 1);
    columns[size_t(x)] = {std::min(x / grid, cx_n - 1), c0, std::min(c0 + 1, cx_n - 1), std::clamp(fx - float(c0), 0.0f, 1.0f)};
  }
  // Each thread's buffers for the rows it splats, kept from row to row (a row's own were 2 x 720
  // allocations per call at 1280x720).
  struct SplatRowScratch {
    struct TextureRead {
      int x, texture;
      glm::vec2 uv;
      float window, scale, rel;
      uint16_t* code;      // the pixel's code, where the two-texel value is kept in it
      uint16_t pick_bits;  // the code's plane bits
      bool two_texel;      // rounded as the codes keep it
    };
    std::vector<float> pixel_texture;
    std::vector<TextureRead> reads;
  };
  tbb::enumerable_thread_specific<SplatRowScratch> row_scratch;
  arena.execute([&] {
    tbb::parallel_for(0, h, [&](int y) {
      const int cy = std::min(y / grid, cy_n - 1);
      // Rows of the cells whose centres bracket the pixel centre.
      const float fy = (float(y) - float(grid / 2)) * inv_grid;
      const int cy0 = std::clamp(int(std::floor(fy)), 0, cy_n - 1), cy1 = std::min(cy0 + 1, cy_n - 1);
      const float ty = std::clamp(fy - float(cy0), 0.0f, 1.0f);
      const float* zrow = &maps.depth.pixels[size_t(y) * w];
      const float* coc_row = &maps.coc.pixels[size_t(y) * w];
      const float fy_film = (1.0f - 2.0f * (float(y) + 0.5f) / float(h)) * camera.tan_half_y;
      // The view ray of pixel (x, y) is dir_row + x dir_step (the depth pass's rays).
      const glm::vec3 dir_row = camera.rotation * glm::vec3((1.0f / float(w) - 1.0f) * camera.tan_half_x, fy_film, -1.0f);
      const glm::vec3 dir_step = camera.rotation * glm::vec3(2.0f / float(w) * camera.tan_half_x, 0.0f, 0.0f);
      float* bw = &maps.bandwidth.pixels[size_t(y) * w];
      float* de = &maps.density.pixels[size_t(y) * w];
      float* va = &maps.lens_variance.pixels[size_t(y) * w];
      float* nl = &maps.lens_spp.pixels[size_t(y) * w];
      float* oc = &maps.occlusion.pixels[size_t(y) * w];
      float samples = 0.0f, rays = 0.0f;  // one row's sums: float is exact enough for 1e4 terms
      // The planes of the four cells around the pixels from column planes_c0's run, for the
      // texture's pick (they change every `grid` pixels).
      int planes_c0 = -1, planes_textured = 0;
      __m128 plane_nx = _mm_setzero_ps(), plane_ny = plane_nx, plane_nz = plane_nx, plane_offset = plane_nx;
      // The four cells' splat values, lane i for cell q[i], likewise loaded once per run.
      int cells_c0 = -1;
      __m128 cell_depth = _mm_setzero_ps(), cell_inv_tolerance = cell_depth, cell_variance = cell_depth,
             cell_texture_variance = cell_depth;
      uint8_t cell_visible[4] = {};
      const __m128 weight_y = _mm_setr_ps(1.0f - ty, 1.0f - ty, ty, ty);
      // The cells whose centres bracket a pixel of column col, lane by lane: top left, top right,
      // bottom left, bottom right.
      const auto cells_around = [&](const Column& col) {
        return std::array<size_t, 4>{size_t(cy0) * cx_n + size_t(col.c0), size_t(cy0) * cx_n + size_t(col.c1),
                                     size_t(cy1) * cx_n + size_t(col.c0), size_t(cy1) * cx_n + size_t(col.c1)};
      };
      // The texture as each pixel's own lens sees it: the pixel's ray meets the plane of
      // the cell around it whose plane it lies on (the depth there is the pixel's own, within
      // 1%: a cell on the other face of a crease is no guide), which gives its uv, and the
      // blur there its window. Where the blur spans two cells or more, the window hardly
      // changes from pixel to pixel, and the cells' own values serve. A cell whose texture is
      // flat over its whole neighbourhood (the window reaching a cell past it) reads 0 for
      // every pixel around it without a lookup. (Read at every other pixel only, the
      // kitchen's Spearman fell from 0.82 to 0.74.)
      // In two sweeps of the row: the first picks each pixel's plane and finds its uv and
      // window, the second reads the windows one after another. Inside the pixel's long loop
      // each read waited for the one before it (its chain of divisions); in a loop of their own
      // the processor overlaps them. pixel_texture[x] is NaN where the cells' own variance serves.
      SplatRowScratch& scratch = row_scratch.local();
      std::vector<float>& pixel_texture = scratch.pixel_texture;
      std::vector<SplatRowScratch::TextureRead>& reads = scratch.reads;
      pixel_texture.clear();
      reads.clear();
      if (lens && !cell_texels.empty()) {
        pixel_texture.assign(size_t(w), std::numeric_limits<float>::quiet_NaN());
        for (int x = 0; x < w; ++x) {
          if (!(coc_row[x] < 2.0f * float(grid))) continue;
          const Column& col = columns[size_t(x)];
          const std::array<size_t, 4> q = cells_around(col);
          const float z = zrow[x];
          // Not normalised: its camera-space z is -1, so the ray's t is the view depth.
          const glm::vec3 dir = dir_row + float(x) * dir_step;
          uint16_t* code = lens_texture_codes ? lens_texture_codes + size_t(y) * size_t(w) + size_t(x) : nullptr;
          const bool plane_known = code && *code != kCodeUnfilled;
          int pick = -1;
          float pick_t = 0.0f;
          if (plane_known) {
            if (*code != kCodeNoPlane) pick = *code >> 14;
          } else {
            // The four planes at once: the cell whose plane the ray meets within 1% of the
            // pixel's depth, the nearest to it, the last of equals.
            if (col.c0 != planes_c0) {
              alignas(16) float nx[4], ny[4], nz[4], offset[4];
              planes_textured = 0;
              for (int i = 0; i < 4; ++i) {
                const CellTexel& ct = cell_texels[q[i]];
                nx[i] = ct.n.x;
                ny[i] = ct.n.y;
                nz[i] = ct.n.z;
                offset[i] = ct.plane_offset;
                planes_textured |= ct.texture >= 0 ? 1 << i : 0;
              }
              plane_nx = _mm_load_ps(nx);
              plane_ny = _mm_load_ps(ny);
              plane_nz = _mm_load_ps(nz);
              plane_offset = _mm_load_ps(offset);
              planes_c0 = col.c0;
            }
            const __m128 denom = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(dir.x), plane_nx), _mm_mul_ps(_mm_set1_ps(dir.y), plane_ny)),
                                            _mm_mul_ps(_mm_set1_ps(dir.z), plane_nz));
            const __m128 abs_bits = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
            const __m128 t4 = _mm_div_ps(plane_offset, denom);
            const __m128 error = _mm_and_ps(_mm_sub_ps(t4, _mm_set1_ps(z)), abs_bits);
            const int near_plane = planes_textured & _mm_movemask_ps(_mm_cmpgt_ps(_mm_and_ps(denom, abs_bits), _mm_set1_ps(1e-12f))) &
                                   _mm_movemask_ps(_mm_cmple_ps(error, _mm_set1_ps(0.01f * z)));
            if (near_plane != 0) {
              // The least error over the planes near enough, and the last plane with it, in the
              // register (through memory and a branch per plane, this waited on the division).
              const __m128 candidates = simd::select(_mm_set1_ps(3.4e38f), error, simd::lane_mask(near_plane));
              __m128 least = _mm_min_ps(candidates, _mm_shuffle_ps(candidates, candidates, _MM_SHUFFLE(2, 3, 0, 1)));
              least = _mm_min_ps(least, _mm_shuffle_ps(least, least, _MM_SHUFFLE(1, 0, 3, 2)));
              const int equal = near_plane & _mm_movemask_ps(_mm_cmpeq_ps(candidates, least));
              pick = 31 - __builtin_clz(unsigned(equal));
              alignas(16) float ts[4];
              _mm_store_ps(ts, t4);
              pick_t = ts[pick];
            }
            if (code) *code = pick < 0 ? kCodeNoPlane : uint16_t(pick << 14 | kValueUnread);
          }
          if (pick < 0) continue;
          const CellTexel& ct = cell_texels[q[pick]];
          const float blur_texels = aperture * std::abs(1.0f - z / z_f) * ct.inv_cos * ct.texels_per_metre;
          pixel_texture[size_t(x)] = 0.0f;  // in focus, unlit, or flat all around
          if (!(blur_texels > 1e-3f && ct.rel > 0.0f && ct.textured_around)) continue;
          const TextureBlur blur = texture_blur(blur_texels);
          const bool two_texel = !(blur.window_texels > 2.0f);
          if (two_texel && code && (*code & kValueUnread) != kValueUnread) {
            const float v = two_texel_value(*code) * blur.scale;
            pixel_texture[size_t(x)] = ct.rel * (std::isfinite(v) ? v : 0.0f);
            continue;
          }
          if (plane_known) pick_t = ct.plane_offset / glm::dot(dir, ct.n);  // as the pick found it
          const glm::vec3 d = camera.origin + pick_t * dir - ct.p;
          const glm::vec2 uv = ct.uv + glm::vec2(glm::dot(ct.grad_u, d), glm::dot(ct.grad_v, d));
          // The two-texel value is kept only where no other texture can take the cell's place at
          // another blur.
          reads.push_back({x, ct.texture, uv, blur.window_texels, blur.scale, ct.rel, two_texel && ct.one_lens_texture ? code : nullptr,
                           uint16_t(pick << 14), two_texel});
        }
        for (const SplatRowScratch::TextureRead& r : reads) {
          // The window's variance at the pixel's uv, 0 where that is not finite.
          float window_var = std::isfinite(r.uv.x) && std::isfinite(r.uv.y)
                                 ? local_texture_variance(cache.data->textures[size_t(r.texture)], r.uv, r.window)
                                 : 0.0f;
          if (r.two_texel) {
            const uint16_t bits = two_texel_value_bits(window_var);
            window_var = two_texel_value(bits);
            if (r.code) *r.code = uint16_t(r.pick_bits | bits);
          }
          const float v = window_var * r.scale;
          pixel_texture[size_t(r.x)] = r.rel * (std::isfinite(v) ? v : 0.0f);
        }
      }
      for (int x = 0; x < w; ++x) {
        const Column& col = columns[size_t(x)];
        const size_t c = size_t(cy) * cx_n + size_t(col.cell);
        const size_t b = size_t(cy0) * cx_n + size_t(col.c0);
        bw[x] = cell_bw[b];
        de[x] = cell_rho[b];
        float var = 0.0f;
        if (lens) {
          const float tx = col.t;
          const float z = zrow[x];
          const std::array<size_t, 4> q = cells_around(col);
          // The surface's shading: the bilinear mean of the bracketing cells weighted by how
          // close their depth is to the pixel's (within 5%: they see its surface), so that each
          // pixel takes the variance of the surface it sees; if none sees it (a feature thinner
          // than a cell), the plain bilinear mean. The four cells in the lanes of a register.
          if (col.c0 != cells_c0) {
            alignas(16) float depth4[4], inv_tolerance4[4], variance4[4], texture_variance4[4];
            for (int i = 0; i < 4; ++i) {
              const CellSplat& cs = cell_splat[q[i]];
              depth4[i] = cs.depth;
              inv_tolerance4[i] = cs.inv_tolerance;
              variance4[i] = cs.variance;
              texture_variance4[i] = cs.texture_variance;
              cell_visible[i] = cs.visible;
            }
            cell_depth = _mm_load_ps(depth4);
            cell_inv_tolerance = _mm_load_ps(inv_tolerance4);
            cell_variance = _mm_load_ps(variance4);
            cell_texture_variance = _mm_load_ps(texture_variance4);
            cells_c0 = col.c0;
          }
          const __m128 bilinear = _mm_mul_ps(_mm_setr_ps(1.0f - tx, tx, 1.0f - tx, tx), weight_y);
          const __m128 dz = _mm_mul_ps(_mm_sub_ps(cell_depth, _mm_set1_ps(z)), cell_inv_tolerance);
          const __m128 similar = _mm_max_ps(_mm_setzero_ps(), _mm_sub_ps(_mm_set1_ps(1.0f), _mm_mul_ps(dz, dz)));
          const __m128 same = _mm_mul_ps(bilinear, similar);
          alignas(16) float same_w[4];
          _mm_store_ps(same_w, same);
          const int seen = _mm_movemask_ps(_mm_cmpgt_ps(similar, _mm_setzero_ps()));
          const bool on_surface = seen != 0;  // some cell around sees the pixel's surface
          uint8_t lit_any = 0, lit_all = 0xff;
          for (int i = 0; i < 4; ++i)
            if (seen >> i & 1) {
              lit_any |= cell_visible[i];
              lit_all &= cell_visible[i];
            }
          const __m128 wi = _mm_add_ps(same, _mm_set1_ps(1e-6f));
          const float inv_sum_w = 1.0f / simd::horizontal_sum(wi);
          var = simd::horizontal_sum(_mm_mul_ps(wi, cell_variance)) * inv_sum_w;
          float texture_var = simd::horizontal_sum(_mm_mul_ps(wi, cell_texture_variance)) * inv_sum_w;  // the cells' own, where the pixel's cannot be read
          if (!pixel_texture.empty() && !std::isnan(pixel_texture[size_t(x)])) texture_var = pixel_texture[size_t(x)];
          var += texture_var;

          // Creases: where the cells around the pixel lie on one surface but face different ways
          // (a cube's edge), the shading steps between them as a shadow edge does, from the
          // least to the most radiant, placed where the blend of their radiance crosses the middle.
          if (on_surface) {
            float l_min = 3e38f, l_max = -3e38f, l_sum = 0.0f, total = 0.0f;
            // The pairs of bracketing cells whose normals meet at a crease, both on the surface.
            const bool on[4] = {same_w[0] > 0.0f, same_w[1] > 0.0f, same_w[2] > 0.0f, same_w[3] > 0.0f};
            const uint8_t f0 = cell_splat[q[0]].creases, f1 = cell_splat[q[1]].creases, f2 = cell_splat[q[2]].creases;
            const bool crease = (on[0] && on[1] && (f0 & kCreaseRight)) || (on[2] && on[3] && (f2 & kCreaseRight)) ||
                                (on[0] && on[2] && (f0 & kCreaseDown)) || (on[1] && on[3] && (f1 & kCreaseDown)) ||
                                (on[0] && on[3] && (f0 & kCreaseDiagonal)) || (on[1] && on[2] && (f1 & kCreaseAntiDiagonal));
            for (int i = 0; i < 4; ++i) {
              if (!on[i]) continue;
              const CellSplat& cs = cell_splat[q[i]];
              l_min = std::min(l_min, cs.radiance);
              l_max = std::max(l_max, cs.radiance);
              l_sum += same_w[i] * cs.radiance;
              total += same_w[i];
            }
            if (crease && total > 0.0f && l_max > l_min) {
              const float blend = l_sum / total;
              const float d = std::abs((blend - l_min) / (l_max - l_min) - 0.5f) * float(grid);
              var += (l_max - l_min) * (l_max - l_min) / (blend * blend + 0.01f) * step_variance(d, 0.5f * coc_row[x]);
            }
          }
          // Shadow edges: one passes between the cells around the pixel (on its surface) only
          // where they disagree on a light, at about where the bilinear blend of their
          // visibility crosses 1/2 (step_variance), and a penumbra of width p wider than the
          // blur's radius r leaves (r / p)^2 of its variance. In focus the lens sees one point.
          if (lit_any != lit_all && on_surface) {
            const float r = 0.5f * coc_row[x];
            for (int j = 0; j < n_lights && r > 0.0f; ++j) {
              const uint8_t bit = uint8_t(1u << j);
              if (!((lit_any ^ lit_all) & bit)) continue;
              float lit = 0.0f, total = 0.0f, c2 = 0.0f, penumbra = 0.0f;
              for (int i = 0; i < 4; ++i) {
                if (!(same_w[i] > 0.0f)) continue;
                total += same_w[i];
                if (cell_splat[q[i]].visible & bit) lit += same_w[i];
                c2 = std::max(c2, cell_shadow[q[i]].contrast2[j]);
                penumbra = std::max(penumbra, cell_shadow[q[i]].penumbra_px[j]);
              }
              if (!(total > 0.0f) || !(c2 > 0.0f)) continue;
              const float d = std::abs(lit / total - 0.5f) * float(grid);
              const float soft = penumbra > r ? (r / penumbra) * (r / penumbra) : 1.0f;
              var += c2 * step_variance(d, r) * soft;
            }
          }
          // Occluders: a blurred edge at distance d covers, of the pixel's disk of rays at the
          // occluder's depth (radius r = coc / 2), the fraction f of a circular segment; the
          // variance over the lens is D f (1 - f), with f (1 - f) ~ (1 - (d/r)^2)^1.5 / 4.
          if (occ.count[c] > 0) {
            const float px = float(x) + 0.5f, py = float(y) + 0.5f;
            float occ_var = 0.0f;
            const OccluderRef* refs[2] = {&occ.nearest[c], &occ.widest[c]};
            for (int i = 0; i < 2; ++i) {
              const OccluderRef& o = *refs[i];
              if (o.source_cell < 0) continue;
              const float r = std::max(o.radius, 0.5f);
              // The distance to the edge's line where its direction is known (the edge runs
              // half a pixel past the blocker's edge pixels), else to its place.
              const float ex = px - o.x, ey = py - o.y;
              const float along = ex * o.normal_x + ey * o.normal_y - 0.5f;
              const bool line = o.normal_x != 0.0f || o.normal_y != 0.0f;
              const float rho2 = (line ? along * along : ex * ex + ey * ey) / (r * r);
              if (rho2 >= 1.0f) continue;
              const float s = 1.0f - rho2;
              occ_var = std::max(occ_var, std::max(0.25f * cell_occ_contrast[c][size_t(i)], cell_occ_var[c]) * s * std::sqrt(s));
            }
            var += occ_var;
          }
        }
        // Finite whatever the parts (a contrast squared of radiances near the float limit).
        if (!(var < 3e38f)) var = 3e38f;
        va[x] = var;
        oc[x] = lens ? float(occ.count[c]) : 0.0f;
      }
      if (lens) lens_sample_counts(va, nl, w, k, n_l_max);  // else the 1 they were made with
      for (int x = 0; x < w; ++x) {
        samples += de[x];
        rays += de[x] * nl[x];
      }
      row_samples[size_t(y)] = samples;
      row_rays[size_t(y)] = rays;
    });
  });
  for (int y = 0; y < h; ++y) {
    maps.image_samples += row_samples[size_t(y)];
    maps.primary_rays += row_rays[size_t(y)];
  }
  stage("splat", t0);
  // What the analysis held beyond the maps, all at once at the splat (the occlusion grid's own
  // scratch, freed before, is smaller than its output), or at the shadows if that was more; and
  // the depth map the cache keeps for the next call with this pose.
  maps.transient_bytes = bytes(cell_rays) + bytes(points) + bytes(cell_xi) + bytes(cell_xi_sampled) + bytes(cell_var) +
                         bytes(cell_occ_var) + bytes(cell_tex_var) + bytes(cell_shadow) + bytes(cell_texels) +
                         bytes(cell_occ_contrast) + bytes(cell_bw) + bytes(cell_rho) + bytes(cell_splat) + bytes(columns) +
                         bytes(row_samples) + bytes(row_rays) + bytes(occ.count) + bytes(occ.widest) + bytes(occ.sharpest) +
                         bytes(occ.nearest) + bytes(cache.data->lens_texture_codes);
  maps.transient_bytes = std::max({maps.transient_bytes, illumination_bytes, raster_bytes + bytes(cell_rays)});
  if (cache.keep_pose) {
    if (!posed) {
      cache.data->depth = maps.depth;
      cache.data->pose = pose;
    }
    cache.data->pose_valid = true;
    maps.transient_bytes += bytes(cache.data->depth.pixels);
  } else {
    cache.data->depth = Image();
  }
  maps.total_seconds = seconds_since(t_start);
  return maps;
}

}  // namespace fdof
