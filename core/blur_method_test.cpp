// The blur baseline against what it must keep (a sharp region unchanged, the analytic circle
// of confusion) and against the thin-lens render it imitates on a defocused emissive checker.
#include "core/blur_method.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/metrics.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

// Emissive checkers: a near plane at 2 m over the left half of the view, in focus, and a far
// plane at 6 m behind everything. Checker squares are 4 pixels wide on both.
struct TwoPlanes {
  Scene scene;
  std::unique_ptr<SceneContext> context;
  Camera camera;
  static constexpr int kWidth = 64, kHeight = 48;
  static constexpr float kTanHalf = 0.15f;
};

std::unique_ptr<TwoPlanes> make_two_planes(float aperture) {
  auto t = std::make_unique<TwoPlanes>();
  t->scene.textures.push_back(testing::make_checker_texture(2));
  t->scene.materials.push_back(testing::make_emitter(glm::vec3(1.0f), 0));
  const float px_near = 2.0f * 2.0f * TwoPlanes::kTanHalf / TwoPlanes::kHeight;  // metres per pixel at 2 m
  const float px_far = 3.0f * px_near;
  Mesh near = testing::make_facing_rect(-40 * 4 * px_near, 0.0f, -20 * 4 * px_near, 20 * 4 * px_near, 2.0f, 0);
  for (glm::vec2& uv : near.uvs) uv *= glm::vec2(20.0f, 20.0f);  // 40 x 40 squares
  Mesh far = testing::make_facing_rect(-20 * 4 * px_far, 20 * 4 * px_far, -20 * 4 * px_far, 20 * 4 * px_far, 6.0f, 0);
  for (glm::vec2& uv : far.uvs) uv *= glm::vec2(20.0f, 20.0f);
  t->scene.meshes = {near, far};
  finalize_scene(t->scene);
  t->context = make_scene_context(t->scene);
  t->camera = make_camera(testing::make_origin_camera(2.0f * std::atan(TwoPlanes::kTanHalf)), TwoPlanes::kWidth,
                          TwoPlanes::kHeight, LensSettings{2.0f, aperture, 0, 0.0f});
  return t;
}

RenderParams params(int spp) {
  RenderParams p;
  p.width = TwoPlanes::kWidth;
  p.height = TwoPlanes::kHeight;
  p.spp = spp;
  p.bounces = 0;
  return p;
}

Image crop_rgb(const Image& rgba, int x0, int x1) {
  Image out(x1 - x0, rgba.height, 3);
  for (int y = 0; y < rgba.height; ++y)
    for (int x = x0; x < x1; ++x)
      for (int c = 0; c < 3; ++c) out.at(x - x0, y, c) = rgba.at(x, y, c);
  return out;
}

TEST(BlurMethod, CircleOfConfusionFollowsTheThinLens) {
  const auto t = make_two_planes(0.15f);
  Image depth(3, 1, 1);
  depth.pixels = {2.0f, 6.0f, kMissDepth};
  const Image coc = coc_from_depth(t->camera, depth);
  // c = A |z - z_f| / (z z_f) * H / (2 tan(yfov/2)): 0 in focus, 0.15 * 4/12 * 160 = 8 px at 6 m,
  // 0.15 / 2 * 160 = 12 px at infinity.
  EXPECT_NEAR(coc.pixels[0], 0.0f, 1e-4f);
  EXPECT_NEAR(coc.pixels[1], 8.0f, 1e-3f);
  EXPECT_NEAR(coc.pixels[2], 12.0f, 1e-3f);
}

TEST(BlurMethod, LeavesAnInFocusRegionUnchanged) {
  const auto t = make_two_planes(0.15f);
  BlurRender blur(*t->context, t->camera, params(4), BlurParams{});
  blur.add_samples(4);
  const RenderResult b = blur.result();
  Camera pinhole = t->camera;
  pinhole.aperture_radius = 0.0f;
  const RenderResult p = render_stratified(*t->context, pinhole, params(4));
  int in_focus = 0;
  for (int y = 0; y < TwoPlanes::kHeight; ++y)
    for (int x = 0; x < TwoPlanes::kWidth; ++x) {
      if (std::abs(p.depth.at(x, y, 0) - 2.0f) > 1e-3f) continue;
      ++in_focus;
      for (int c = 0; c < 4; ++c) ASSERT_FLOAT_EQ(b.beauty.at(x, y, c), p.beauty.at(x, y, c)) << x << "," << y;
    }
  EXPECT_EQ(in_focus, TwoPlanes::kWidth * TwoPlanes::kHeight / 2);
  // The far half is blurred: it differs from the pinhole render.
  EXPECT_GT(relative_mse(crop_rgb(b.beauty, 44, 64), crop_rgb(p.beauty, 44, 64)), 0.05);
  EXPECT_GT(b.stats.stage_seconds("blur"), 0.0);
  EXPECT_EQ(b.stats.rays.camera, p.stats.rays.camera);
}

TEST(BlurMethod, BlursADefocusedCheckerLikeTheThinLens) {
  const auto t = make_two_planes(0.15f);
  const RenderResult lens = render_stratified(*t->context, t->camera, params(256));
  BlurRender blur(*t->context, t->camera, params(16), BlurParams{});
  blur.add_samples(16);
  const RenderResult b = blur.result();
  Camera pinhole = t->camera;
  pinhole.aperture_radius = 0.0f;
  const RenderResult p = render_stratified(*t->context, pinhole, params(16));
  // Columns 44..63: far plane, at least 1.5 circles of confusion from the near plane's edge.
  const Image ref = crop_rgb(lens.beauty, 44, 64);
  const double err_blur = relative_mse(crop_rgb(b.beauty, 44, 64), ref);
  const double err_pinhole = relative_mse(crop_rgb(p.beauty, 44, 64), ref);
  std::printf("  defocused checker relMSE against the thin lens: blur %.5f, pinhole %.5f\n", err_blur, err_pinhole);
  EXPECT_LT(err_blur, 0.1 * err_pinhole);
  EXPECT_LT(rmse(crop_rgb(b.beauty, 44, 64), ref), 0.05);
}

}  // namespace
}  // namespace fdof
