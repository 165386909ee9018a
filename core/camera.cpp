#include "core/camera.h"

#include <algorithm>
#include <cmath>

#include "core/sampling.h"

namespace fdof {

float focal_length_from_yfov(float yfov_radians) {
  constexpr float kHalfSensorHeight = 0.012f;  // metres (a 24 mm sensor height)
  return kHalfSensorHeight / std::tan(0.5f * yfov_radians);
}

float aperture_from_fstop(float yfov_radians, float fstop) { return focal_length_from_yfov(yfov_radians) / fstop; }

Camera make_camera(const SceneCamera& scene_camera, int width, int height, const LensSettings& lens) {
  Camera camera;
  camera.origin = glm::vec3(scene_camera.camera_to_world[3]);
  camera.rotation = glm::mat3(scene_camera.camera_to_world);
  camera.width = width;
  camera.height = height;
  camera.yfov = scene_camera.yfov;
  camera.tan_half_y = std::tan(0.5f * scene_camera.yfov);
  camera.tan_half_x = camera.tan_half_y * float(width) / float(height);
  camera.focus_distance = valid_focus_distance(lens.focus_distance);
  camera.aperture_radius = 0.5f * valid_aperture_diameter(lens.aperture_diameter);
  camera.blades = lens.blades;
  camera.blade_rotation = glm::radians(lens.blade_rotation);
  camera.znear = 0.0f;
  return camera;
}

float valid_focus_distance(float focus_m) {
  if (std::isnan(focus_m)) return kMaxFocusDistance;
  return std::clamp(focus_m, kMinFocusDistance, kMaxFocusDistance);
}

float valid_aperture_diameter(float aperture_m) {
  if (!(aperture_m > 0.0f)) return 0.0f;  // NaN too
  return std::min(aperture_m, kMaxApertureDiameter);
}

Ray generate_camera_ray(const Camera& camera, glm::vec2 film, glm::vec2 lens) {
  // Direction of the pinhole ray through the film point, scaled so that its z is -1: it meets
  // the focal plane at focus_distance times this vector.
  const float x = (2.0f * film.x / float(camera.width) - 1.0f) * camera.tan_half_x;
  const float y = (1.0f - 2.0f * film.y / float(camera.height)) * camera.tan_half_y;
  glm::vec3 origin_cam(0.0f);
  const glm::vec3 pinhole_dir(x, y, -1.0f);
  glm::vec3 dir_cam = pinhole_dir;
  if (camera.aperture_radius > 0.0f && std::isfinite(camera.aperture_radius)) {
    const glm::vec2 on_lens = camera.aperture_radius * square_to_aperture(lens, camera.blades, camera.blade_rotation);
    origin_cam = glm::vec3(on_lens, 0.0f);
    // The focal point minus the lens point, over focus_distance when that is at least 1 m and
    // times it otherwise: neither form loses precision where it is used, and the second stays
    // finite for a tiny focus (before, fdof render --focus 1e-39 --aperture 1, a denormal that
    // flush-to-zero makes 0, divided by it: a NaN direction, on which Embree aborted the
    // process). A focus that is not a distance (0, negative, NaN) is taken as at infinity.
    const float f = camera.focus_distance;
    if (f >= 1.0f) {
      dir_cam -= glm::vec3(on_lens / f, 0.0f);
    } else if (f > 0.0f) {
      dir_cam = pinhole_dir * f - glm::vec3(on_lens, 0.0f);
    }
  }
  // Far from 1, normalised after division by the largest component, so that its square neither
  // overflows nor underflows; a vanishing direction (the lens centre at a focus of ~0) is the
  // pinhole's.
  const float m = std::max(std::max(std::abs(dir_cam.x), std::abs(dir_cam.y)), std::abs(dir_cam.z));
  if (!(m > 1e-15f && m < 1e15f)) dir_cam = m > 0.0f && std::isfinite(m) ? dir_cam / m : pinhole_dir;
  Ray ray;
  ray.origin = camera.origin + camera.rotation * origin_cam;
  ray.direction = glm::normalize(camera.rotation * dir_cam);
  ray.tmin = 0.0f;
  return ray;
}

float pixels_per_radian(const Camera& camera) { return 0.5f * float(camera.height) / camera.tan_half_y; }

float coc_diameter_pixels(const Camera& camera, float depth) {
  if (camera.aperture_radius <= 0.0f || !(depth > 0.0f)) return 0.0f;
  const double a = 2.0 * double(camera.aperture_radius);
  const double zf = valid_focus_distance(camera.focus_distance);
  const double z = depth;
  // In double, then capped: a focus near the smallest float overflows a float's diameter.
  const double c = a * std::abs(z - zf) / (z * zf) * double(pixels_per_radian(camera));
  return std::isnan(c) ? 0.0f : float(std::min(c, 3.0e38));
}

float view_depth(const Camera& camera, glm::vec3 p) {
  const glm::vec3 axis = camera.rotation * glm::vec3(0, 0, -1);
  return glm::dot(p - camera.origin, axis);
}

}  // namespace fdof
