// The adaptive-lens baseline: Eq. 6, its pilot is the stratified render's first samples, it
// converges as E halves, and it spends its samples where the lens blurs.
#include "core/adaptive_lens.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/metrics.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

// An emissive checker at 2 m, in focus, over the left half; another at 6 m behind, blurred
// (circle of confusion 8 pixels). Squares are 4 pixels wide on both.
struct TwoPlanes {
  Scene scene;
  std::unique_ptr<SceneContext> context;
  Camera camera;
};
constexpr int kWidth = 64, kHeight = 48;

std::unique_ptr<TwoPlanes> make_two_planes(float radiance = 1.0f) {
  auto t = std::make_unique<TwoPlanes>();
  const float tan_half = 0.15f;
  t->scene.textures.push_back(testing::make_checker_texture(2));
  t->scene.materials.push_back(testing::make_emitter(glm::vec3(radiance), 0));
  const float px_near = 2.0f * 2.0f * tan_half / kHeight, px_far = 3.0f * px_near;
  Mesh near = testing::make_facing_rect(-160 * px_near, 0.0f, -80 * px_near, 80 * px_near, 2.0f, 0);
  for (glm::vec2& uv : near.uvs) uv *= glm::vec2(20.0f, 20.0f);
  Mesh far = testing::make_facing_rect(-80 * px_far, 80 * px_far, -80 * px_far, 80 * px_far, 6.0f, 0);
  for (glm::vec2& uv : far.uvs) uv *= glm::vec2(20.0f, 20.0f);
  t->scene.meshes = {near, far};
  finalize_scene(t->scene);
  t->context = make_scene_context(t->scene);
  t->camera = make_camera(testing::make_origin_camera(2.0f * std::atan(tan_half)), kWidth, kHeight,
                          LensSettings{2.0f, 0.15f, 0, 0.0f});
  return t;
}

Image rgb(const Image& rgba) {
  Image out(rgba.width, rgba.height, 3);
  for (size_t p = 0; p < out.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c) out.pixels[p * 3 + c] = rgba.pixels[p * rgba.channels + c];
  return out;
}

TEST(AdaptiveLens, CountFollowsEquationSix) {
  // n = E^(-4/3) (sigma^2)^(2/3), within [floor, max].
  EXPECT_NEAR(adaptive_lens_count(0.04f, 0.1f, 1.0f, 4096), std::pow(0.1f, -4.0f / 3.0f) * std::pow(0.04f, 2.0f / 3.0f), 1e-3);
  EXPECT_FLOAT_EQ(adaptive_lens_count(0.0f, 0.1f, 8.0f, 4096), 8.0f);
  EXPECT_FLOAT_EQ(adaptive_lens_count(100.0f, 0.01f, 8.0f, 512), 512.0f);
  EXPECT_NEAR(adaptive_lens_count(0.5f, 0.05f, 1.0f, 1 << 20) / adaptive_lens_count(0.5f, 0.1f, 1.0f, 1 << 20),
              std::exp2(4.0f / 3.0f), 1e-3);
}

TEST(AdaptiveLens, ThePilotIsTheStratifiedRendersFirstSamples) {
  const auto t = make_two_planes();
  AdaptiveLensParams ap;
  ap.bounces = 0;
  ap.pilot_spp = 8;
  AdaptiveLensRender render(*t->context, t->camera, ap);
  RenderParams rp;
  rp.width = kWidth;
  rp.height = kHeight;
  rp.spp = 8;
  rp.bounces = 0;
  const RenderResult s = render_stratified(*t->context, t->camera, rp);
  const RenderResult a = render.result();
  ASSERT_EQ(render.passes().size(), 1u);
  EXPECT_EQ(a.stats.rays.camera, s.stats.rays.camera);
  double worst = 0.0;
  for (size_t i = 0; i < a.beauty.pixels.size(); ++i) worst = std::max(worst, double(std::abs(a.beauty.pixels[i] - s.beauty.pixels[i])));
  EXPECT_LT(worst, 1e-5);
}

TEST(AdaptiveLens, ConvergesAndSamplesTheBlurredRegionMore) {
  const auto t = make_two_planes();
  RenderParams rp;
  rp.width = kWidth;
  rp.height = kHeight;
  rp.spp = 1024;
  rp.bounces = 0;
  rp.seed = 77;
  const Image reference = rgb(render_stratified(*t->context, t->camera, rp).beauty);
  AdaptiveLensParams ap;
  ap.bounces = 0;
  ap.first_pass_error = 0.4f;
  ap.target_error = 0.05f;
  AdaptiveLensRender render(*t->context, t->camera, ap);
  double previous = relative_mse(rgb(render.result().beauty), reference);
  std::printf("  pilot: relMSE %.5f, %llu primary rays\n", previous, (unsigned long long)render.stats().rays.camera);
  while (!render.finished()) {
    ASSERT_TRUE(render.run_pass());
    const double err = relative_mse(rgb(render.result().beauty), reference);
    std::printf("  E %.3f: relMSE %.5f, %llu primary rays\n", double(render.passes().back().target_error), err,
                (unsigned long long)render.stats().rays.camera);
    EXPECT_LT(err, previous);
    previous = err;
  }
  EXPECT_EQ(render.passes().size(), 5u);  // pilot, 0.4, 0.2, 0.1, 0.05
  EXPECT_LT(previous, 0.01);
  // Samples per pixel: in focus (left, away from the edge) against blurred (right).
  const Image spp = render.samples_per_pixel();
  double sharp = 0.0, blurred = 0.0;
  int n_sharp = 0, n_blurred = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (x < 24) sharp += spp.at(x, y, 0), ++n_sharp;
      if (x >= 40) blurred += spp.at(x, y, 0), ++n_blurred;
    }
  sharp /= n_sharp;
  blurred /= n_blurred;
  std::printf("  mean samples per pixel: %.1f in focus, %.1f blurred\n", sharp, blurred);
  EXPECT_GT(blurred, 2.5 * sharp);
  EXPECT_NEAR(sharp, 8.0 * 2.0, 0.5);  // in focus the variance is 0: the floor 8 (0.4 / 0.05)^(1/3)
  uint64_t total = 0;
  for (float v : spp.pixels) total += uint64_t(v);
  EXPECT_EQ(total + uint64_t(kWidth * kHeight), render.stats().rays.camera);  // + the depth map
}

// Radiance of 1e20 (an emitter the loaders accept) squares past the float limit: the sample
// variance, kept in float, became infinite, and the render spent the most samples on every
// blurred pixel. The relative variance is scale-free where the radiance dwarfs its epsilon
// (0.01): the same at 1e20 as at 1e4, within the rounding of the larger numbers.
TEST(AdaptiveLens, RadianceNearTheFloatLimitKeepsTheVarianceFiniteAndScaleFree) {
  AdaptiveLensParams ap;
  ap.bounces = 0;
  ap.pilot_spp = 8;
  const auto unit = make_two_planes(1e4f), huge = make_two_planes(1e20f);
  AdaptiveLensRender a(*unit->context, unit->camera, ap), b(*huge->context, huge->camera, ap);
  const Image va = a.relative_variance(), vb = b.relative_variance();
  double worst = 0.0, largest = 0.0;
  for (size_t p = 0; p < va.pixels.size(); ++p) {
    ASSERT_TRUE(std::isfinite(vb.pixels[p])) << p;
    largest = std::max(largest, double(va.pixels[p]));
    worst = std::max(worst, std::abs(double(vb.pixels[p]) - double(va.pixels[p])));
  }
  EXPECT_GT(largest, 0.01) << "the blurred checker has lens variance";
  EXPECT_LT(worst, 1e-4 * largest);
}

TEST(AdaptiveLens, StopsWithinTheRayBudget) {
  const auto t = make_two_planes();
  AdaptiveLensParams ap;
  ap.bounces = 0;
  ap.stop_at_target = false;
  ap.ray_budget = 150000;
  AdaptiveLensRender render(*t->context, t->camera, ap);
  render.run();
  EXPECT_LE(render.stats().rays.camera, ap.ray_budget);
  EXPECT_GT(render.stats().rays.camera + render.planned_rays(), ap.ray_budget);
  EXPECT_GE(render.passes().size(), 2u);
}

}  // namespace
}  // namespace fdof
