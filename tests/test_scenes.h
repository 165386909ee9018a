// Small scenes built in code, for tests with analytic answers. The camera sits at the origin
// looking down -Z with +Y up unless a test moves it.
#pragma once
#include <memory>
#include <string>

#include "core/integrator.h"
#include "core/scene.h"
#include "core/setup.h"

namespace fdof::testing {

// A rectangle [x0,x1] x [y0,y1] in the plane z = -depth facing the camera (+Z), with uvs
// (0,0) at (x0, y1) top-left and (1,1) at (x1, y0), so that u follows +x and v follows -y.
inline Mesh make_facing_rect(float x0, float x1, float y0, float y1, float depth, int material) {
  Mesh m;
  m.name = "rect";
  m.positions = {{x0, y0, -depth}, {x1, y0, -depth}, {x1, y1, -depth}, {x0, y1, -depth}};
  m.normals.assign(4, glm::vec3(0, 0, 1));
  m.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.material = material;
  return m;
}

// An n x n checker of texels 0 and 1 (top-left texel is 1), nearest filtering, repeat.
inline Texture make_checker_texture(int n) {
  Texture t;
  t.name = "checker";
  t.width = n;
  t.height = n;
  t.mag_filter = TextureFilter::nearest;
  t.min_filter = TextureFilter::nearest;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float v = ((x + y) % 2 == 0) ? 1.0f : 0.0f;
      t.texels.push_back(glm::vec4(v, v, v, 1.0f));
    }
  return t;
}

inline Material make_emitter(glm::vec3 radiance, int emissive_texture = -1) {
  Material m;
  m.name = "emitter";
  m.base_color = glm::vec3(0.0f);
  m.metallic = 0.0f;
  m.roughness = 1.0f;
  m.emissive_factor = radiance;
  m.emissive_texture = emissive_texture;
  return m;
}

inline SceneCamera make_origin_camera(float yfov) {
  SceneCamera c;
  c.name = "test";
  c.yfov = yfov;
  c.camera_to_world = glm::mat4(1.0f);
  return c;
}

// A scene loaded from a file, its context, and its own camera resolved at a size (the scene on
// the heap: the context refers to it).
struct SceneView {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<SceneContext> context;
  Camera camera;
};
inline SceneView load_scene_view(const std::string& path, int width, int height) {
  SceneView v;
  v.scene = std::make_unique<Scene>(load_scene(path));
  v.context = make_scene_context(*v.scene);
  CameraSettings settings;
  settings.width = width;
  settings.height = height;
  v.camera = resolve_camera(*v.scene, *v.context, settings).camera;
  return v;
}

// A built-in scene (assets/scenes/NAME/NAME.gltf) at a size.
inline SceneView builtin_scene_view(const std::string& name, int width, int height) {
  return load_scene_view(std::string(FDOF_SOURCE_DIR) + "/assets/scenes/" + name + "/" + name + ".gltf", width, height);
}

}  // namespace fdof::testing
