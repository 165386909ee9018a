// Everything that emits: punctual lights, emissive triangles and the uniform environment,
// sampled for next-event estimation with one pmf: half by each emitter's power, half split evenly
// over the emitters (docs/renderer.md, "Lights").
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/scene.h"

namespace fdof {

struct EmissiveTriangle {
  uint32_t mesh = 0;
  uint32_t triangle = 0;
  glm::vec3 p0{0.0f}, e1{0.0f}, e2{0.0f};  // p = p0 + b1 e1 + b2 e2
  glm::vec3 front{0.0f};                   // unit normal of the emitting side
  float area = 0.0f;
};

struct LightSample {
  glm::vec3 wi{0.0f};        // unit, from the shading point toward the light
  float distance = 0.0f;     // to the light point; 3e38 for directional and environment
  glm::vec3 radiance{0.0f};  // incident radiance (area, environment) or irradiance scale (delta)
  float pdf = 0.0f;          // solid-angle pdf including the selection pmf; 0 = failed
  bool delta = false;        // punctual: no MIS, `radiance` is already the incident irradiance / pdf-free
};

struct LightSet {
  std::vector<PunctualLight> punctual;
  std::vector<EmissiveTriangle> triangles;
  glm::vec3 environment{0.0f};
  float scene_radius = 1.0f;
  // pmf over [punctual..., triangles..., environment]; cdf for sampling.
  std::vector<float> pmf;
  std::vector<float> cdf;
  // For MIS of a BSDF ray that hits an emitter: emitter index of (mesh, triangle), or -1.
  std::vector<int> first_emitter_of_mesh;  // per mesh: index of its triangle 0 in `triangles`, or -1

  bool empty() const { return pmf.empty(); }
  size_t environment_index() const { return punctual.size() + triangles.size(); }
  bool has_environment() const { return environment.x > 0.0f || environment.y > 0.0f || environment.z > 0.0f; }
};

LightSet make_light_set(const Scene& scene);

// Radiance emitted by the surface of `material` at `uv` (no side test).
glm::vec3 eval_emission(const Scene& scene, const Material& material, glm::vec2 uv);

// One light sample for the shading point p. u_select picks the emitter, u the point on it.
LightSample sample_light(const LightSet& lights, const Scene& scene, glm::vec3 p, float u_select, glm::vec2 u);

// Solid-angle pdf (selection included) that sample_light picks this point of an emissive triangle
// seen from p along wi at distance t, with cos_light = |dot(front, wi)|.
float pdf_emissive_triangle(const LightSet& lights, uint32_t mesh, uint32_t triangle, float t, float cos_light);
float pdf_environment(const LightSet& lights);

}  // namespace fdof
