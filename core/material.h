// BSDFs: a Lambertian diffuse lobe plus a GGX microfacet specular lobe, the glTF 2.0
// metallic-roughness model (spec appendix B): f = F * f_spec + (1 - F) * f_diffuse, with
// Schlick's F and F0 = mix(0.04, base, metallic), diffuse colour base * (1 - metallic).
// Directions are world-space unit vectors pointing away from the surface.
#pragma once
#include <glm/glm.hpp>

#include "core/scene.h"

namespace fdof {

// GGX alpha never goes below this: roughness 0 renders as a near-mirror of alpha 1e-3
// (a lobe about 0.06 degrees wide) instead of a delta, so every lobe has a finite pdf.
constexpr float kMinGgxAlpha = 1e-3f;

struct Bsdf {
  glm::vec3 diffuse{0.0f};  // diffuse albedo (linear RGB)
  glm::vec3 f0{0.04f};      // specular reflectance at normal incidence
  float alpha = 1.0f;       // GGX alpha in [kMinGgxAlpha, 1]
};

struct ShadingFrame {
  glm::vec3 n;  // shading normal, unit, on the side of the outgoing direction
  glm::vec3 t;  // unit tangent, orthogonal to n
  glm::vec3 b;  // n x t
};
ShadingFrame make_frame(glm::vec3 n);
ShadingFrame make_frame(glm::vec3 n, glm::vec3 tangent_hint);

// Evaluated at a surface point: texture lookups already applied.
Bsdf make_bsdf(const Material& material, glm::vec3 base_color, float metallic, float roughness);
// OBJ: Ns (Phong exponent) to GGX alpha, alpha = sqrt(2 / (Ns + 2)).
float phong_exponent_to_alpha(float ns);

// f(wo, wi) * |cos(n, wi)|: zero when wi or wo is below the shading hemisphere.
glm::vec3 eval_bsdf_cos(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi);
// Solid-angle pdf of sample_bsdf producing wi.
float pdf_bsdf(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi);

// Both of the above from one evaluation (light sampling with MIS needs the two together);
// bit-identical to eval_bsdf_cos and pdf_bsdf.
struct BsdfEval {
  glm::vec3 f_cos{0.0f};  // f(wo, wi) * |cos(n, wi)|
  float pdf = 0.0f;       // solid-angle pdf of sample_bsdf producing wi
};
BsdfEval eval_bsdf(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec3 wi);

struct BsdfSample {
  glm::vec3 wi{0.0f};
  glm::vec3 weight{0.0f};  // f * |cos| / pdf; zero when the sample failed
  float pdf = 0.0f;
  bool valid() const { return pdf > 0.0f; }
};
// u: two uniforms for the direction, u_lobe: one uniform for the lobe choice.
// Specular lobe by sampling the GGX distribution of visible normals (Heitz 2018).
BsdfSample sample_bsdf(const Bsdf& bsdf, const ShadingFrame& frame, glm::vec3 wo, glm::vec2 u, float u_lobe);

// Luminance of linear Rec.709 RGB.
inline float luminance(glm::vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

}  // namespace fdof
