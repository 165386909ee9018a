#include "core/lights.h"

#include <algorithm>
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
  return set;
}

LightSample sample_light(const LightSet& lights, const Scene& scene, glm::vec3 p, float u_select, glm::vec2 u) {
  LightSample s;
  if (lights.empty()) return s;
  size_t index = size_t(std::upper_bound(lights.cdf.begin(), lights.cdf.end(), u_select) - lights.cdf.begin());
  index = std::min(index, lights.cdf.size() - 1);
  const float pmf = lights.pmf[index];
  if (pmf <= 0.0f) return s;

  if (index < lights.punctual.size()) {
    const PunctualLight& light = lights.punctual[index];
    s.delta = true;
    s.pdf = pmf;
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
    s.pdf = pmf / (4.0f * kPi);
    return s;
  }

  const EmissiveTriangle& e = lights.triangles[index - lights.punctual.size()];
  const glm::vec2 b = square_to_triangle(u);
  const glm::vec3 q = e.p0 + b.x * e.e1 + b.y * e.e2;
  const glm::vec3 d = q - p;
  const float dist2 = glm::dot(d, d);
  if (!(dist2 > 0.0f) || e.area <= 0.0f) return LightSample{};
  const float dist = std::sqrt(dist2);
  s.wi = d / dist;
  const float cos_light = -glm::dot(e.front, s.wi);
  if (cos_light <= 0.0f) return LightSample{};  // the back of a one-sided emitter
  s.distance = dist;
  const Mesh& mesh = scene.meshes[e.mesh];
  glm::vec2 uv(0.0f);
  if (!mesh.uvs.empty()) {
    const glm::uvec3 tri = mesh.triangles[e.triangle];
    uv = (1.0f - b.x - b.y) * mesh.uvs[tri.x] + b.x * mesh.uvs[tri.y] + b.y * mesh.uvs[tri.z];
  }
  s.radiance = eval_emission(scene, scene.materials[mesh.material], uv);
  s.pdf = pmf * dist2 / (cos_light * e.area);
  if (!std::isfinite(s.pdf)) return LightSample{};
  return s;
}

float pdf_emissive_triangle(const LightSet& lights, uint32_t mesh, uint32_t triangle, float t, float cos_light) {
  if (lights.empty() || mesh >= lights.first_emitter_of_mesh.size()) return 0.0f;
  const int first = lights.first_emitter_of_mesh[mesh];
  if (first < 0) return 0.0f;
  const size_t index = size_t(first) + triangle;
  const EmissiveTriangle& e = lights.triangles[index];
  if (cos_light <= 0.0f || e.area <= 0.0f) return 0.0f;
  const float pdf = lights.pmf[lights.punctual.size() + index] * t * t / (cos_light * e.area);
  return std::isfinite(pdf) ? pdf : 0.0f;
}

float pdf_environment(const LightSet& lights) {
  if (lights.empty() || !lights.has_environment()) return 0.0f;
  return lights.pmf[lights.environment_index()] / (4.0f * kPi);
}

}  // namespace fdof
