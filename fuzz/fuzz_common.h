// Shared by the fuzz targets: warnings are dropped (the loaders print many on hostile input),
// and a loaded scene is checked against what the renderer relies on after finalize_scene.
#pragma once
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "core/scene.h"

namespace fdof::fuzz {

inline void drop_warning(const std::string&) {}

[[noreturn]] inline void violated(const char* what) {
  std::fprintf(stderr, "fdof fuzz: scene invariant violated: %s\n", what);
  std::abort();
}

inline bool finite3(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The promises of core/scene.h after load_scene: every index in range, every attribute finite.
inline void check_scene(const Scene& s) {
  if (s.materials.empty()) violated("no material");
  for (const Mesh& m : s.meshes) {
    if (m.triangles.empty()) violated("empty mesh kept");
    if (m.normals.size() != m.positions.size()) violated("normal count");
    if (!m.uvs.empty() && m.uvs.size() != m.positions.size()) violated("uv count");
    if (m.material < 0 || size_t(m.material) >= s.materials.size()) violated("material index");
    for (const glm::uvec3& t : m.triangles)
      if (t.x >= m.positions.size() || t.y >= m.positions.size() || t.z >= m.positions.size()) violated("vertex index");
    for (const glm::vec3& p : m.positions)
      if (!finite3(p)) violated("non-finite position");
    for (const glm::vec3& n : m.normals)
      if (!finite3(n) || std::abs(glm::length(n) - 1.0f) > 1e-3f) violated("normal not unit");
    for (const glm::vec2& uv : m.uvs)
      if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) violated("non-finite uv");
  }
  for (const Material& m : s.materials) {
    for (int t : {m.base_color_texture, m.metallic_roughness_texture, m.normal_texture, m.emissive_texture})
      if (t < -1 || (t >= 0 && size_t(t) >= s.textures.size())) violated("texture index");
    if (!finite3(m.base_color) || !finite3(m.emissive_factor * m.emissive_strength) || !std::isfinite(m.metallic) ||
        !std::isfinite(m.roughness) || !std::isfinite(m.normal_scale))
      violated("non-finite material factor");
  }
  for (const Texture& t : s.textures) {
    if (t.width <= 0 || t.height <= 0 || texture_texel_count(t) < size_t(t.width) * size_t(t.height))
      violated("texture size");
  }
  for (const PunctualLight& l : s.lights)
    if (!finite3(l.position) || !finite3(l.direction) || !finite3(l.color * l.intensity)) violated("light");
  for (const SceneCamera& c : s.cameras) {
    for (int k = 0; k < 4; ++k)
      if (!finite3(glm::vec3(c.camera_to_world[k]))) violated("camera transform");
    if (!(c.yfov > 0.0f && c.yfov < 3.1416f)) violated("camera yfov");
  }
  if (!finite3(s.environment)) violated("environment");
}

}  // namespace fdof::fuzz
