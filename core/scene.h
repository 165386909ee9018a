// The scene as the renderer sees it: world-space triangle meshes, materials, textures,
// punctual lights, cameras and an environment. Loaders fill it; nothing here knows glTF or OBJ.
// Units: metres, radians, radiometric quantities in the scene's own scale (see docs/scenes.md).
#pragma once
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "core/texture.h"

namespace fdof {

// Which parametrisation a material came with. Both evaluate to the same BSDF (core/material.h).
enum class MaterialModel {
  metallic_roughness,  // glTF 2.0 core
  specular_glossy,     // OBJ/MTL: Kd diffuse, Ks specular colour, Ns Phong exponent
};

struct Material {
  std::string name;
  MaterialModel model = MaterialModel::metallic_roughness;
  // metallic_roughness (glTF): base colour is linear RGB, alpha unused (opaque renderer).
  glm::vec3 base_color{0.8f};
  int base_color_texture = -1;          // index into Scene::textures, sRGB-decoded at load
  float metallic = 0.0f;                // [0,1]
  float roughness = 1.0f;               // perceptual roughness [0,1]; GGX alpha = roughness^2
  int metallic_roughness_texture = -1;  // linear; G = roughness, B = metallic (glTF)
  int normal_texture = -1;              // linear, tangent-space, [0,1] -> [-1,1]
  float normal_scale = 1.0f;
  // specular_glossy (OBJ): diffuse colour is base_color (map_Kd -> base_color_texture).
  glm::vec3 specular_color{0.0f};  // Ks
  float phong_exponent = 0.0f;     // Ns; roughness derived by material.cpp
  // Emission, both models: radiance = emissive_factor * emissive_strength * texture.
  glm::vec3 emissive_factor{0.0f};
  float emissive_strength = 1.0f;  // KHR_materials_emissive_strength
  int emissive_texture = -1;       // sRGB-decoded at load
  bool double_sided = true;        // informational; the renderer shades both sides
};

struct Mesh {
  std::string name;
  std::vector<glm::vec3> positions;  // world space
  std::vector<glm::vec3> normals;    // world space, unit; same count as positions (generated if absent)
  std::vector<glm::vec2> uvs;        // TEXCOORD_0, empty if absent
  std::vector<glm::uvec3> triangles; // indices into the vertex arrays
  int material = 0;                  // index into Scene::materials (always valid)
};

enum class LightType { point, spot, directional };

// KHR_lights_punctual. Intensity in candela (point, spot) or lux (directional), used as
// radiometric W/sr and W/m^2 (no 683 lm/W factor; see docs/scenes.md).
struct PunctualLight {
  std::string name;
  LightType type = LightType::point;
  glm::vec3 position{0.0f};          // world space (point, spot)
  glm::vec3 direction{0, 0, -1};     // world space, unit, the direction the light travels
  glm::vec3 color{1.0f};
  float intensity = 1.0f;
  float range = 0.0f;                // 0 = infinite
  float inner_cone_angle = 0.0f;     // radians (spot)
  float outer_cone_angle = 0.7853982f;
};

struct SceneCamera {
  std::string name;
  glm::mat4 camera_to_world{1.0f};  // rigid: looks down local -Z, +Y up (glTF)
  float yfov = 0.6911504f;          // radians, vertical field of view (default 39.6 degrees)
  float aspect_ratio = 0.0f;        // width / height; 0 = take it from the image size
  float znear = 0.01f;
  float zfar = 0.0f;                // 0 = infinite
  // Optional scene-supplied lens defaults (camera extras "fdof": {"focus_distance", "fstop"}).
  float focus_distance = 0.0f;      // metres; 0 = autofocus on the image centre
  float fstop = 0.0f;               // 0 = use the renderer's default
};

struct Bounds {
  glm::vec3 min{1e30f};
  glm::vec3 max{-1e30f};
  bool empty() const { return min.x > max.x; }
  void extend(glm::vec3 p) { min = glm::min(min, p); max = glm::max(max, p); }
};

struct Scene {
  std::string path;
  std::vector<Mesh> meshes;
  std::vector<Material> materials;  // never empty after loading: a default grey is added
  std::vector<Texture> textures;
  std::vector<PunctualLight> lights;
  std::vector<SceneCamera> cameras;
  // Uniform environment radiance seen by rays that leave the scene.
  glm::vec3 environment{0.0f};
  bool default_environment = false;  // true when the loader added it (no lights, no emitters)
};

// Loads .gltf, .glb or .obj (by extension). Throws InputError naming the file, the item and
// the reason. Warnings (missing texture, missing MTL, degenerate triangles) go to fdof::warn.
// After loading, finalize_scene() has run.
Scene load_scene(const std::string& path);

// Shared post-processing every loader calls: ensures a default material, generates missing
// normals, drops triangles with non-finite or out-of-range data (with a warning), and adds
// the default environment (uniform radiance kDefaultEnvironmentRadiance) when the scene
// has no punctual light and no emissive material.
void finalize_scene(Scene& scene);
constexpr float kDefaultEnvironmentRadiance = 1.0f;

Bounds scene_bounds(const Scene& scene);
bool material_is_emissive(const Scene& scene, const Material& material);

}  // namespace fdof
