#include "core/setup.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"

namespace fdof {

SceneCamera make_default_camera(const Scene& scene) {
  SceneCamera cam;
  cam.name = "default";
  cam.yfov = glm::radians(40.0f);
  const Bounds b = scene_bounds(scene);
  glm::vec3 centre(0.0f);
  float radius = 1.0f;
  if (!b.empty()) {
    centre = 0.5f * (b.min + b.max);
    radius = std::max(0.5f * glm::length(b.max - b.min), 1e-6f);
  }
  // Far enough back that the bounding sphere fits the vertical field of view.
  const float distance = radius / std::sin(0.5f * cam.yfov) * 1.05f;
  const glm::vec3 eye = centre + glm::vec3(0.0f, 0.0f, distance);
  cam.camera_to_world = glm::inverse(glm::lookAt(eye, centre, glm::vec3(0, 1, 0)));
  cam.znear = distance * 1e-4f;
  return cam;
}

SceneCamera select_scene_camera(const Scene& scene, const std::string& camera) {
  if (camera.empty()) return scene.cameras.empty() ? make_default_camera(scene) : scene.cameras.front();
  for (const SceneCamera& c : scene.cameras)
    if (c.name == camera) return c;
  char* end = nullptr;
  const long index = std::strtol(camera.c_str(), &end, 10);
  if (end && *end == '\0' && index >= 0 && size_t(index) < scene.cameras.size()) return scene.cameras[size_t(index)];
  std::string names;
  for (size_t i = 0; i < scene.cameras.size(); ++i) names += (i ? ", " : "") + std::to_string(i) + " '" + scene.cameras[i].name + "'";
  const size_t n = scene.cameras.size();
  throw InputError("--camera", camera,
                   n == 0 ? "the scene has no camera"
                          : "no such camera; the scene has " + std::to_string(n) + (n == 1 ? " camera" : " cameras") +
                                " (index and name): " + names);
}

std::optional<float> depth_at_pixel(const SceneContext& context, const Camera& camera, glm::vec2 pixel) {
  Camera pinhole = camera;
  pinhole.aperture_radius = 0.0f;
  const Ray ray = generate_camera_ray(pinhole, pixel, glm::vec2(0.5f));
  const Hit hit = context.tracer->intersect(ray.origin, ray.direction, ray.tmin);
  if (!hit.valid()) return std::nullopt;
  const float z = view_depth(camera, ray.origin + hit.t * ray.direction);
  if (!(z > 0.0f) || !std::isfinite(z)) return std::nullopt;
  return z;
}

namespace {
void require(bool ok, const char* flag, const std::string& value, const char* why) {
  if (!ok) throw InputError(flag, value, why);
}
std::string str(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", double(v));
  return buf;
}
}  // namespace

ResolvedCamera resolve_camera(const Scene& scene, const SceneContext& context, const CameraSettings& s) {
  ResolvedCamera out;
  out.scene_camera = select_scene_camera(scene, s.camera);
  const SceneCamera& sc = out.scene_camera;
  require(s.width >= 0 && s.width <= 65536, "--width", std::to_string(s.width), "must be between 1 and 65536 pixels");
  require(s.height >= 0 && s.height <= 65536, "--height", std::to_string(s.height), "must be between 1 and 65536 pixels");
  // A size not given follows the other and the camera's aspect ratio (4:3 where it has none).
  const float aspect = sc.aspect_ratio > 0.0f ? sc.aspect_ratio : 4.0f / 3.0f;
  int width = s.width, height = s.height;
  if (width == 0 && height == 0) width = 640;
  if (width == 0) width = std::clamp(int(std::lround(double(height) * double(aspect))), 1, 65536);
  if (height == 0) height = std::max(1, int(std::lround(float(width) / aspect)));
  // A render keeps a few hundred bytes per pixel (beauty, depth, normals, albedo, the analysis
  // maps, the samples): 2^25 pixels, 8K UHD (7680x4320) and a little more, stay within memory.
  constexpr long long kMaxPixels = 1LL << 25;
  require((long long)width * height <= kMaxPixels, s.height > 0 ? "--height" : "--width",
          std::to_string(width) + "x" + std::to_string(height),
          "gives too many pixels: at most 33554432 (2^25, e.g. 7680x4320)");
  require(std::isfinite(sc.yfov) && sc.yfov > 0.0f && sc.yfov < 3.14159f, "--camera", sc.name,
          "the camera's yfov must be in (0, pi) radians");
  if (s.fstop) require(std::isfinite(*s.fstop) && *s.fstop > 0.0f, "--fstop", str(*s.fstop), "must be a positive f-number");
  // Lens points beyond kMaxApertureDiameter would leave the coordinates Embree traces.
  if (s.fstop && !s.aperture)
    require(aperture_from_fstop(sc.yfov, *s.fstop) <= kMaxApertureDiameter, "--fstop", str(*s.fstop),
            ("must be a positive f-number of at least " + str(focal_length_from_yfov(sc.yfov) / kMaxApertureDiameter) +
             " (an aperture of at most 1e15 metres)").c_str());
  if (s.aperture) require(std::isfinite(*s.aperture) && *s.aperture >= 0.0f && *s.aperture <= kMaxApertureDiameter,
                          "--aperture", str(*s.aperture), "must be a diameter >= 0 metres, at most 1e15");
  if (s.focus) require(std::isfinite(*s.focus) && *s.focus > 0.0f, "--focus", str(*s.focus), "must be a distance > 0 metres");
  if (s.focus) require(*s.focus >= kMinFocusDistance, "--focus", str(*s.focus),
                       "must be a distance > 0 metres of at least 1.2e-38 (the smallest normal float)");
  require(s.blades == 0 || (s.blades >= 3 && s.blades <= 64), "--blades", std::to_string(s.blades),
          "must be 0 (a disk) or 3 to 64");
  require(std::isfinite(s.blade_rotation), "--blade-rotation", str(s.blade_rotation), "must be finite (degrees)");
  if (s.focus_at) {
    const glm::vec2 p = *s.focus_at;
    require(p.x >= 0.0f && p.y >= 0.0f && p.x < float(width) && p.y < float(height), "--focus-at",
            str(p.x) + "," + str(p.y), ("must be a pixel inside the " + std::to_string(width) + "x" + std::to_string(height) + " image").c_str());
  }

  if (s.aperture) {
    out.lens.aperture_diameter = *s.aperture;
    out.fstop = *s.aperture > 0.0f ? focal_length_from_yfov(sc.yfov) / *s.aperture : 0.0f;
  } else {
    out.fstop = s.fstop ? *s.fstop : (sc.fstop > 0.0f ? sc.fstop : kDefaultFstop);
    out.lens.aperture_diameter = aperture_from_fstop(sc.yfov, out.fstop);
  }
  out.lens.blades = s.blades;
  out.lens.blade_rotation = s.blade_rotation;
  out.lens.focus_distance = 1.0f;
  out.camera = make_camera(sc, width, height, out.lens);

  float focus = 0.0f;
  if (s.focus) {
    focus = *s.focus;
  } else {
    std::optional<glm::vec2> at = s.focus_at;
    if (!at && sc.focus_distance > 0.0f) {
      focus = sc.focus_distance;
    } else {
      const glm::vec2 pixel = at ? *at + glm::vec2(0.5f) : glm::vec2(0.5f * float(width), 0.5f * float(height));
      const std::optional<float> z = depth_at_pixel(context, out.camera, pixel);
      if (z) {
        focus = *z;
      } else if (s.focus_at) {
        throw InputError("--focus-at", str(pixel.x - 0.5f) + "," + str(pixel.y - 0.5f), "no surface is seen at that pixel");
      } else {
        // Nothing at the image centre: focus on the middle of the scene.
        const Bounds b = scene_bounds(scene);
        focus = b.empty() ? 1.0f : std::max(view_depth(out.camera, 0.5f * (b.min + b.max)), 1e-3f);
      }
      out.autofocused = true;
    }
  }
  out.lens.focus_distance = valid_focus_distance(focus);
  out.camera.focus_distance = out.lens.focus_distance;
  return out;
}

}  // namespace fdof
