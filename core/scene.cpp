#include "core/scene.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/loaders.h"

namespace fdof {
namespace {

std::string lower_extension(const std::string& path) {
  const size_t slash = path.find_last_of("/\\");
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool finite3(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite2(glm::vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

std::string mesh_label(const Scene& scene, const Mesh& mesh, size_t index) {
  std::string label = scene.path + ": mesh " + std::to_string(index);
  if (!mesh.name.empty()) label += " '" + mesh.name + "'";
  return label;
}

// Twice the triangle's area vector, in double so that tiny float triangles neither
// underflow to a zero normal nor overflow to infinity.
glm::dvec3 area_vector(const Mesh& mesh, const glm::uvec3& t) {
  const glm::dvec3 a(mesh.positions[t.x]);
  const glm::dvec3 b(mesh.positions[t.y]);
  const glm::dvec3 c(mesh.positions[t.z]);
  return glm::cross(b - a, c - a);
}

// Drops bad triangles and unreferenced vertices, fills or repairs normals and uvs.
// Returns false when nothing is left of the mesh.
bool finalize_mesh(const Scene& scene, Mesh& mesh, size_t index) {
  const std::string label = mesh_label(scene, mesh, index);
  const size_t vertex_count = mesh.positions.size();

  if (!mesh.normals.empty() && mesh.normals.size() != vertex_count) {
    warn(label + ": " + std::to_string(mesh.normals.size()) + " normals for " + std::to_string(vertex_count) +
         " vertices; normals regenerated");
    mesh.normals.clear();
  }
  if (!mesh.uvs.empty() && mesh.uvs.size() != vertex_count) {
    warn(label + ": " + std::to_string(mesh.uvs.size()) + " uvs for " + std::to_string(vertex_count) +
         " vertices; uvs ignored");
    mesh.uvs.clear();
  }

  // Triangles: keep the valid ones, in order.
  size_t bad_index = 0, non_finite = 0, zero_area = 0;
  const size_t triangles_in = mesh.triangles.size();
  size_t kept = 0;
  for (size_t i = 0; i < triangles_in; ++i) {
    const glm::uvec3 t = mesh.triangles[i];
    if (t.x >= vertex_count || t.y >= vertex_count || t.z >= vertex_count) {
      ++bad_index;
      continue;
    }
    if (!finite3(mesh.positions[t.x]) || !finite3(mesh.positions[t.y]) || !finite3(mesh.positions[t.z])) {
      ++non_finite;
      continue;
    }
    const glm::dvec3 n = area_vector(mesh, t);
    if (!(glm::dot(n, n) > 0.0)) {
      ++zero_area;
      continue;
    }
    mesh.triangles[kept++] = t;
  }
  mesh.triangles.resize(kept);
  const size_t dropped = bad_index + non_finite + zero_area;
  if (dropped > 0) {
    std::string why;
    auto add = [&why](size_t n, const char* reason) {
      if (n == 0) return;
      if (!why.empty()) why += ", ";
      why += std::to_string(n) + " " + reason;
    };
    add(bad_index, "with vertex indices out of range");
    add(non_finite, "with non-finite positions");
    add(zero_area, "with zero area");
    warn(label + ": dropped " + std::to_string(dropped) + " of " + std::to_string(triangles_in) + " triangles (" +
         why + ")" + (kept == 0 ? "; the mesh is empty and removed" : ""));
  }
  if (kept == 0) return false;

  // Compact away vertices no triangle uses (among them every non-finite one), so that
  // nothing downstream (bounds, BVH) ever sees them.
  std::vector<uint32_t> remap(vertex_count, UINT32_MAX);
  for (const glm::uvec3& t : mesh.triangles) remap[t.x] = remap[t.y] = remap[t.z] = 0;
  uint32_t used = 0;
  for (uint32_t& r : remap) {
    if (r == 0) r = used++;
  }
  if (used != vertex_count) {
    // remap[v] <= v, so moving forward in place never overwrites an unread vertex.
    auto compact = [&remap, used](auto& attribute) {
      if (attribute.empty()) return;
      for (size_t v = 0; v < remap.size(); ++v) {
        if (remap[v] != UINT32_MAX) attribute[remap[v]] = attribute[v];
      }
      attribute.resize(used);
    };
    compact(mesh.positions);
    compact(mesh.normals);
    compact(mesh.uvs);
    for (glm::uvec3& t : mesh.triangles) t = glm::uvec3(remap[t.x], remap[t.y], remap[t.z]);
  }
  const size_t n = mesh.positions.size();

  // Normals: area-weighted vertex normals, needed when absent or to repair bad ones.
  auto generate = [&mesh, n]() {
    std::vector<glm::dvec3> sum(n, glm::dvec3(0.0));
    std::vector<glm::dvec3> face(n, glm::dvec3(0.0));
    for (const glm::uvec3& t : mesh.triangles) {
      const glm::dvec3 a = area_vector(mesh, t);  // |a| = 2 * area: the weighting
      for (uint32_t v : {t.x, t.y, t.z}) {
        sum[v] += a;
        if (face[v] == glm::dvec3(0.0)) face[v] = glm::normalize(a);
      }
    }
    std::vector<glm::vec3> out(n);
    for (size_t v = 0; v < n; ++v) {
      const double len2 = glm::dot(sum[v], sum[v]);
      // Opposite faces can cancel exactly (a folded sheet): fall back to the face normal.
      out[v] = glm::vec3(len2 > 1e-300 ? sum[v] / std::sqrt(len2) : face[v]);
    }
    return out;
  };
  if (mesh.normals.empty()) {
    mesh.normals = generate();
  } else {
    size_t bad = 0;
    for (const glm::vec3& nv : mesh.normals) {
      if (!finite3(nv) || !(glm::dot(glm::dvec3(nv), glm::dvec3(nv)) > 0.0)) ++bad;
    }
    if (bad > 0) {
      const std::vector<glm::vec3> generated = generate();
      for (size_t v = 0; v < n; ++v) {
        const glm::vec3 nv = mesh.normals[v];
        if (!finite3(nv) || !(glm::dot(glm::dvec3(nv), glm::dvec3(nv)) > 0.0)) mesh.normals[v] = generated[v];
      }
      warn(label + ": " + std::to_string(bad) + " non-finite or zero normals replaced by generated normals");
    }
    for (glm::vec3& nv : mesh.normals) nv = glm::vec3(glm::normalize(glm::dvec3(nv)));
  }

  if (!mesh.uvs.empty()) {
    size_t bad = 0;
    for (glm::vec2& uv : mesh.uvs) {
      if (!finite2(uv)) {
        uv = glm::vec2(0.0f);
        ++bad;
      }
    }
    if (bad > 0) warn(label + ": " + std::to_string(bad) + " non-finite texture coordinates replaced by (0,0)");
  }
  return true;
}

}  // namespace

Material make_default_material() {
  Material m;
  m.name = "default";
  // specular_glossy with Ks = 0 has no specular lobe at all: a pure Lambertian.
  m.model = MaterialModel::specular_glossy;
  m.base_color = glm::vec3(0.8f);
  m.specular_color = glm::vec3(0.0f);
  m.metallic = 0.0f;
  m.roughness = 1.0f;
  return m;
}

std::string parent_folder(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return "";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string join_path(const std::string& folder, const std::string& relative) {
  if (relative.empty()) return folder;
  if (relative[0] == '/' || folder.empty()) return relative;
  std::string r = relative;
  while (r.size() > 2 && r[0] == '.' && r[1] == '/') r = r.substr(2);
  if (folder.back() == '/') return folder + r;
  return folder + "/" + r;
}

Scene load_scene(const std::string& path) {
  const std::string ext = lower_extension(path);
  Scene scene;
  if (ext == ".gltf" || ext == ".glb") {
    scene = load_gltf(path);
  } else if (ext == ".obj") {
    scene = load_obj(path);
  } else {
    throw InputError(path, "", "unknown scene format '" + ext + "' (expected .gltf, .glb or .obj)");
  }
  scene.path = path;
  finalize_scene(scene);
  return scene;
}

void finalize_scene(Scene& scene) {
  if (scene.materials.empty()) scene.materials.push_back(make_default_material());
  const int material_count = int(scene.materials.size());

  std::vector<Mesh> kept;
  kept.reserve(scene.meshes.size());
  for (size_t i = 0; i < scene.meshes.size(); ++i) {
    Mesh& mesh = scene.meshes[i];
    if (mesh.material < 0 || mesh.material >= material_count) {
      warn(mesh_label(scene, mesh, i) + ": material index " + std::to_string(mesh.material) +
           " out of range; clamped");
      mesh.material = std::clamp(mesh.material, 0, material_count - 1);
    }
    if (finalize_mesh(scene, mesh, i)) kept.push_back(std::move(mesh));
  }
  scene.meshes = std::move(kept);

  // A scene with nothing that lights it would render black. Emission that comes only
  // through an emissive texture (glow decals such as the DamagedHelmet's) is not counted
  // as lighting the scene: such scenes are meant to be seen under an environment.
  bool lit = !scene.lights.empty();
  for (const Mesh& mesh : scene.meshes) {
    const Material& m = scene.materials[mesh.material];
    if (material_is_emissive(scene, m) && m.emissive_texture < 0) lit = true;
  }
  const bool has_environment = scene.environment.x > 0.0f || scene.environment.y > 0.0f || scene.environment.z > 0.0f;
  if (!lit && !has_environment) {
    scene.environment = glm::vec3(kDefaultEnvironmentRadiance);
    scene.default_environment = true;
  }
}

Bounds scene_bounds(const Scene& scene) {
  Bounds b;
  for (const Mesh& mesh : scene.meshes) {
    for (const glm::vec3& p : mesh.positions) {
      if (finite3(p)) b.extend(p);
    }
  }
  return b;
}

bool material_is_emissive(const Scene& scene, const Material& material) {
  (void)scene;
  const glm::vec3 e = material.emissive_factor * material.emissive_strength;
  return e.x > 0.0f || e.y > 0.0f || e.z > 0.0f;
}

}  // namespace fdof
