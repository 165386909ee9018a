#include "core/scene.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

// Embree refuses rays whose origin or direction exceeds about 1.8e18 (FLT_LARGE) and asserts;
// coordinates far below that keep every ray the camera and the integrator make valid. 1e15 m
// is already far beyond any scene that float precision can render.
constexpr float kMaxCoordinate = 1e15f;
// Radiance and intensities above this would overflow float once multiplied by a BSDF, a
// cosine and an inverse square distance; no real scene comes near it.
constexpr float kMaxRadiance = 1e20f;

bool in_range3(glm::vec3 v) {
  return finite3(v) && std::abs(v.x) <= kMaxCoordinate && std::abs(v.y) <= kMaxCoordinate &&
         std::abs(v.z) <= kMaxCoordinate;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string vec_text(glm::vec3 v) { return "(" + number(v.x) + ", " + number(v.y) + ", " + number(v.z) + ")"; }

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
  size_t bad_index = 0, non_finite = 0, far_away = 0, zero_area = 0;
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
    if (!in_range3(mesh.positions[t.x]) || !in_range3(mesh.positions[t.y]) || !in_range3(mesh.positions[t.z])) {
      ++far_away;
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
  const size_t dropped = bad_index + non_finite + far_away + zero_area;
  if (dropped > 0) {
    std::string why;
    auto add = [&why](size_t n, const char* reason) {
      if (n == 0) return;
      if (!why.empty()) why += ", ";
      why += std::to_string(n) + " " + reason;
    };
    add(bad_index, "with vertex indices out of range");
    add(non_finite, "with non-finite positions");
    add(far_away, "with positions beyond 1e15 m");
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

// Joins the repairs made to one item into a single warning.
struct Repairs {
  std::string text;
  void add(const std::string& what) { text += (text.empty() ? "" : "; ") + what; }
  void flush(const std::string& label) const {
    if (!text.empty()) warn(label + ": " + text);
  }
};

void sanitize_colour(glm::vec3& c, const char* what, glm::vec3 fallback, float max, Repairs& r) {
  if (!finite3(c)) {
    r.add(std::string(what) + " " + vec_text(c) + " is not finite; using " + vec_text(fallback));
    c = fallback;
  } else if (glm::any(glm::lessThan(c, glm::vec3(0.0f))) || glm::any(glm::greaterThan(c, glm::vec3(max)))) {
    const glm::vec3 clamped = glm::clamp(c, glm::vec3(0.0f), glm::vec3(max));
    r.add(std::string(what) + " " + vec_text(c) + " is outside [0, " + number(max) + "]; clamped to " + vec_text(clamped));
    c = clamped;
  }
}

void sanitize_scalar(float& v, const char* what, float fallback, float lo, float hi, Repairs& r) {
  if (!std::isfinite(v)) {
    r.add(std::string(what) + " " + number(v) + " is not finite; using " + number(fallback));
    v = fallback;
  } else if (v < lo || v > hi) {
    const float clamped = std::clamp(v, lo, hi);
    r.add(std::string(what) + " " + number(v) + " is outside [" + number(lo) + ", " + number(hi) + "]; clamped to " +
          number(clamped));
    v = clamped;
  }
}

void sanitize_texture_index(int& index, const char* what, size_t texture_count, Repairs& r) {
  if (index < -1 || (index >= 0 && size_t(index) >= texture_count)) {
    r.add(std::string(what) + " " + std::to_string(index) + " does not exist; ignored");
    index = -1;
  }
}

// Materials straight from a file may hold NaN, infinities or negative factors (a glTF number
// like 1e39 becomes +inf as a float; MTL values are unchecked): each would turn every pixel
// that sees it into NaN or infinity.
void sanitize_material(const Scene& scene, Material& m, size_t index) {
  Repairs r;
  // Colours above 1 are left alone: the BSDF clamps them (core/material.cpp), and the shipped
  // kitchen tints a material to 1.1 on purpose. Negative and non-finite ones are errors.
  sanitize_colour(m.base_color, "base colour", glm::vec3(0.8f), kMaxRadiance, r);
  sanitize_colour(m.specular_color, "specular colour", glm::vec3(0.0f), kMaxRadiance, r);
  sanitize_scalar(m.metallic, "metallic", 0.0f, 0.0f, 1.0f, r);
  sanitize_scalar(m.roughness, "roughness", 1.0f, 0.0f, 1.0f, r);
  if (std::isnan(m.phong_exponent)) m.phong_exponent = -1.0f;  // reported as out of range below
  sanitize_scalar(m.phong_exponent, "specular exponent", 0.0f, 0.0f, 1e6f, r);
  sanitize_scalar(m.normal_scale, "normal scale", 1.0f, -1e6f, 1e6f, r);
  sanitize_scalar(m.emissive_strength, "emissive strength", 1.0f, 0.0f, kMaxRadiance, r);
  sanitize_colour(m.emissive_factor, "emissive factor", glm::vec3(0.0f), kMaxRadiance / std::max(1.0f, m.emissive_strength), r);
  sanitize_texture_index(m.base_color_texture, "base colour texture", scene.textures.size(), r);
  sanitize_texture_index(m.metallic_roughness_texture, "metallic-roughness texture", scene.textures.size(), r);
  sanitize_texture_index(m.normal_texture, "normal texture", scene.textures.size(), r);
  sanitize_texture_index(m.emissive_texture, "emissive texture", scene.textures.size(), r);
  r.flush(scene.path + ": material " + std::to_string(index) + " '" + m.name + "'");
}

// Textures the renderer can index: the texel array must cover width x height (the analysis
// reads texels directly), and float texels must be finite.
void sanitize_texture(const Scene& scene, Texture& t, size_t index) {
  const std::string label = scene.path + ": texture " + std::to_string(index) + " '" + t.name + "'";
  const size_t count = texture_texel_count(t);
  if (t.width <= 0 || t.height <= 0 || count < size_t(t.width) * size_t(t.height)) {
    warn(label + ": " + std::to_string(count) + " texels for " + std::to_string(t.width) + "x" +
         std::to_string(t.height) + "; using a fallback texture");
    const std::string name = t.name;
    t = make_fallback_texture(name);
    return;
  }
  if (!t.texels8.empty()) return;  // bytes are always finite
  size_t bad = 0;
  for (glm::vec4& texel : t.texels) {
    if (!(std::isfinite(texel.x) && std::isfinite(texel.y) && std::isfinite(texel.z) && std::isfinite(texel.w))) {
      texel = glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
      ++bad;
    }
  }
  if (bad > 0) warn(label + ": " + std::to_string(bad) + " non-finite texels replaced by black");
}

// Returns false when the light cannot be used at all.
bool sanitize_light(const Scene& scene, PunctualLight& l, size_t index) {
  const std::string label = scene.path + ": light " + std::to_string(index) + " '" + l.name + "'";
  if (!in_range3(l.position)) {
    warn(label + ": position " + vec_text(l.position) + " is not finite or beyond 1e15 m; the light is ignored");
    return false;
  }
  if (!(std::isfinite(l.intensity) && l.intensity >= 0.0f && l.intensity <= kMaxRadiance)) {
    warn(label + ": intensity " + number(l.intensity) + " is not in [0, 1e20]; the light is ignored");
    return false;
  }
  Repairs r;
  sanitize_colour(l.color, "colour", glm::vec3(1.0f), kMaxRadiance, r);
  const float len = glm::length(l.direction);
  if (!(finite3(l.direction) && std::isfinite(len) && len > 0.0f)) {
    r.add("direction " + vec_text(l.direction) + " is not a usable direction; using (0, 0, -1)");
    l.direction = glm::vec3(0.0f, 0.0f, -1.0f);
  } else {
    l.direction /= len;
  }
  if (!(std::isfinite(l.range) && l.range >= 0.0f)) {
    r.add("range " + number(l.range) + " is not a distance >= 0; using infinite range");
    l.range = 0.0f;
  }
  if (l.type == LightType::spot) {
    const float half_pi = 1.5707963f;
    if (!(l.outer_cone_angle > 0.0f && l.outer_cone_angle <= half_pi) ||
        !(l.inner_cone_angle >= 0.0f && l.inner_cone_angle < l.outer_cone_angle)) {
      r.add("cone angles (inner " + number(l.inner_cone_angle) + ", outer " + number(l.outer_cone_angle) +
            ") are not 0 <= inner < outer <= pi/2; using 0 and pi/4");
      l.inner_cone_angle = 0.0f;
      l.outer_cone_angle = 0.7853982f;
    }
  }
  r.flush(label);
  return true;
}

// Returns false when the camera cannot be used at all.
bool sanitize_camera(const Scene& scene, SceneCamera& c, size_t index) {
  const std::string label = scene.path + ": camera " + std::to_string(index) + " '" + c.name + "'";
  bool finite_matrix = true;
  for (int k = 0; k < 4; ++k) finite_matrix = finite_matrix && finite3(glm::vec3(c.camera_to_world[k]));
  if (!finite_matrix || !in_range3(glm::vec3(c.camera_to_world[3]))) {
    warn(label + ": its transform is not finite or places it beyond 1e15 m; the camera is ignored");
    return false;
  }
  Repairs r;
  const SceneCamera defaults;
  if (!(std::isfinite(c.yfov) && c.yfov > 0.0f && c.yfov < 3.1415f)) {
    r.add("yfov " + number(c.yfov) + " is not in (0, pi); using " + number(defaults.yfov));
    c.yfov = defaults.yfov;
  }
  if (!(std::isfinite(c.aspect_ratio) && c.aspect_ratio >= 0.0f)) {
    r.add("aspect ratio " + number(c.aspect_ratio) + " is invalid; taken from the image");
    c.aspect_ratio = 0.0f;
  }
  if (!(std::isfinite(c.znear) && c.znear > 0.0f)) {
    r.add("znear " + number(c.znear) + " is not > 0; using " + number(defaults.znear));
    c.znear = defaults.znear;
  }
  if (!(std::isfinite(c.zfar) && c.zfar >= 0.0f)) {
    r.add("zfar " + number(c.zfar) + " is invalid; using infinity");
    c.zfar = 0.0f;
  }
  if (!(std::isfinite(c.focus_distance) && c.focus_distance >= 0.0f && c.focus_distance <= kMaxCoordinate)) {
    r.add("focus distance " + number(c.focus_distance) + " is invalid; using autofocus");
    c.focus_distance = 0.0f;
  }
  if (!(std::isfinite(c.fstop) && c.fstop >= 0.0f)) {
    r.add("f-number " + number(c.fstop) + " is invalid; using the default");
    c.fstop = 0.0f;
  }
  r.flush(label);
  return true;
}

}  // namespace

bool read_input_file(const std::string& path, std::size_t max_bytes, std::vector<std::uint8_t>& out, std::string& why) {
  out.clear();
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) {
    why = "no such file";
    return false;
  }
  if (!std::filesystem::is_regular_file(st)) {
    why = "not a regular file";
    return false;
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    why = "cannot read the file (" + ec.message() + ")";
    return false;
  }
  if (size > max_bytes) {
    why = "file of " + std::to_string(size) + " bytes is larger than the limit of " + std::to_string(max_bytes);
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    why = "cannot open the file";
    return false;
  }
  try {
    out.resize(size_t(size));
  } catch (const std::bad_alloc&) {
    why = "not enough memory for " + std::to_string(size) + " bytes";
    return false;
  }
  if (size > 0) in.read(reinterpret_cast<char*>(out.data()), std::streamsize(size));
  if (size_t(in.gcount()) != size_t(size) && size > 0) {
    why = "read error (the file changed while it was read?)";
    out.clear();
    return false;
  }
  return true;
}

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
  if (path.empty()) throw InputError("SCENE", "", "the scene's path is empty");
  const std::string ext = lower_extension(path);
  Scene scene;
  if (ext == ".gltf" || ext == ".glb") {
    scene = load_gltf(path);
  } else if (ext == ".obj") {
    scene = load_obj(path);
  } else {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      // The scene files in it, so that the user can pick one.
      std::vector<std::string> scenes;
      for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
        const std::string name = entry.path().filename().string(), e = lower_extension(name);
        if (e == ".gltf" || e == ".glb" || e == ".obj") scenes.push_back(name);
      }
      std::sort(scenes.begin(), scenes.end());
      std::string held;
      for (size_t i = 0; i < scenes.size() && i < 4; ++i) held += (i ? ", " : "") + scenes[i];
      if (scenes.size() > 4) held += ", ...";
      throw InputError(path, "", "is a folder, not a scene file (.gltf, .glb or .obj)" +
                                     (held.empty() ? std::string("; it holds none") : "; it holds " + held));
    }
    throw InputError(path, "", ext.empty() ? std::string("has no file extension (expected .gltf, .glb or .obj)")
                                           : "unknown scene format '" + ext + "' (expected .gltf, .glb or .obj)");
  }
  scene.path = path;
  finalize_scene(scene);
  if (scene.meshes.empty()) warn(path + ": the scene has no renderable triangles");
  return scene;
}

void finalize_scene(Scene& scene) {
  if (scene.materials.empty()) scene.materials.push_back(make_default_material());
  const int material_count = int(scene.materials.size());
  for (size_t i = 0; i < scene.textures.size(); ++i) sanitize_texture(scene, scene.textures[i], i);
  for (size_t i = 0; i < scene.materials.size(); ++i) sanitize_material(scene, scene.materials[i], i);
  {
    std::vector<PunctualLight> lights;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
      if (sanitize_light(scene, scene.lights[i], i)) lights.push_back(std::move(scene.lights[i]));
    }
    scene.lights = std::move(lights);
    std::vector<SceneCamera> cameras;
    for (size_t i = 0; i < scene.cameras.size(); ++i) {
      if (sanitize_camera(scene, scene.cameras[i], i)) cameras.push_back(std::move(scene.cameras[i]));
    }
    scene.cameras = std::move(cameras);
  }
  if (!finite3(scene.environment) || glm::any(glm::lessThan(scene.environment, glm::vec3(0.0f))) ||
      glm::any(glm::greaterThan(scene.environment, glm::vec3(kMaxRadiance)))) {
    warn(scene.path + ": environment radiance " + vec_text(scene.environment) + " is not in [0, 1e20]; using none");
    scene.environment = glm::vec3(0.0f);
  }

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
