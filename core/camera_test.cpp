#include "core/camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/sampling.h"

namespace fdof {
namespace {

SceneCamera camera_with_tan_half(float tan_half_y) {
  SceneCamera c;
  c.yfov = 2.0f * std::atan(tan_half_y);
  return c;
}

TEST(ThinLens, FocalLengthFromFieldOfView) {
  // A 24 mm sensor height behind a 50 mm lens sees tan(yfov/2) = 12 / 50.
  EXPECT_NEAR(focal_length_from_yfov(2.0f * std::atan(12.0f / 50.0f)), 0.050f, 1e-7f);
  // 90 degrees: tan(45) = 1, F = 12 mm.
  EXPECT_NEAR(focal_length_from_yfov(glm::radians(90.0f)), 0.012f, 1e-7f);
}

TEST(ThinLens, ApertureFromFstop) {
  const float yfov = 2.0f * std::atan(12.0f / 50.0f);
  EXPECT_NEAR(aperture_from_fstop(yfov, 2.0f), 0.025f, 1e-7f);
  EXPECT_NEAR(aperture_from_fstop(yfov, 1.4f), 0.050f / 1.4f, 1e-7f);
}

TEST(ThinLens, CircleOfConfusionHandComputed) {
  // tan(yfov/2) = 0.24, H = 480: 1000 pixels per radian. A = 25 mm, focus 2 m, depth 4 m:
  // c = 0.025 * |4 - 2| / (4 * 2) * 1000 = 6.25 px.
  LensSettings lens{2.0f, 0.025f, 0, 0.0f};
  const Camera cam = make_camera(camera_with_tan_half(0.24f), 640, 480, lens);
  EXPECT_NEAR(pixels_per_radian(cam), 1000.0f, 1e-2f);
  EXPECT_NEAR(coc_diameter_pixels(cam, 4.0f), 6.25f, 1e-4f);
  EXPECT_NEAR(coc_diameter_pixels(cam, 1.0f), 0.025f * 1.0f / 2.0f * 1000.0f, 1e-4f);
  EXPECT_FLOAT_EQ(coc_diameter_pixels(cam, 2.0f), 0.0f);
  // Far away the blur tends to A / z_f * pixels per radian.
  EXPECT_NEAR(coc_diameter_pixels(cam, 1e9f), 0.025f / 2.0f * 1000.0f, 1e-3f);
  LensSettings pinhole{2.0f, 0.0f, 0, 0.0f};
  EXPECT_FLOAT_EQ(coc_diameter_pixels(make_camera(camera_with_tan_half(0.24f), 640, 480, pinhole), 4.0f), 0.0f);
}

TEST(ThinLens, RaysOfAFilmPointMeetOnTheFocalPlane) {
  LensSettings lens{3.0f, 0.1f, 0, 0.0f};
  const Camera cam = make_camera(camera_with_tan_half(0.3f), 64, 48, lens);
  const glm::vec2 film(10.25f, 40.5f);
  const Ray centre = generate_camera_ray(cam, film, glm::vec2(0.5f));
  const glm::vec3 focal_point = centre.origin + centre.direction * (3.0f / -centre.direction.z);
  for (uint32_t i = 0; i < 64; ++i) {
    const Ray r = generate_camera_ray(cam, film, glm::vec2(sobol_owen(i, 2, 7), sobol_owen(i, 3, 7)));
    ASSERT_NEAR(r.origin.z, 0.0f, 1e-7f);
    ASSERT_LE(glm::length(glm::vec2(r.origin)), 0.05f + 1e-6f);
    const glm::vec3 p = r.origin + r.direction * (3.0f / -r.direction.z);
    EXPECT_NEAR(glm::distance(p, focal_point), 0.0f, 1e-5f);
  }
}

TEST(ThinLens, ImageOrientationAndFieldOfView) {
  LensSettings lens{1.0f, 0.0f, 0, 0.0f};
  const Camera cam = make_camera(camera_with_tan_half(0.5f), 200, 100, lens);
  // Pixel (0,0) is the top-left: its corner ray points left (-x) and up (+y), looking down -Z.
  const Ray corner = generate_camera_ray(cam, glm::vec2(0.0f), glm::vec2(0.5f));
  EXPECT_LT(corner.direction.x, 0.0f);
  EXPECT_GT(corner.direction.y, 0.0f);
  EXPECT_LT(corner.direction.z, 0.0f);
  // The top edge is at tan(yfov/2) = 0.5 and, for a 2:1 image, the left edge at tan = 1.
  EXPECT_NEAR(corner.direction.y / -corner.direction.z, 0.5f, 1e-6f);
  EXPECT_NEAR(corner.direction.x / -corner.direction.z, -1.0f, 1e-6f);
  const Ray centre = generate_camera_ray(cam, glm::vec2(100.0f, 50.0f), glm::vec2(0.5f));
  EXPECT_NEAR(centre.direction.z, -1.0f, 1e-7f);
}

TEST(ThinLens, CameraTransformApplies) {
  SceneCamera sc = camera_with_tan_half(0.5f);
  // Camera at (1, 2, 3) turned 90 degrees about +Y: local -Z looks along world -X.
  sc.camera_to_world = glm::mat4(glm::vec4(0, 0, -1, 0), glm::vec4(0, 1, 0, 0), glm::vec4(1, 0, 0, 0), glm::vec4(1, 2, 3, 1));
  const Camera cam = make_camera(sc, 10, 10, LensSettings{2.0f, 0.0f, 0, 0.0f});
  const Ray r = generate_camera_ray(cam, glm::vec2(5.0f, 5.0f), glm::vec2(0.5f));
  EXPECT_NEAR(glm::distance(r.origin, glm::vec3(1, 2, 3)), 0.0f, 1e-6f);
  EXPECT_NEAR(r.direction.x, -1.0f, 1e-6f);
  EXPECT_NEAR(view_depth(cam, glm::vec3(-4, 2, 3)), 5.0f, 1e-5f);
}

TEST(ThinLens, BladedApertureStaysInsideThePolygon) {
  LensSettings lens{2.0f, 0.2f, 5, 18.0f};
  const Camera cam = make_camera(camera_with_tan_half(0.3f), 64, 48, lens);
  const float apothem = 0.1f * std::cos(3.14159265f / 5.0f);
  float max_r = 0.0f;
  for (uint32_t i = 0; i < 1024; ++i) {
    const Ray r = generate_camera_ray(cam, glm::vec2(32.0f, 24.0f), glm::vec2(sobol_owen(i, 2, 3), sobol_owen(i, 3, 3)));
    const glm::vec2 p(r.origin);
    max_r = std::max(max_r, glm::length(p));
    // Inside each of the five half-planes bounding the pentagon (first vertex at 18 degrees).
    for (int k = 0; k < 5; ++k) {
      const float mid = glm::radians(18.0f) + (float(k) + 0.5f) * 2.0f * 3.14159265f / 5.0f;
      EXPECT_LE(glm::dot(p, glm::vec2(std::cos(mid), std::sin(mid))), apothem + 1e-5f);
    }
  }
  EXPECT_GT(max_r, 0.09f);  // it reaches out towards the vertices
}

TEST(ThinLens, ExtremeFocusDistancesStayFinite) {
  for (float focus : {1e-6f, 1e-3f, 1.0f, 1e9f, 3e38f}) {
    const Camera cam = make_camera(camera_with_tan_half(0.4f), 8, 6, LensSettings{focus, 0.05f, 0, 0.0f});
    for (uint32_t i = 0; i < 16; ++i) {
      const Ray r = generate_camera_ray(cam, glm::vec2(float(i % 8), float(i % 6)), glm::vec2(sobol_owen(i, 2, 1), sobol_owen(i, 3, 1)));
      ASSERT_TRUE(std::isfinite(r.direction.x) && std::isfinite(r.direction.y) && std::isfinite(r.direction.z)) << focus;
      ASSERT_NEAR(glm::length(r.direction), 1.0f, 1e-5f);
    }
    EXPECT_TRUE(std::isfinite(coc_diameter_pixels(cam, 2.0f)));
  }
}

}  // namespace
}  // namespace fdof
