#include "core/lights.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/material.h"
#include "core/sampling.h"

namespace fdof {
namespace {

constexpr float kPi = 3.14159265358979f;

glm::vec3 mean_texture_value(const Texture& texture) {
  const size_t count = texture_texel_count(texture);
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < count; ++i) sum += glm::dvec3(texture_texel_at(texture, i));
  return count == 0 ? glm::vec3(1.0f) : glm::vec3(sum / double(count));
}

float spot_falloff(const PunctualLight& light, glm::vec3 to_surface_dir) {
  // KHR_lights_punctual's recommended smooth falloff between the inner and outer cones.
  const float cos_outer = std::cos(light.outer_cone_angle);
  const float cos_inner = std::cos(light.inner_cone_angle);
  const float cd = glm::dot(light.direction, to_surface_dir);
  const float denom = std::max(cos_inner - cos_outer, 1e-4f);
  const float t = std::clamp((cd - cos_outer) / denom, 0.0f, 1.0f);
  return t * t;
}

float range_window(const PunctualLight& light, float distance) {
  if (light.range <= 0.0f) return 1.0f;
  const float r = distance / light.range;
  const float w = std::clamp(1.0f - r * r * r * r, 0.0f, 1.0f);
  return w * w;
}

// Below this solid angle (steradians) a triangle is sampled by area: its 1/d^2 and cosine barely
// vary over it, and Arvo's map loses float precision (pbrt-v4 takes 3e-4). Above the upper
// bound, near a hemisphere, the spherical map loses it too.
constexpr float kMinSampledSolidAngle = 5e-4f;
constexpr float kMaxSampledSolidAngle = 6.0f;

// The triangle seen from p: unit vectors to its corners and the solid angle it subtends when it
// is sampled by solid angle, else 0. The sampler and the MIS pdf both call it with the same
// shading point, so they agree exactly.
struct SeenTriangle {
  glm::vec3 a{0.0f}, b{0.0f}, c{0.0f};
  float solid_angle = 0.0f;
};
SeenTriangle see_triangle(const EmissiveTriangle& e, glm::vec3 p) {
  SeenTriangle s;
  const glm::vec3 a = e.p0 - p, b = e.p0 + e.e1 - p, c = e.p0 + e.e2 - p;
  const float la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
  if (!(la > 0.0f && lb > 0.0f && lc > 0.0f)) return s;
  s.a = a / la;
  s.b = b / lb;
  s.c = c / lc;
  const float omega = spherical_triangle_solid_angle(s.a, s.b, s.c);
  s.solid_angle = omega >= kMinSampledSolidAngle && omega <= kMaxSampledSolidAngle ? omega : 0.0f;
  return s;
}

// Barycentrics (b1, b2) of a point in the triangle's plane, clamped into the triangle.
glm::vec2 barycentrics_on(const EmissiveTriangle& e, glm::vec3 q) {
  const glm::vec3 d = q - e.p0;
  const float d11 = glm::dot(e.e1, e.e1), d12 = glm::dot(e.e1, e.e2), d22 = glm::dot(e.e2, e.e2);
  const float r1 = glm::dot(d, e.e1), r2 = glm::dot(d, e.e2);
  const float det = d11 * d22 - d12 * d12;
  if (!(det > 0.0f)) return glm::vec2(0.0f);
  float b1 = std::clamp((d22 * r1 - d12 * r2) / det, 0.0f, 1.0f);
  float b2 = std::clamp((d11 * r2 - d12 * r1) / det, 0.0f, 1.0f);
  if (b1 + b2 > 1.0f) {
    const float sum = b1 + b2;
    b1 /= sum;
    b2 /= sum;
  }
  return glm::vec2(b1, b2);
}

bool site_selection(const LightSet& lights) {
  return lights.groups.size() > 1 && lights.groups.size() <= LightSet::kMaxSiteEmitters;
}

// Unshadowed irradiance (luminance) an emitter can bring to the site, estimated from above:
// exact for punctual lights, L A / d^2 to the nearest point of its bounds capped at pi L (a
// whole hemisphere of it) for a mesh, pi L for the environment. Zero only where the emitter
// cannot contribute at all: wholly below the site's plane, the site behind a flat one-sided
// emitter, outside a spot's cone or a light's range.
float site_irradiance(const LightSet& lights, const EmitterGroup& eg, const ShadingSite& site) {
  const bool sided = site.n != glm::vec3(0.0f);
  if (eg.first < lights.punctual.size()) {
    const PunctualLight& light = lights.punctual[eg.first];
    const float lum = std::max(luminance(light.color) * light.intensity, 0.0f);
    if (light.type == LightType::directional) return sided && glm::dot(-light.direction, site.n) <= 0.0f ? 0.0f : lum;
    const glm::vec3 d = light.position - site.p;
    if (sided && glm::dot(d, site.n) <= 0.0f) return 0.0f;
    const float floor = 1e-6f * lights.scene_radius;
    const float dist2 = std::max(glm::dot(d, d), floor * floor);
    float e = lum * range_window(light, std::sqrt(dist2)) / dist2;
    if (light.type == LightType::spot) e *= spot_falloff(light, -d / std::sqrt(dist2));
    return e;
  }
  if (eg.first >= lights.environment_index()) return kPi * luminance(lights.environment);
  if (eg.flat && glm::dot(eg.front, site.p) <= eg.front_offset) return 0.0f;
  if (sided) {
    bool any_above = false;
    for (int corner = 0; corner < 8 && !any_above; ++corner) {
      const glm::vec3 q((corner & 1) ? eg.box_max.x : eg.box_min.x, (corner & 2) ? eg.box_max.y : eg.box_min.y,
                        (corner & 4) ? eg.box_max.z : eg.box_min.z);
      any_above = glm::dot(q - site.p, site.n) > 0.0f;
    }
    if (!any_above) return 0.0f;
  }
  const glm::vec3 d = glm::clamp(site.p, eg.box_min, eg.box_max) - site.p;
  const float dist2 = glm::dot(d, d);
  const float cap = kPi * eg.luminance;
  return dist2 > 0.0f ? std::min(eg.luminance_area / dist2, cap) : cap;
}

// Each emitter's probability at the site: half its global share, half its share of the
// estimated irradiance (the global pmf alone where nothing is estimated to arrive).
void site_group_pmf(const LightSet& lights, const ShadingSite& site, std::array<float, LightSet::kMaxSiteEmitters>& out) {
  const size_t n = lights.groups.size();
  float total = 0.0f;
  for (size_t g = 0; g < n; ++g) {
    const float e = lights.groups[g].global_pmf > 0.0f ? site_irradiance(lights, lights.groups[g], site) : 0.0f;
    out[g] = std::isfinite(e) ? std::max(e, 0.0f) : 0.0f;
    total += out[g];
  }
  const bool estimated = total > 0.0f && std::isfinite(total);
  for (size_t g = 0; g < n; ++g)
    out[g] = estimated ? 0.5f * lights.groups[g].global_pmf + 0.5f * out[g] / total : lights.groups[g].global_pmf;
}

}  // namespace

glm::vec3 eval_emission(const Scene& scene, const Material& material, glm::vec2 uv) {
  glm::vec3 e = material.emissive_factor * material.emissive_strength;
  if (material.emissive_texture >= 0) e *= glm::vec3(eval_texture(scene.textures[material.emissive_texture], uv));
  return e;
}

LightSet make_light_set(const Scene& scene) {
  LightSet set;
  set.punctual = scene.lights;
  set.environment = scene.environment;
  const Bounds bounds = scene_bounds(scene);
  set.scene_radius = bounds.empty() ? 1.0f : std::max(0.5f * glm::length(bounds.max - bounds.min), 1e-20f);

  std::vector<float> power;
  std::vector<int> group;  // per entry: its emitter (a punctual light, an emissive mesh, the environment)
  int groups = 0;
  for (const PunctualLight& light : set.punctual) {
    group.push_back(groups++);
    const float lum = luminance(light.color) * light.intensity;
    if (light.type == LightType::directional) {
      power.push_back(lum * kPi * set.scene_radius * set.scene_radius);
    } else if (light.type == LightType::spot) {
      power.push_back(lum * 2.0f * kPi * (1.0f - std::cos(light.outer_cone_angle)));
    } else {
      power.push_back(lum * 4.0f * kPi);
    }
  }
  set.first_emitter_of_mesh.assign(scene.meshes.size(), -1);
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    const Material& material = scene.materials[mesh.material];
    if (!material_is_emissive(scene, material)) continue;
    glm::vec3 mean_emission = material.emissive_factor * material.emissive_strength;
    if (material.emissive_texture >= 0) mean_emission *= mean_texture_value(scene.textures[material.emissive_texture]);
    const float lum = std::max(luminance(mean_emission), 0.0f);
    set.first_emitter_of_mesh[m] = int(set.triangles.size());
    const int mesh_group = groups++;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const glm::uvec3 tri = mesh.triangles[t];
      EmissiveTriangle e;
      e.mesh = uint32_t(m);
      e.triangle = uint32_t(t);
      e.p0 = mesh.positions[tri.x];
      e.e1 = mesh.positions[tri.y] - e.p0;
      e.e2 = mesh.positions[tri.z] - e.p0;
      const glm::vec3 c = glm::cross(e.e1, e.e2);
      const float len = glm::length(c);
      e.area = 0.5f * len;
      e.front = len > 0.0f ? c / len : glm::vec3(0, 0, 1);
      const glm::vec3 n_avg = mesh.normals[tri.x] + mesh.normals[tri.y] + mesh.normals[tri.z];
      if (glm::dot(n_avg, e.front) < 0.0f) e.front = -e.front;  // emit on the side the normals face
      set.triangles.push_back(e);
      power.push_back(lum * kPi * e.area);
      group.push_back(mesh_group);
    }
  }
  if (set.has_environment()) {
    power.push_back(luminance(set.environment) * kPi * 4.0f * kPi * set.scene_radius * set.scene_radius);
    group.push_back(groups++);
  }
  // A defensive mixture: half the samples by power, half split evenly over the emitters (each
  // emitter's half shared by its triangles by power). Power alone starves a weak emitter that
  // lights its surroundings alone: the kitchen's LED strip under the cabinets.
  std::vector<double> clean(power.size()), group_power(size_t(groups), 0.0);
  double total = 0.0;
  for (size_t i = 0; i < power.size(); ++i) {
    clean[i] = std::isfinite(power[i]) ? std::max(double(power[i]), 0.0) : 0.0;
    total += clean[i];
    group_power[size_t(group[i])] += clean[i];
  }
  if (total <= 0.0) return set;  // nothing emits
  int lit_groups = 0;
  for (double g : group_power) lit_groups += g > 0.0;
  set.pmf.resize(power.size());
  set.cdf.resize(power.size());
  std::vector<double> mixed(power.size());
  double mixed_total = 0.0;
  for (size_t i = 0; i < power.size(); ++i) {
    const double g = group_power[size_t(group[i])];
    mixed[i] = g > 0.0 ? 0.5 * clean[i] / total + 0.5 * (clean[i] / g) / double(lit_groups) : 0.0;
    mixed_total += mixed[i];
  }
  double running = 0.0;
  for (size_t i = 0; i < power.size(); ++i) {
    set.pmf[i] = float(mixed[i] / mixed_total);
    running += mixed[i];
    set.cdf[i] = float(running / mixed_total);
  }
  set.cdf.back() = 1.0f;

  // The emitters, with what the per-site estimate needs.
  set.groups.resize(size_t(groups));
  set.group_of.resize(power.size());
  set.share_in_group.resize(power.size());
  set.share_cdf.resize(power.size());
  std::vector<double> running_share(size_t(groups), 0.0);
  for (size_t i = 0; i < power.size(); ++i) {
    const size_t g = size_t(group[i]);
    EmitterGroup& eg = set.groups[g];
    if (eg.count == 0) eg.first = uint32_t(i);
    ++eg.count;
    eg.global_pmf += set.pmf[i];
    set.group_of[i] = uint32_t(g);
    const double share = group_power[g] > 0.0 ? clean[i] / group_power[g] : 0.0;
    set.share_in_group[i] = float(share);
    running_share[g] += share;
    set.share_cdf[i] = float(running_share[g]);
  }
  for (EmitterGroup& eg : set.groups) {
    if (eg.count > 0) set.share_cdf[eg.first + eg.count - 1] = 1.0f;
    if (eg.first < set.punctual.size() || eg.first >= set.environment_index()) continue;
    const EmissiveTriangle& t0 = set.triangles[eg.first - set.punctual.size()];
    Bounds box;
    double luminance_area = 0.0, area = 0.0;
    eg.flat = true;
    for (uint32_t k = 0; k < eg.count; ++k) {
      const EmissiveTriangle& t = set.triangles[eg.first + k - set.punctual.size()];
      box.extend(t.p0);
      box.extend(t.p0 + t.e1);
      box.extend(t.p0 + t.e2);
      luminance_area += clean[eg.first + k] / kPi;
      area += t.area;
      const float off_plane = std::max({std::abs(glm::dot(t0.front, t.p0 - t0.p0)), std::abs(glm::dot(t0.front, t.p0 + t.e1 - t0.p0)),
                                        std::abs(glm::dot(t0.front, t.p0 + t.e2 - t0.p0))});
      if (glm::dot(t.front, t0.front) < 0.9999f || off_plane > 1e-5f * set.scene_radius) eg.flat = false;
    }
    eg.box_min = box.min;
    eg.box_max = box.max;
    eg.luminance_area = float(luminance_area);
    eg.luminance = area > 0.0 ? float(luminance_area / area) : 0.0f;
    eg.front = t0.front;
    eg.front_offset = glm::dot(t0.front, t0.p0);
  }
  return set;
}

LightSample sample_light_entry(const LightSet& lights, const Scene& scene, size_t index, glm::vec3 p, glm::vec2 u) {
  LightSample s;
  if (index >= lights.pmf.size()) return s;

  if (index < lights.punctual.size()) {
    const PunctualLight& light = lights.punctual[index];
    s.delta = true;
    s.pdf = 1.0f;
    if (light.type == LightType::directional) {
      s.wi = -light.direction;
      s.distance = 3.0e38f;
      s.radiance = light.color * light.intensity;
      return s;
    }
    const glm::vec3 d = light.position - p;
    const float dist2 = glm::dot(d, d);
    if (!(dist2 > 0.0f)) return LightSample{};
    const float dist = std::sqrt(dist2);
    s.wi = d / dist;
    s.distance = dist;
    float scale = range_window(light, dist) / dist2;
    if (light.type == LightType::spot) scale *= spot_falloff(light, -s.wi);
    s.radiance = light.color * light.intensity * scale;
    return s;
  }

  if (index == lights.environment_index()) {
    s.wi = square_to_uniform_sphere(u);
    s.distance = 3.0e38f;
    s.radiance = lights.environment;
    s.pdf = 1.0f / (4.0f * kPi);
    return s;
  }

  const EmissiveTriangle& e = lights.triangles[index - lights.punctual.size()];
  if (e.area <= 0.0f || glm::dot(p - e.p0, e.front) <= 0.0f) return s;  // behind a one-sided emitter
  const SeenTriangle seen = see_triangle(e, p);
  const float omega = seen.solid_angle;
  glm::vec2 b;
  float dist;
  if (omega > 0.0f) {
    // Uniform in the solid angle the triangle subtends: no 1/d^2 or cos_light in the weight,
    // which near a long thin emitter (the kitchen's LED strip over the backsplash) swing wildly.
    const glm::vec3 wi = square_to_spherical_triangle(seen.a, seen.b, seen.c, omega, u);
    const float cos_light = -glm::dot(e.front, wi);
    if (!(cos_light > 0.0f)) return s;
    dist = glm::dot(e.p0 - p, e.front) / -cos_light;
    b = barycentrics_on(e, p + dist * wi);
    s.wi = wi;
    s.pdf = 1.0f / omega;
  } else {
    b = square_to_triangle(u);
    const glm::vec3 d = e.p0 + b.x * e.e1 + b.y * e.e2 - p;
    const float dist2 = glm::dot(d, d);
    if (!(dist2 > 0.0f)) return s;
    dist = std::sqrt(dist2);
    s.wi = d / dist;
    const float cos_light = -glm::dot(e.front, s.wi);
    if (cos_light <= 0.0f) return LightSample{};
    s.pdf = dist2 / (cos_light * e.area);
  }
  if (!std::isfinite(s.pdf) || !(dist > 0.0f) || !std::isfinite(dist)) return LightSample{};
  s.distance = dist;
  const Mesh& mesh = scene.meshes[e.mesh];
  glm::vec2 uv(0.0f);
  if (!mesh.uvs.empty()) {
    const glm::uvec3 tri = mesh.triangles[e.triangle];
    uv = (1.0f - b.x - b.y) * mesh.uvs[tri.x] + b.x * mesh.uvs[tri.y] + b.y * mesh.uvs[tri.z];
  }
  s.radiance = eval_emission(scene, scene.materials[mesh.material], uv);
  return s;
}

size_t pick_global_entry(const LightSet& lights, float u_select) {
  const size_t index = size_t(std::upper_bound(lights.cdf.begin(), lights.cdf.end(), u_select) - lights.cdf.begin());
  return std::min(index, lights.cdf.size() - 1);
}

LightSample sample_light(const LightSet& lights, const Scene& scene, const ShadingSite& site, float u_select, glm::vec2 u) {
  if (lights.empty()) return LightSample{};
  size_t index;
  float pmf;
  if (!site_selection(lights)) {
    index = pick_global_entry(lights, u_select);
    pmf = lights.pmf[index];
  } else {
    std::array<float, LightSet::kMaxSiteEmitters> group_pmf;
    site_group_pmf(lights, site, group_pmf);
    size_t g = 0;
    float start = 0.0f;
    for (; g + 1 < lights.groups.size(); ++g) {
      if (u_select < start + group_pmf[g]) break;
      start += group_pmf[g];
    }
    const EmitterGroup& eg = lights.groups[g];
    // The float sum may leave a sliver past the last group's end to a group that draws nothing.
    if (eg.count == 0 || !(group_pmf[g] > 0.0f)) return LightSample{};
    const float within = group_pmf[g] > 0.0f ? std::clamp((u_select - start) / group_pmf[g], 0.0f, 1.0f) : 0.0f;
    const auto first = lights.share_cdf.begin() + eg.first, last = first + eg.count;
    index = size_t(std::min(std::upper_bound(first, last, within), last - 1) - lights.share_cdf.begin());
    pmf = group_pmf[g] * lights.share_in_group[index];
  }
  if (!(pmf > 0.0f)) return LightSample{};
  LightSample s = sample_light_entry(lights, scene, index, site.p, u);
  s.pdf *= pmf;
  if (!std::isfinite(s.pdf)) return LightSample{};
  return s;
}

float light_pmf_at(const LightSet& lights, const ShadingSite& site, size_t index) {
  if (index >= lights.pmf.size()) return 0.0f;
  if (!site_selection(lights)) return lights.pmf[index];
  std::array<float, LightSet::kMaxSiteEmitters> group_pmf;
  site_group_pmf(lights, site, group_pmf);
  return group_pmf[lights.group_of[index]] * lights.share_in_group[index];
}

float pdf_emissive_triangle(const LightSet& lights, uint32_t mesh, uint32_t triangle, const ShadingSite& from,
                            float t, float cos_light) {
  if (lights.empty() || mesh >= lights.first_emitter_of_mesh.size()) return 0.0f;
  const int first = lights.first_emitter_of_mesh[mesh];
  if (first < 0) return 0.0f;
  const size_t index = size_t(first) + triangle;
  const EmissiveTriangle& e = lights.triangles[index];
  if (cos_light <= 0.0f || e.area <= 0.0f) return 0.0f;
  const float pmf = light_pmf_at(lights, from, lights.punctual.size() + index);
  const float omega = see_triangle(e, from.p).solid_angle;
  const float pdf = omega > 0.0f ? pmf / omega : pmf * t * t / (cos_light * e.area);
  return std::isfinite(pdf) ? pdf : 0.0f;
}

float pdf_environment(const LightSet& lights, const ShadingSite& from) {
  if (lights.empty() || !lights.has_environment()) return 0.0f;
  return light_pmf_at(lights, from, lights.environment_index()) / (4.0f * kPi);
}

}  // namespace fdof
