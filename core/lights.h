// Everything that emits: punctual lights, emissive triangles and the uniform environment,
// sampled for next-event estimation. The emitter is picked by a pmf that depends on the shading
// point: half from a global defensive mixture (half by power, half evenly over the emitters),
// half by each emitter's unshadowed irradiance estimated at the point; within an emissive mesh,
// triangles by power (docs/renderer.md, "Lights").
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

// One emitter: a punctual light, an emissive mesh (a run of triangles) or the environment.
struct EmitterGroup {
  uint32_t first = 0, count = 0;  // its entries in [punctual..., triangles..., environment]
  float global_pmf = 0.0f;        // its share of the global defensive mixture
  // Emissive meshes: bounds, luminance x area summed over the triangles (W/sr per unit
  // radiance), the mean emitted luminance, and for a flat one-sided emitter its plane.
  glm::vec3 box_min{0.0f}, box_max{0.0f};
  float luminance_area = 0.0f;
  float luminance = 0.0f;
  bool flat = false;
  glm::vec3 front{0.0f};
  float front_offset = 0.0f;      // dot(front, x) on the plane
};

// A shading point as light selection sees it: its position and the geometric normal on the side
// light must arrive from (lights wholly below its plane cannot contribute).
struct ShadingSite {
  glm::vec3 p{0.0f};
  glm::vec3 n{0.0f};  // zero: no side known, every emitter may contribute
};

struct LightSet {
  std::vector<PunctualLight> punctual;
  std::vector<EmissiveTriangle> triangles;
  glm::vec3 environment{0.0f};
  float scene_radius = 1.0f;
  // The global pmf over [punctual..., triangles..., environment] and its cdf.
  std::vector<float> pmf;
  std::vector<float> cdf;
  // The emitters, each entry's emitter, and each entry's share within it (by power) with the
  // running sum of those shares. More emitters than kMaxSiteEmitters: the global pmf alone.
  std::vector<EmitterGroup> groups;
  std::vector<uint32_t> group_of;
  std::vector<float> share_in_group;
  std::vector<float> share_cdf;
  static constexpr size_t kMaxSiteEmitters = 32;
  // For MIS of a BSDF ray that hits an emitter: emitter index of (mesh, triangle), or -1.
  std::vector<int> first_emitter_of_mesh;  // per mesh: index of its triangle 0 in `triangles`, or -1

  bool empty() const { return pmf.empty(); }
  size_t environment_index() const { return punctual.size() + triangles.size(); }
  bool has_environment() const { return environment.x > 0.0f || environment.y > 0.0f || environment.z > 0.0f; }
};

LightSet make_light_set(const Scene& scene);

// Radiance emitted by the surface of `material` at `uv` (no side test).
glm::vec3 eval_emission(const Scene& scene, const Material& material, glm::vec2 uv);

// The entry the global pmf picks for u_select in [0, 1).
size_t pick_global_entry(const LightSet& lights, float u_select);

// The probability that sample_light at `site` picks entry `index`.
float light_pmf_at(const LightSet& lights, const ShadingSite& site, size_t index);

// One light sample for the shading site. u_select picks the emitter, u the point on it.
LightSample sample_light(const LightSet& lights, const Scene& scene, const ShadingSite& site, float u_select, glm::vec2 u);

// A sample of entry `index` itself: its pdf leaves the selection out (1 for a punctual light).
LightSample sample_light_entry(const LightSet& lights, const Scene& scene, size_t index, glm::vec3 p, glm::vec2 u);

// Solid-angle pdf (selection included) that sample_light, called at `from`, picks this point of
// an emissive triangle seen along wi at distance t, with cos_light = |dot(front, wi)|. Triangles
// that subtend a fair solid angle from `from` are sampled uniformly in it; small ones by area.
float pdf_emissive_triangle(const LightSet& lights, uint32_t mesh, uint32_t triangle, const ShadingSite& from,
                            float t, float cos_light);
float pdf_environment(const LightSet& lights, const ShadingSite& from);

}  // namespace fdof
