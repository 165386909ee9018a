#include "core/lights.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fdof {
namespace {

constexpr double kPi = 3.14159265358979;

// An emissive trapezoid of two triangles of areas 1.5 and 1 (z = 0, emitting towards +z).
Mesh make_trapezoid(int material) {
  Mesh m;
  m.positions = {{0, 0, 0}, {3, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  m.normals.assign(4, glm::vec3(0, 0, 1));
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.material = material;
  return m;
}

Scene make_two_emitter_scene(float point_intensity) {
  Scene scene;
  Material glow;
  glow.base_color = glm::vec3(0.0f);
  glow.emissive_factor = glm::vec3(1.0f);
  scene.materials.push_back(glow);
  scene.meshes.push_back(make_trapezoid(0));
  PunctualLight light;
  light.position = glm::vec3(0, 0, 5);
  light.intensity = point_intensity;
  scene.lights.push_back(light);
  finalize_scene(scene);
  return scene;
}

// Half the samples by power, half split evenly over the emitters (the point light, the
// trapezoid), the trapezoid's half shared by its triangles by power.
TEST(LightSet, PmfIsHalfByPowerHalfEvenlyOverTheEmitters) {
  const Scene scene = make_two_emitter_scene(100.0f);
  const LightSet lights = make_light_set(scene);
  ASSERT_EQ(lights.pmf.size(), 3u);
  const double p_point = 4.0 * kPi * 100.0, p1 = kPi * 1.5, p2 = kPi * 1.0, total = p_point + p1 + p2;
  EXPECT_NEAR(lights.pmf[0], 0.5 * p_point / total + 0.25, 1e-6);
  EXPECT_NEAR(lights.pmf[1], 0.5 * p1 / total + 0.25 * p1 / (p1 + p2), 1e-6);
  EXPECT_NEAR(lights.pmf[2], 0.5 * p2 / total + 0.25 * p2 / (p1 + p2), 1e-6);
  // By power alone the trapezoid would get 0.2% of the samples; now at least a quarter.
  EXPECT_GT(lights.pmf[1] + lights.pmf[2], 0.25);
  EXPECT_NEAR(lights.pmf[0] + lights.pmf[1] + lights.pmf[2], 1.0, 1e-6);
  EXPECT_FLOAT_EQ(lights.cdf.back(), 1.0f);
  EXPECT_LE(lights.cdf[0], lights.cdf[1]);
  // The solid-angle pdf of a triangle point uses the same pmf: sampling and MIS agree.
  const float pdf = pdf_emissive_triangle(lights, 0, 1, 2.0f, 0.5f);
  EXPECT_NEAR(pdf, lights.pmf[2] * 4.0 / (0.5 * 1.0), 1e-5);
}

TEST(LightSet, OneEmitterOrADarkOneKeepsThePowerPmf) {
  // A dark point light draws nothing and does not count as an emitter: the trapezoid's
  // triangles share everything by power.
  const LightSet lights = make_light_set(make_two_emitter_scene(0.0f));
  ASSERT_EQ(lights.pmf.size(), 3u);
  EXPECT_EQ(lights.pmf[0], 0.0f);
  EXPECT_NEAR(lights.pmf[1], 0.6, 1e-6);
  EXPECT_NEAR(lights.pmf[2], 0.4, 1e-6);
  // Sampling never picks the dark light.
  const LightSample s = sample_light(lights, make_two_emitter_scene(0.0f), glm::vec3(1, 0.5f, 1), 0.0f, glm::vec2(0.3f));
  EXPECT_FALSE(s.delta);
}

}  // namespace
}  // namespace fdof
