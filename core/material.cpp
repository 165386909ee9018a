#include "core/material.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/sampling.h"

// Notes on the model (glTF 2.0 appendix B, with these deliberate choices):
// - Fresnel is Schlick's with a grazing value f90 = min(1, 50 * luminance(f0)) instead of 1.
//   For every f0 of luminance >= 0.02 (all glTF dielectrics, every metal that is not nearly
//   black) this is exactly the spec's F0 + (1 - F0)(1 - VdotH)^5; f0 = 0 (OBJ Ks = 0) then gives
//   F = 0 everywhere, a pure Lambertian surface, where plain Schlick would still add a white
//   grazing lobe. (The same rule as Filament's and Unreal's specular occlusion of f90.)
// - Lobe choice in sample_bsdf: with Fo = F(f0, f90, cos_o) the weights are
//   ws = lum(Fo) and wd = lum(diffuse * (1 - Fo)); p_spec = ws / (ws + wd), clamped to
//   [0.1, 0.9] when both lobes are present so neither lobe's tail goes unsampled, 1 for a pure
//   specular (diffuse 0) and 0 for a pure diffuse (f0 0) surface.
// - VNDF samples that reflect below the surface are failed samples (pdf 0), and pdf_bsdf is 0
//   for wi below the surface, so pdf_bsdf integrates to the probability of a valid sample and
//   is exactly the density sample_bsdf draws from.

namespace fdof {

namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kInvPi = std::numbers::inv_pi_v<float>;

inline float clamp01_or_zero(float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f; }
inline glm::vec3 sanitize_colour(glm::vec3 c) {
  return glm::vec3(clamp01_or_zero(c.x), clamp01_or_zero(c.y), clamp01_or_zero(c.z));
}

// Also guards Bsdfs built by hand (alpha 0 would make D a delta).
inline float usable_alpha(float alpha) {
  return std::isnan(alpha) ? 1.0f : std::clamp(alpha, kMinGgxAlpha, 1.0f);
}

inline float grazing_reflectance(glm::vec3 f0) { return std::min(1.0f, 50.0f * luminance(f0)); }

inline glm::vec3 schlick(glm::vec3 f0, float f90, float cos_theta) {
  const float m = std::clamp(1.0f - cos_theta, 0.0f, 1.0f);
  const float m2 = m * m;
  return f0 + (glm::vec3(f90) - f0) * (m2 * m2 * m);
}

// sqrt(cos^2 (1 - a^2) + a^2) = cos * sqrt(1 + a^2 tan^2): the root in GGX's Smith Lambda,
// written so that it stays >= alpha (no division by cos anywhere).
inline float smith_root(float cos_theta, float alpha2) {
  return std::sqrt(cos_theta * cos_theta * (1.0f - alpha2) + alpha2);
}

inline float specular_probability(const Bsdf& bsdf, float f90, float cos_o) {
  const glm::vec3 fo = schlick(bsdf.f0, f90, cos_o);
  const float ws = luminance(fo);
  const float wd = luminance(bsdf.diffuse * (1.0f - fo));
  const float p = ws / std::max(ws + wd, 1e-20f);
  return (ws > 0.0f && wd > 0.0f) ? std::clamp(p, 0.1f, 0.9f) : p;
}

inline glm::vec3 to_local(const ShadingFrame& frame, glm::vec3 w) {
  return glm::vec3(glm::dot(w, frame.t), glm::dot(w, frame.b), glm::dot(w, frame.n));
}

// f * cos_i and the sampling pdf for local directions (z along the shading normal). Both come
// from one function so that sample_bsdf, eval_bsdf_cos and pdf_bsdf agree to the bit.
inline BsdfEval eval_local(const Bsdf& bsdf, glm::vec3 wo, glm::vec3 wi) {
  const float co = wo.z;
  const float ci = wi.z;
  if (!(co > 0.0f && ci > 0.0f)) return BsdfEval{};  // also rejects NaN
  const float alpha = usable_alpha(bsdf.alpha);
  const float a2 = alpha * alpha;
  const float f90 = grazing_reflectance(bsdf.f0);

  const glm::vec3 hv = wo + wi;
  const float hv_len2 = glm::dot(hv, hv);
  // |wo + wi| -> 0 only for opposite directions both on the horizon, where ci ~ 0 anyway.
  const bool has_half = hv_len2 > 1e-20f;
  const float hv_len = std::sqrt(std::max(hv_len2, 1e-20f));
  const glm::vec3 h = hv * (1.0f / hv_len);
  // wo.h = wi.h = |wo + wi| / 2 for unit vectors; this form is symmetric in wo and wi (so f is
  // reciprocal to rounding) and free of the cancellation dot(wo, h) suffers near grazing mirrors.
  const glm::vec3 fresnel = schlick(bsdf.f0, f90, std::min(0.5f * hv_len, 1.0f));

  // GGX D with 1 - cos^2 (1 - a^2) computed as sin^2 + a^2 cos^2: no cancellation near the
  // peak, and the term is >= a^2 for a unit h, so D <= 1 / (pi a^2).
  const float d_term = h.x * h.x + h.y * h.y + a2 * h.z * h.z;
  const float d = a2 / (kPi * std::max(d_term * d_term, 1e-30f));

  // Height-correlated Smith: G2 / (4 co ci) = 0.5 / (ci Lo + co Li); times ci, bounded by 0.5/alpha.
  const float root_o = smith_root(co, a2);
  const float root_i = smith_root(ci, a2);
  const float vis_cos = 0.5f * ci / std::max(ci * root_o + co * root_i, 1e-30f);

  const glm::vec3 spec = has_half ? fresnel * (d * vis_cos) : glm::vec3(0.0f);
  const glm::vec3 diff = (1.0f - fresnel) * bsdf.diffuse * (ci * kInvPi);

  // VNDF reflection pdf: G1(wo) D / (4 co) = D / (2 (co + Lo)).
  const float pdf_spec = has_half ? d / (2.0f * (co + root_o)) : 0.0f;
  const float p_spec = specular_probability(bsdf, f90, co);
  BsdfEval out;
  out.f_cos = spec + diff;
  out.pdf = p_spec * pdf_spec + (1.0f - p_spec) * (ci * kInvPi);
  return out;
}

// The one copy every public entry point runs: identical machine code gives identical pdfs
// even under flags where inlined copies could contract float operations differently.
[[gnu::noinline]] BsdfEval evaluate(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi) {
  return eval_local(bsdf, to_local(frame, wo), to_local(frame, wi));
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals" (isotropic alpha).
inline glm::vec3 sample_vndf(glm::vec3 wo, float alpha, glm::vec2 u) {
  const glm::vec3 vh = glm::normalize(glm::vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float len2 = vh.x * vh.x + vh.y * vh.y;
  const glm::vec3 t1 =
      len2 > 1e-14f ? glm::vec3(-vh.y, vh.x, 0.0f) * (1.0f / std::sqrt(len2)) : glm::vec3(1.0f, 0.0f, 0.0f);
  const glm::vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u.x);
  const float phi = 2.0f * kPi * u.y;
  const float p1 = r * std::cos(phi);
  const float s = 0.5f * (1.0f + vh.z);
  const float p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * (r * std::sin(phi));
  const glm::vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(glm::vec3(alpha * nh.x, alpha * nh.y, std::max(0.0f, nh.z)));
}

}  // namespace

// Duff et al. 2017, "Building an Orthonormal Basis, Revisited" (branchless, no singularity).
ShadingFrame make_frame(glm::vec3 n) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z);
  const float b = n.x * n.y * a;
  ShadingFrame f;
  f.n = n;
  f.t = glm::vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
  f.b = glm::vec3(b, sign + n.y * n.y * a, -n.y);
  return f;
}

ShadingFrame make_frame(glm::vec3 n, glm::vec3 tangent_hint) {
  // Two Gram-Schmidt passes: one pass leaves an error of eps / sin(angle to n) in t . n.
  const float hint_len2 = glm::dot(tangent_hint, tangent_hint);
  glm::vec3 t = tangent_hint - n * glm::dot(n, tangent_hint);
  const float len2 = glm::dot(t, t);
  if (!(len2 > 1e-8f * hint_len2) || !std::isfinite(len2) || !(hint_len2 > 0.0f)) return make_frame(n);
  t *= 1.0f / std::sqrt(len2);
  t = glm::normalize(t - n * glm::dot(n, t));
  ShadingFrame f;
  f.n = n;
  f.t = t;
  f.b = glm::cross(n, t);
  return f;
}

float phong_exponent_to_alpha(float ns) {
  const float e = ns > 0.0f ? ns : 0.0f;  // negative or NaN: the roughest lobe
  return std::sqrt(2.0f / (e + 2.0f));    // +inf gives 0, clamped by make_bsdf
}

Bsdf make_bsdf(const Material& material, glm::vec3 base_color, float metallic, float roughness) {
  Bsdf out;
  const glm::vec3 base = sanitize_colour(base_color);
  if (material.model == MaterialModel::specular_glossy) {
    out.diffuse = base;
    out.f0 = sanitize_colour(material.specular_color);
    out.alpha = usable_alpha(phong_exponent_to_alpha(material.phong_exponent));
    return out;
  }
  const float m = clamp01_or_zero(metallic);
  const float r = std::isfinite(roughness) ? std::clamp(roughness, 0.0f, 1.0f) : 1.0f;
  out.diffuse = base * (1.0f - m);
  out.f0 = glm::mix(glm::vec3(0.04f), base, m);
  out.alpha = usable_alpha(r * r);
  return out;
}

BsdfEval eval_bsdf(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi) {
  return evaluate(bsdf, frame, wo, wi);
}

glm::vec3 eval_bsdf_cos(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi) {
  return evaluate(bsdf, frame, wo, wi).f_cos;
}

float pdf_bsdf(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi) {
  return evaluate(bsdf, frame, wo, wi).pdf;
}

BsdfSample sample_bsdf(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec2 u, float u_lobe) {
  const glm::vec3 wo_local = to_local(frame, wo);
  if (!(wo_local.z > 0.0f)) return BsdfSample{};
  const float p_spec = specular_probability(bsdf, grazing_reflectance(bsdf.f0), wo_local.z);
  glm::vec3 wi_local;
  if (u_lobe < p_spec) {
    const glm::vec3 m = sample_vndf(wo_local, usable_alpha(bsdf.alpha), u);
    wi_local = 2.0f * glm::dot(wo_local, m) * m - wo_local;
  } else {
    wi_local = square_to_cosine_hemisphere(u);
  }
  if (!(wi_local.z > 0.0f)) return BsdfSample{};
  BsdfSample s;
  s.wi = glm::normalize(wi_local.x * frame.t + wi_local.y * frame.b + wi_local.z * frame.n);
  // Evaluated from the returned world direction, exactly as pdf_bsdf and eval_bsdf_cos will be.
  const BsdfEval e = evaluate(bsdf, frame, wo, s.wi);
  if (!(e.pdf > 0.0f) || !std::isfinite(e.pdf)) return BsdfSample{};
  s.pdf = e.pdf;
  s.weight = e.f_cos / e.pdf;
  return s;
}

}  // namespace fdof
