#include "core/lights.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "core/sampling.h"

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
  // The solid-angle pdf of a triangle point uses the same pmf: sampling and MIS agree. From 100
  // units away the triangle subtends under 5e-4 sr, so it is sampled by area.
  const glm::vec3 far_point(0.5f, 0.5f, 100.0f);
  const float pdf = pdf_emissive_triangle(lights, 0, 1, ShadingSite{far_point}, 2.0f, 0.5f);
  EXPECT_NEAR(pdf, light_pmf_at(lights, ShadingSite{far_point}, 2) * 4.0 / (0.5 * 1.0), 1e-5);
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
  const LightSample s = sample_light(lights, make_two_emitter_scene(0.0f), ShadingSite{glm::vec3(1, 0.5f, 1)}, 0.0f, glm::vec2(0.3f));
  EXPECT_FALSE(s.delta);
}

// From a point just above the trapezoid both triangles subtend a large solid angle and are
// sampled uniformly in it: every sample's pdf is the selection pmf over the triangle's solid
// angle, pdf_emissive_triangle gives the same value at the point reached (the MIS weights agree),
// and the mean of 1/pdf is the trapezoid's solid angle, integrated here by area quadrature.
TEST(LightSet, NearTrianglesAreSampledBySolidAngleAndTheMisPdfAgrees) {
  const Scene scene = make_two_emitter_scene(0.0f);
  const LightSet lights = make_light_set(scene);
  const glm::vec3 p(1.0f, 0.4f, 0.3f);
  // The reference: sum over a 600 x 200 grid of cos / d^2 dA (p above the plane z = 0).
  double quadrature = 0.0;
  const int nx = 600, ny = 200;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = 3.0 * (i + 0.5) / nx, y = (j + 0.5) / ny;
      if (x > 3.0 - y) continue;  // the trapezoid's slanted edge from (3,0) to (2,1)
      const double dx = x - p.x, dy = y - p.y, dz = p.z, d2 = dx * dx + dy * dy + dz * dz;
      quadrature += dz / (d2 * std::sqrt(d2)) * (3.0 / nx) * (1.0 / ny);
    }
  const Mesh& trapezoid = scene.meshes[0];
  std::array<float, 2> omega{};
  for (int k = 0; k < 2; ++k) {
    const glm::uvec3 tri = trapezoid.triangles[k];
    omega[k] = spherical_triangle_solid_angle(glm::normalize(trapezoid.positions[tri.x] - p),
                                              glm::normalize(trapezoid.positions[tri.y] - p),
                                              glm::normalize(trapezoid.positions[tri.z] - p));
  }
  Rng rng(3);
  double sum_inverse_pdf = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const LightSample s = sample_light(lights, scene, ShadingSite{p}, rng.next_float(), {rng.next_float(), rng.next_float()});
    ASSERT_GT(s.pdf, 0.0f);
    ASSERT_LT(s.wi.z, 0.0f);
    const glm::vec3 q = p + s.distance * s.wi;
    EXPECT_NEAR(q.z, 0.0f, 1e-4f);
    // Which triangle: the diagonal from (0,0) to (2,1) parts them. A sample within float
    // round-off of it may have come from either.
    const float above_diagonal = q.y - q.x / 2.0f;
    if (std::abs(above_diagonal) > 1e-4f) {
      const uint32_t triangle = above_diagonal < 0.0f ? 0u : 1u;
      EXPECT_NEAR(pdf_emissive_triangle(lights, 0, triangle, ShadingSite{p}, s.distance, -s.wi.z), s.pdf, 1e-5f * s.pdf);
      EXPECT_NEAR(s.pdf, lights.pmf[1 + triangle] / omega[triangle], 1e-5f * s.pdf);
    }
    sum_inverse_pdf += 1.0 / s.pdf;
  }
  EXPECT_NEAR(sum_inverse_pdf / n, quadrature, 0.01 * quadrature);
  // Behind the one-sided emitter nothing is sampled.
  EXPECT_EQ(sample_light(lights, scene, ShadingSite{glm::vec3(1.0f, 0.4f, -0.3f)}, 0.3f, glm::vec2(0.5f)).pdf, 0.0f);
}

// At a shading site half of the pmf is the global one, half each emitter's share of the
// unshadowed irradiance it can bring there, worked out here by hand: the point light exactly
// (I / d^2), the trapezoid as luminance x area over the squared distance to its bounds, capped at
// pi x luminance. Emitters that cannot reach the site get only the global half.
TEST(LightSet, SitePmfFollowsTheIrradianceEachEmitterCanBring) {
  const Scene scene = make_two_emitter_scene(20.0f);
  const LightSet lights = make_light_set(scene);
  ASSERT_EQ(lights.groups.size(), 2u);
  const double global_point = lights.pmf[0], global_trapezoid = lights.pmf[1] + lights.pmf[2];
  const auto site_pmf = [&](const ShadingSite& site) {
    return std::array<double, 3>{light_pmf_at(lights, site, 0), light_pmf_at(lights, site, 1), light_pmf_at(lights, site, 2)};
  };
  // 5 cm above the trapezoid, on a wall facing -x: the trapezoid could fill its hemisphere
  // (capped at pi), the light is 4.95 m up.
  const ShadingSite near{{1.0f, 0.4f, 0.05f}, {-1, 0, 0}};
  const double e_point = 20.0 / (1.0 + 0.16 + 4.95 * 4.95), e_trapezoid = std::min(2.5 / (0.05 * 0.05), kPi);
  const std::array<double, 3> p = site_pmf(near);
  EXPECT_NEAR(p[0], 0.5 * global_point + 0.5 * e_point / (e_point + e_trapezoid), 1e-5);
  EXPECT_NEAR(p[1] + p[2], 0.5 * global_trapezoid + 0.5 * e_trapezoid / (e_point + e_trapezoid), 1e-5);
  EXPECT_NEAR(p[1] / p[2], 1.5, 1e-4);  // triangles by power within the emitter
  EXPECT_GT(p[1] + p[2], global_trapezoid + 0.2);
  // Facing down: the light above the site's plane cannot contribute.
  const std::array<double, 3> down = site_pmf({{1.0f, 0.4f, 0.3f}, {0, 0, -1}});
  EXPECT_NEAR(down[0], 0.5 * global_point, 1e-6);
  EXPECT_NEAR(down[0] + down[1] + down[2], 1.0, 1e-5);
  // Behind the one-sided trapezoid: only the light can.
  const std::array<double, 3> behind = site_pmf({{1.0f, 0.4f, -0.3f}, {0, 0, 1}});
  EXPECT_NEAR(behind[1] + behind[2], 0.5 * global_trapezoid, 1e-6);
  EXPECT_NEAR(behind[0], 0.5 * global_point + 0.5, 1e-6);

  // sample_light picks entries with those probabilities (binomial, 5 sigma).
  std::array<int, 3> picks{};
  const int n = 40000;
  Rng rng(8);
  for (int k = 0; k < n; ++k) {
    const LightSample s = sample_light(lights, scene, near, rng.next_float(), {rng.next_float(), rng.next_float()});
    ASSERT_GT(s.pdf, 0.0f);
    if (s.delta) {
      ++picks[0];
      continue;
    }
    const glm::vec3 q = near.p + s.distance * s.wi;
    ++picks[q.y <= q.x / 2.0f ? 1 : 2];
  }
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(picks[i], n * p[i], 5.0 * std::sqrt(n * p[i] * (1.0 - p[i]))) << "entry " << i;
}

}  // namespace
}  // namespace fdof
