#include "core/integrator.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "core/sampling.h"

namespace fdof {
namespace {

// A quad a-b-c-d with uvs (0,0), (1,0), (1,1), (0,1) and the vertex normal n.
Mesh make_quad(glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, glm::vec3 n, int material) {
  Mesh m;
  m.name = "quad";
  m.positions = {a, b, c, d};
  m.normals.assign(4, n);
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.material = material;
  return m;
}

// Lambertian (OBJ model with Ks = 0: no specular lobe at all).
Material lambertian(float albedo) {
  Material m;
  m.model = MaterialModel::specular_glossy;
  m.base_color = glm::vec3(albedo);
  m.specular_color = glm::vec3(0.0f);
  return m;
}

// The box [-1, 1]^3: its z = -1 face a Lambertian floor of albedo 0.5 facing the camera at the
// origin, the five other faces black emitters of radiance 2 * texture, facing inward.
Scene make_emissive_box(const std::vector<float>& emission_texels_2x2) {
  Scene scene;
  scene.materials.push_back(lambertian(0.5f));
  Material wall = lambertian(0.0f);
  wall.emissive_factor = glm::vec3(2.0f);
  wall.emissive_texture = 0;
  scene.materials.push_back(wall);
  Texture t;
  t.name = "emission";
  t.width = 2;
  t.height = 2;
  t.mag_filter = TextureFilter::nearest;
  for (float v : emission_texels_2x2) t.texels.emplace_back(v, v, v, 1.0f);
  scene.textures.push_back(t);
  const float s = 1.0f;
  scene.meshes.push_back(make_quad({-s, -s, -s}, {s, -s, -s}, {s, s, -s}, {-s, s, -s}, {0, 0, 1}, 0));   // floor
  scene.meshes.push_back(make_quad({-s, -s, s}, {-s, s, s}, {s, s, s}, {s, -s, s}, {0, 0, -1}, 1));     // behind
  scene.meshes.push_back(make_quad({-s, -s, -s}, {-s, s, -s}, {-s, s, s}, {-s, -s, s}, {1, 0, 0}, 1));  // left
  scene.meshes.push_back(make_quad({s, -s, -s}, {s, -s, s}, {s, s, s}, {s, s, -s}, {-1, 0, 0}, 1));     // right
  scene.meshes.push_back(make_quad({-s, -s, -s}, {-s, -s, s}, {s, -s, s}, {s, -s, -s}, {0, 1, 0}, 1));  // bottom
  scene.meshes.push_back(make_quad({-s, s, -s}, {s, s, -s}, {s, s, s}, {-s, s, s}, {0, -1, 0}, 1));     // top
  return scene;
}

Camera box_camera() {
  SceneCamera sc;
  sc.yfov = 0.5f;  // sees the floor only
  return make_camera(sc, 16, 16, LensSettings{1.0f, 0.0f, 0, 0.0f});
}

RadianceEstimate estimate_box(const SceneContext& ctx, int bounces, int count) {
  const Camera cam = box_camera();
  std::vector<CameraSample> samples(static_cast<size_t>(count));
  Rng rng(3, 0);
  for (CameraSample& s : samples) {
    s.film = glm::vec2(16.0f * rng.next_float(), 16.0f * rng.next_float());
    s.lens = glm::vec2(0.5f);
  }
  return estimate_radiance(ctx, cam, TraceSettings{bounces}, samples, 11);
}

// A white furnace made of emitters: a Lambertian floor of albedo 0.5 under uniform radiance 2
// from every direction reflects exactly 0.5 * 2 = 1 (light sampling and BSDF sampling combined
// by MIS, the BSDF rays ending on the emitters as the paths' last vertices).
TEST(Integrator, LambertianFloorInAnEmissiveBoxReflectsAlbedoTimesRadiance) {
  const Scene scene = make_emissive_box({1.0f, 1.0f, 1.0f, 1.0f});
  const auto ctx = make_scene_context(scene);
  const RadianceEstimate est = estimate_box(*ctx, 0, 4096);
  ASSERT_EQ(est.count, 4096);
  const float sigma = std::sqrt(est.variance.x / float(est.count));
  EXPECT_NEAR(est.mean.x, 1.0f, 4.0f * sigma + 1e-4f) << "sigma " << sigma;
  EXPECT_NEAR(est.mean.x, 1.0f, 0.02f);
  EXPECT_EQ(est.coverage, 1.0f);
  EXPECT_NEAR(est.albedo.x, 0.5f, 1e-6f);
  EXPECT_EQ(est.rays.camera, 4096u);
  EXPECT_GT(est.rays.shadow, 0u);
  EXPECT_GT(est.rays.bounce, 0u);
}

// Five emitting walls and a point light of 4.5 W/sr 1.5 m above the floor's centre: the light
// picked per shading point from all six, each wall sampled in its solid angle and MIS with BSDF
// rays, the centre still reflects 0.5 * 2 from the walls plus 0.5 / pi * 4.5 / 1.5^2.
TEST(Integrator, FloorInAnEmissiveBoxUnderAPointLightMatchesTheAnalyticRadiance) {
  Scene scene = make_emissive_box({1.0f, 1.0f, 1.0f, 1.0f});
  PunctualLight light;
  light.position = glm::vec3(0.0f, 0.0f, 0.5f);
  light.intensity = 4.5f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  const auto ctx = make_scene_context(scene);
  ASSERT_EQ(ctx->lights.groups.size(), 6u);
  std::vector<CameraSample> samples(8192, CameraSample{glm::vec2(8.0f), glm::vec2(0.5f)});
  const RadianceEstimate est = estimate_radiance(*ctx, box_camera(), TraceSettings{0}, samples, 5);
  const float expected = 1.0f + 0.5f / 3.14159265f * 4.5f / 2.25f;
  const float sigma = std::sqrt(est.variance.x / float(est.count));
  EXPECT_NEAR(est.mean.x, expected, 4.0f * sigma + 1e-4f) << "sigma " << sigma;
  EXPECT_NEAR(est.mean.x, expected, 0.02f);
}

// With black walls a path ends at its first wall hit whatever the bounce limit: as the last
// vertex of a 0-bounce path (emission only) or as a full vertex of a 1-bounce path that then
// dies. Both must add the very same emission, textured by the hit's uv, with the same weight.
TEST(Integrator, LastVertexEmissionMatchesFullVertexEmissionExactly) {
  const Scene scene = make_emissive_box({0.5f, 1.0f, 1.5f, 2.0f});
  const auto ctx = make_scene_context(scene);
  const RadianceEstimate a = estimate_box(*ctx, 0, 512);
  const RadianceEstimate b = estimate_box(*ctx, 1, 512);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.variance, b.variance);
  EXPECT_EQ(a.rays.shadow, b.rays.shadow);  // black walls: no light sampling there
  EXPECT_EQ(a.rays.bounce, b.rays.bounce);
  // The texture varies, so the mean differs from the uniform case's 0.5 * 2 * 1.25.
  EXPECT_GT(a.mean.x, 0.0f);
}

// The sample split must not matter (the rng streams are keyed by sample index).
TEST(Integrator, SplittingSamplesIntoCallsGivesTheSameRadiance) {
  const Scene scene = make_emissive_box({0.5f, 1.0f, 1.5f, 2.0f});
  const auto ctx = make_scene_context(scene);
  const Camera cam = box_camera();
  std::vector<CameraSample> samples(40);
  Rng rng(5, 0);
  for (CameraSample& s : samples) {
    s.film = glm::vec2(16.0f * rng.next_float(), 16.0f * rng.next_float());
    s.lens = glm::vec2(rng.next_float(), rng.next_float());
  }
  const std::span<const CameraSample> all(samples);
  const RadianceEstimate whole = estimate_radiance(*ctx, cam, TraceSettings{1}, all, 9);
  double sum = 0.0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const RadianceEstimate one = estimate_radiance(*ctx, cam, TraceSettings{1}, all.subspan(i, 1), 9, uint32_t(i));
    sum += one.mean.x;
  }
  EXPECT_NEAR(whole.mean.x, sum / double(samples.size()), 1e-6 * std::abs(whole.mean.x) + 1e-7);
}

TEST(Integrator, ContextWithoutShadingTablesIsRefused) {
  const Scene scene = make_emissive_box({1.0f, 1.0f, 1.0f, 1.0f});
  SceneContext ctx;
  ctx.scene = &scene;
  ctx.tracer = std::make_unique<RayTracer>(scene);
  ctx.lights = make_light_set(scene);
  const std::vector<CameraSample> samples(1);
  EXPECT_THROW(estimate_radiance(ctx, box_camera(), TraceSettings{}, samples, 0), std::invalid_argument);
}

// trace_direct_light: every light at the hit, no BSDF sampling. The emissive box's floor is lit
// by uniform radiance 2 from five walls (the whole hemisphere): 0.5 * 2 = 1 at every point, here
// from 64 stratified emitter samples; a point light alone gives albedo / pi * I / r^2 exactly.
TEST(Integrator, DirectLightOfEveryLightMatchesTheAnalyticRadiance) {
  const Scene box = make_emissive_box({1.0f, 1.0f, 1.0f, 1.0f});
  const auto box_ctx = make_scene_context(box);
  std::vector<glm::vec3> numbers;
  const uint32_t s0 = sobol_dimension_seed(0, 5), s1 = sobol_dimension_seed(1, 5), s2 = sobol_dimension_seed(2, 5);
  for (uint32_t k = 0; k < 64; ++k)
    numbers.emplace_back(sobol_owen_seeded(k, 0, s0), sobol_owen_seeded(k, 1, s1), sobol_owen_seeded(k, 2, s2));
  const Camera cam = box_camera();
  for (const glm::vec2 film : {glm::vec2(8.0f), glm::vec2(2.5f, 13.5f), glm::vec2(15.0f, 1.0f)}) {
    RayCounts rays;
    const glm::vec3 l = trace_direct_light(*box_ctx, generate_camera_ray(cam, film, glm::vec2(0.5f)), numbers, rays);
    EXPECT_NEAR(l.x, 1.0f, 0.05f) << film.x << "," << film.y;
    EXPECT_EQ(rays.camera, 1u);
    EXPECT_LE(rays.shadow, 64u);
  }
  // A point light of 9 W/sr at the camera over a Lambertian plane 3 m away, albedo 0.8.
  Scene plane;
  plane.materials.push_back(lambertian(0.8f));
  plane.meshes.push_back(make_quad({-5, -5, -3}, {5, -5, -3}, {5, 5, -3}, {-5, 5, -3}, {0, 0, 1}, 0));
  PunctualLight light;
  light.intensity = 9.0f;
  plane.lights.push_back(light);
  finalize_scene(plane);
  const auto plane_ctx = make_scene_context(plane);
  RayCounts rays;
  const glm::vec3 l = trace_direct_light(*plane_ctx, generate_camera_ray(cam, glm::vec2(8.0f), glm::vec2(0.5f)), {}, rays);
  EXPECT_NEAR(l.x, 0.8f / 3.14159265f, 1e-4f);
  EXPECT_EQ(rays.shadow, 1u);
}

}  // namespace
}  // namespace fdof
