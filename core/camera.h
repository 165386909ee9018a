// Thin-lens camera. The lens sits at the camera origin; the plane in focus is parallel to the
// sensor at focus_distance metres along the view axis (-Z in camera space). The field of view
// is fixed by yfov whatever the focus (no focus breathing), so the image of the focal plane
// is the pinhole image.
#pragma once
#include <glm/glm.hpp>

#include "core/scene.h"

namespace fdof {

// Focal length of a camera with a 24 mm sensor height: F = 12 mm / tan(yfov / 2), in metres.
float focal_length_from_yfov(float yfov_radians);
// Aperture diameter in metres from an f-number: A = F / N.
float aperture_from_fstop(float yfov_radians, float fstop);

// Lens settings shared by the command line and the viewer.
struct LensSettings {
  float focus_distance = 0.0f;     // metres along the view axis; must be > 0 once resolved
  float aperture_diameter = 0.0f;  // metres; 0 = pinhole
  int blades = 0;                  // 0 = disk, >= 3 = regular polygon
  float blade_rotation = 0.0f;     // degrees
};

struct Camera {
  glm::vec3 origin{0.0f};
  glm::mat3 rotation{1.0f};  // camera-to-world rotation
  int width = 640;
  int height = 480;
  float yfov = 0.6911504f;   // radians
  float tan_half_x = 0.0f;   // tan of half the horizontal field of view
  float tan_half_y = 0.0f;
  float focus_distance = 1.0f;
  float aperture_radius = 0.0f;  // metres
  int blades = 0;
  float blade_rotation = 0.0f;   // radians
  float znear = 0.0f;            // rays start this far along the view axis (glTF znear)
};

// The lens settings a camera can trace: a focus within the normal floats (a focus of 1e-39 m is
// a denormal that flush-to-zero turns into 0) and an aperture whose lens points stay within the
// scene coordinates' limit (core/scene.cpp, kMaxCoordinate; Embree refuses ray origins past
// 1.8e18). The command line refuses values outside them (core/setup.cpp).
constexpr float kMinFocusDistance = 1.17549435e-38f;  // metres, FLT_MIN
constexpr float kMaxFocusDistance = 3.40282347e38f;   // metres, FLT_MAX
constexpr float kMaxApertureDiameter = 1e15f;         // metres
// The nearest of those to a value out of them: NaN focus = the farthest, NaN aperture = 0.
float valid_focus_distance(float focus_m);
float valid_aperture_diameter(float aperture_m);

// The aspect ratio is the image's (width / height); yfov is kept. Focus and aperture go through
// valid_focus_distance and valid_aperture_diameter.
Camera make_camera(const SceneCamera& scene_camera, int width, int height, const LensSettings& lens);

struct Ray {
  glm::vec3 origin;
  glm::vec3 direction;  // unit
  float tmin = 0.0f;
};

// film: continuous pixel coordinates, (0,0) the top-left corner of pixel (0,0), +x right, +y down.
// lens: a point of the unit square, warped onto the aperture (disk or polygon).
Ray generate_camera_ray(const Camera& camera, glm::vec2 film, glm::vec2 lens);

// Circle-of-confusion diameter on the image, in pixels, of a point at depth z (metres along the
// view axis): c = A |z - z_f| / (z z_f) * H / (2 tan(yfov/2)).
float coc_diameter_pixels(const Camera& camera, float depth);

// Depth along the view axis of a world-space point.
float view_depth(const Camera& camera, glm::vec3 p);

// Pixels per radian at the image centre: H / (2 tan(yfov/2)).
float pixels_per_radian(const Camera& camera);

}  // namespace fdof
