// From user settings to a camera: which scene camera, the image size, focus and aperture.
// Shared by the command line and the viewer so both resolve defaults the same way.
#pragma once
#include <optional>
#include <string>

#include "core/camera.h"
#include "core/integrator.h"
#include "core/scene.h"

namespace fdof {

// f-number used when neither the flags nor the scene's camera extras give one.
constexpr float kDefaultFstop = 2.8f;

struct CameraSettings {
  std::string camera;              // name or index into Scene::cameras; empty = the first
  int width = 0;                   // pixels; 0 = 640
  int height = 0;                  // pixels; 0 = from the camera's aspect ratio (else 480)
  std::optional<float> focus;      // metres along the view axis; default: scene extras, else autofocus
  std::optional<glm::vec2> focus_at;  // focus on the surface seen at this pixel
  std::optional<float> fstop;      // f-number; A = F / N
  std::optional<float> aperture;   // metres, overrides fstop
  int blades = 0;                  // 0 = disk
  float blade_rotation = 0.0f;     // degrees
};

// The scene camera chosen by `settings.camera`, or a default one that frames the scene's bounds
// (yfov 40 degrees, looking down -Z at the centre of the bounds from in front of them).
// Throws InputError("--camera", ...) for an unknown name or index.
SceneCamera select_scene_camera(const Scene& scene, const std::string& camera);
SceneCamera make_default_camera(const Scene& scene);

struct ResolvedCamera {
  Camera camera;
  SceneCamera scene_camera;
  LensSettings lens;
  float fstop = 0.0f;   // the f-number the aperture corresponds to (0 for a pinhole)
  bool autofocused = false;
};
// Validates the settings (InputError naming the flag) and resolves focus and aperture.
ResolvedCamera resolve_camera(const Scene& scene, const SceneContext& context, const CameraSettings& settings);

// Depth along the view axis of the surface seen through the lens centre at a pixel, or
// std::nullopt if the ray escapes.
std::optional<float> depth_at_pixel(const SceneContext& context, const Camera& camera, glm::vec2 pixel);

}  // namespace fdof
