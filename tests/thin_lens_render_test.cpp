// The renderer against analytic answers: defocus of an emissive checkerboard, the edge profile
// of a partially occluding half-plane, focus moving sharpness from near to far, unbiasedness.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <vector>

#include "core/render.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

using testing::make_checker_texture;
using testing::make_emitter;
using testing::make_facing_rect;
using testing::make_origin_camera;

constexpr float kPi = 3.14159265358979f;

// Checker of squares of side `square` metres on the plane, value 1 where the square containing
// (x, y) has floor(x/s) + floor(-y/s) even: the same cells as make_checker_texture's texels
// when the rectangle's top-left corner sits on a cell corner.
float checker(double x, double y, double x0, double y1, double square) {
  const long i = long(std::floor((x - x0) / square));
  const long j = long(std::floor((y1 - y) / square));
  return ((i + j) % 2 == 0) ? 1.0f : 0.0f;
}

struct CheckerSetup {
  float depth = 4.0f;     // metres
  float tan_half = 0.15f;
  int width = 64, height = 48;
  float square = 0.1f;    // metres
  int cells = 40;         // the plane is cells x cells squares, centred on the view axis
};

Scene make_checker_scene(const CheckerSetup& s) {
  Scene scene;
  const float half = 0.5f * float(s.cells) * s.square;
  scene.textures.push_back(make_checker_texture(2));
  scene.materials.push_back(make_emitter(glm::vec3(1.0f), 0));
  Mesh plane = make_facing_rect(-half, half, -half, half, s.depth, 0);
  // The 2x2 texture repeats once per two squares.
  for (glm::vec2& uv : plane.uvs) uv *= float(s.cells) / 2.0f;
  scene.meshes.push_back(plane);
  finalize_scene(scene);
  return scene;
}

// The expected image: each pixel's mean over its area and the aperture disk, by midpoint
// quadrature, from the geometry of the thin lens alone: the ray from lens point l through film
// point (x, y) meets the plane at depth z at the pinhole point z * (x, y) plus l * (1 - z / z_f).
Image expected_checker(const CheckerSetup& s, float focus, float aperture) {
  Image out(s.width, s.height, 1);
  const double half = 0.5 * s.cells * s.square;
  const double tan_x = s.tan_half * double(s.width) / double(s.height);
  const double radius = 0.5 * aperture;
  const int film_n = 4, radial_n = 20, angular_n = 40;
  const double lens_scale = 1.0 - double(s.depth) / double(focus);
  for (int py = 0; py < s.height; ++py)
    for (int px = 0; px < s.width; ++px) {
      double sum = 0.0, weight = 0.0;
      for (int fy = 0; fy < film_n; ++fy)
        for (int fx = 0; fx < film_n; ++fx) {
          const double x = (px + (fx + 0.5) / film_n);
          const double y = (py + (fy + 0.5) / film_n);
          const double ndc_x = (2.0 * x / s.width - 1.0) * tan_x;
          const double ndc_y = (1.0 - 2.0 * y / s.height) * s.tan_half;
          const double cx = ndc_x * s.depth, cy = ndc_y * s.depth;
          if (radius <= 0.0) {
            sum += checker(cx, cy, -half, half, s.square);
            weight += 1.0;
            continue;
          }
          for (int ir = 0; ir < radial_n; ++ir) {
            const double r = radius * std::sqrt((ir + 0.5) / radial_n);  // equal-area rings
            for (int ia = 0; ia < angular_n; ++ia) {
              const double a = 2.0 * kPi * (ia + 0.5) / angular_n;
              sum += checker(cx + lens_scale * r * std::cos(a), cy + lens_scale * r * std::sin(a), -half, half, s.square);
              weight += 1.0;
            }
          }
        }
      out.at(px, py, 0) = float(sum / weight);
    }
  return out;
}

double rmse_red(const Image& rgba, const Image& expected) {
  double sum = 0.0;
  for (size_t p = 0; p < expected.pixel_count(); ++p) {
    const double d = rgba.pixels[p * 4] - expected.pixels[p];
    sum += d * d;
  }
  return std::sqrt(sum / double(expected.pixel_count()));
}

RenderResult render(const Scene& scene, const SceneCamera& sc, int w, int h, float focus, float aperture, int spp,
                    uint64_t seed = 0, int bounces = 0) {
  const auto ctx = make_scene_context(scene);
  const Camera cam = make_camera(sc, w, h, LensSettings{focus, aperture, 0, 0.0f});
  RenderParams p;
  p.width = w;
  p.height = h;
  p.spp = spp;
  p.bounces = bounces;
  p.seed = seed;
  return render_stratified(*ctx, cam, p);
}

TEST(ThinLensRender, DefocusedCheckerMatchesTheAnalyticDiskBlur) {
  const CheckerSetup s;
  const Scene scene = make_checker_scene(s);
  const SceneCamera sc = make_origin_camera(2.0f * std::atan(s.tan_half));
  const float aperture = 0.05f;  // blur on the plane: 3 * 5 cm = 15 cm, one and a half squares
  const RenderResult r = render(scene, sc, s.width, s.height, 1.0f, aperture, 1024);
  const double err = rmse_red(r.beauty, expected_checker(s, 1.0f, aperture));
  const double err_small = rmse_red(r.beauty, expected_checker(s, 1.0f, 0.9f * aperture));
  const double err_large = rmse_red(r.beauty, expected_checker(s, 1.0f, 1.1f * aperture));
  std::printf("checker defocus RMSE: %.4f (true aperture), %.4f (-10%%), %.4f (+10%%)\n", err, err_small, err_large);
  EXPECT_LT(err, 0.02);
  EXPECT_LT(err, 0.5 * err_small);
  EXPECT_LT(err, 0.5 * err_large);
}

TEST(ThinLensRender, InFocusAndPinholeRendersAreSharp) {
  const CheckerSetup s;
  const Scene scene = make_checker_scene(s);
  const SceneCamera sc = make_origin_camera(2.0f * std::atan(s.tan_half));
  const Image sharp = expected_checker(s, s.depth, 0.0f);  // box-filtered checker
  const Image blurred = expected_checker(s, 1.0f, 0.05f);
  const RenderResult pinhole = render(scene, sc, s.width, s.height, 1.0f, 0.0f, 64);
  const RenderResult focused = render(scene, sc, s.width, s.height, s.depth, 0.05f, 256);
  const double blur_distance = rmse_red(pinhole.beauty, blurred);
  EXPECT_LT(rmse_red(pinhole.beauty, sharp), 0.02);
  EXPECT_LT(rmse_red(focused.beauty, sharp), 0.02);
  EXPECT_GT(blur_distance, 0.1);  // the two expectations are far apart, so the check means something
}

// Fraction of a disk of radius R whose points have x < c.
double disk_fraction_below(double c, double R) {
  if (c <= -R) return 0.0;
  if (c >= R) return 1.0;
  const double above = R * R * std::acos(c / R) - c * std::sqrt(R * R - c * c);
  return 1.0 - above / (kPi * R * R);
}

TEST(ThinLensRender, PartialOcclusionGivesTheAnalyticEdgeProfile) {
  // An emissive half-plane x < 0 at 2 m (radiance 1) in front of a background at 6 m
  // (radiance 0.25), focus on the background. A ray from lens point l toward the focal point
  // F (at 6 m) crosses z = -2 at x = F_x / 3 + (2/3) l_x: it is blocked when l_x < -F_x / 2.
  // 240 pixels per radian: the edge's circle of confusion is 0.06 * 4 / 12 * 240 = 4.8 pixels.
  const float tan_half = 0.1f, aperture = 0.06f, z_front = 2.0f, z_back = 6.0f;
  const int w = 96, h = 48;
  Scene scene;
  scene.materials.push_back(make_emitter(glm::vec3(1.0f)));
  scene.materials.push_back(make_emitter(glm::vec3(0.25f)));
  scene.meshes.push_back(make_facing_rect(-50.0f, 0.0f, -50.0f, 50.0f, z_front, 0));
  scene.meshes.push_back(make_facing_rect(-100.0f, 100.0f, -100.0f, 100.0f, z_back, 1));
  finalize_scene(scene);
  const SceneCamera sc = make_origin_camera(2.0f * std::atan(tan_half));
  const RenderResult r = render(scene, sc, w, h, z_back, aperture, 512);
  const double tan_x = tan_half * double(w) / double(h);
  double max_err = 0.0, max_step = 0.0;
  for (int px = 0; px < w; ++px) {
    double expected = 0.0;
    const int n = 64;  // midpoint rule over the pixel's width (the profile does not depend on y)
    for (int i = 0; i < n; ++i) {
      const double x = px + (i + 0.5) / n;
      const double fx = (2.0 * x / w - 1.0) * tan_x * z_back;
      const double blocked = disk_fraction_below(-fx / 2.0, 0.5 * aperture);
      expected += (blocked * 1.0 + (1.0 - blocked) * 0.25) / n;
    }
    double measured = 0.0;
    for (int py = 0; py < h; ++py) measured += r.beauty.at(px, py, 0) / h;
    max_err = std::max(max_err, std::abs(measured - expected));
    if (px > 0) {
      double prev = 0.0;
      for (int py = 0; py < h; ++py) prev += r.beauty.at(px - 1, py, 0) / h;
      max_step = std::max(max_step, std::abs(measured - prev));
    }
  }
  std::printf("occlusion edge: max |measured - analytic| = %.4f, max step between pixels %.4f\n", max_err, max_step);
  EXPECT_LT(max_err, 0.02);
  EXPECT_LT(max_step, 0.2);  // the edge is blurred over many pixels, not a step of 0.75
}

// Mean squared horizontal gradient of the red channel over columns [x0, x1).
double sharpness(const Image& img, int x0, int x1) {
  double sum = 0.0;
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = std::max(x0, 1); x < x1; ++x) {
      const double d = img.at(x, y, 0) - img.at(x - 1, y, 0);
      sum += d * d;
      ++n;
    }
  return sum / n;
}

TEST(ThinLensRender, MovingTheFocusSwapsWhichObjectIsSharp) {
  // Left: a checker at 1.5 m; right: a checker at 5 m, both filling their half of the view.
  Scene scene;
  scene.textures.push_back(make_checker_texture(2));
  scene.materials.push_back(make_emitter(glm::vec3(1.0f), 0));
  // 160 pixels per radian at 128x64: a 5 cm square at 1.5 m spans 5.3 pixels, a 15 cm square
  // at 5 m 4.8 pixels; with a 10 cm aperture each is blurred over 7.5 pixels when out of focus.
  const float tan_half = 0.2f;
  Mesh near = make_facing_rect(-10.0f, 0.0f, -10.0f, 10.0f, 1.5f, 0);
  for (glm::vec2& uv : near.uvs) uv *= 100.0f;  // 5 cm squares
  Mesh far = make_facing_rect(0.0f, 30.0f, -30.0f, 30.0f, 5.0f, 0);
  for (glm::vec2& uv : far.uvs) uv.x *= 100.0f, uv.y *= 200.0f;  // 15 cm squares
  scene.meshes = {near, far};
  finalize_scene(scene);
  const SceneCamera sc = make_origin_camera(2.0f * std::atan(tan_half));
  const int w = 128, h = 64;
  const RenderResult near_focus = render(scene, sc, w, h, 1.5f, 0.1f, 64);
  const RenderResult far_focus = render(scene, sc, w, h, 5.0f, 0.1f, 64);
  const double nl = sharpness(near_focus.beauty, 2, w / 2 - 2), nr = sharpness(near_focus.beauty, w / 2 + 2, w - 2);
  const double fl = sharpness(far_focus.beauty, 2, w / 2 - 2), fr = sharpness(far_focus.beauty, w / 2 + 2, w - 2);
  std::printf("sharpness near focus: left %.4f right %.4f; far focus: left %.4f right %.4f\n", nl, nr, fl, fr);
  EXPECT_GT(nl, 4.0 * fl);  // the near object loses its sharpness when the focus moves away
  EXPECT_GT(fr, 4.0 * nr);  // the far object gains it
  // Depth layer: the depth along the view axis, exactly.
  EXPECT_NEAR(near_focus.depth.at(5, 32, 0), 1.5f, 1e-4f);
  EXPECT_NEAR(near_focus.depth.at(120, 32, 0), 5.0f, 1e-4f);
}

TEST(ThinLensRender, DiffusePlaneUnderTheUniformEnvironmentHasRadianceAlbedo) {
  // A huge Lambertian plane of albedo 0.5 under the default uniform environment (radiance 1):
  // L = albedo * L_env exactly (direct light only, nothing occludes the sky).
  Scene scene;
  Material m;
  m.base_color = glm::vec3(0.5f);
  m.metallic = 0.0f;
  m.roughness = 1.0f;
  m.model = MaterialModel::specular_glossy;  // pure Lambertian: Ks = 0
  scene.materials.push_back(m);
  scene.meshes.push_back(make_facing_rect(-1e4f, 1e4f, -1e4f, 1e4f, 3.0f, 0));
  finalize_scene(scene);
  ASSERT_TRUE(scene.default_environment);
  const RenderResult r = render(scene, make_origin_camera(0.5f), 16, 12, 3.0f, 0.02f, 64);
  double mean = 0.0;
  for (size_t p = 0; p < r.beauty.pixel_count(); ++p) mean += r.beauty.pixels[p * 4 + 1] / double(r.beauty.pixel_count());
  EXPECT_NEAR(mean, 0.5 * kDefaultEnvironmentRadiance, 0.005);
}

TEST(ThinLensRender, PointLightOnADiffusePlaneMatchesInverseSquareLaw) {
  // Point light of intensity I at (0, 0, -1), plane at z = -3, albedo a: at the plane point
  // (x, y) the radiance is a / pi * I * cos / d^2 with cos = 2 / d.
  Scene scene;
  Material m;
  m.base_color = glm::vec3(0.6f);
  m.model = MaterialModel::specular_glossy;
  scene.materials.push_back(m);
  scene.meshes.push_back(make_facing_rect(-100.0f, 100.0f, -100.0f, 100.0f, 3.0f, 0));
  PunctualLight light;
  light.type = LightType::point;
  light.position = glm::vec3(0, 0, -1);
  light.intensity = 10.0f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  const int w = 16, h = 12;
  const float tan_half = 0.4f;
  const RenderResult r = render(scene, make_origin_camera(2.0f * std::atan(tan_half)), w, h, 3.0f, 0.0f, 16);
  double max_rel = 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      // Pixel mean by midpoint quadrature over the pixel area.
      double expected = 0.0;
      for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
          const double fx = (2.0 * (x + (i + 0.5) / 8) / w - 1.0) * tan_half * w / h * 3.0;
          const double fy = (1.0 - 2.0 * (y + (j + 0.5) / 8) / h) * tan_half * 3.0;
          const double d2 = fx * fx + fy * fy + 4.0;
          expected += 0.6 / kPi * 10.0 * (2.0 / std::sqrt(d2)) / d2 / 64.0;
        }
      max_rel = std::max(max_rel, std::abs(r.beauty.at(x, y, 0) - expected) / expected);
    }
  EXPECT_LT(max_rel, 0.01);
}

TEST(ThinLensRender, UnbiasedMeanOfManyLowSampleRendersMatchesAHighSampleRender) {
  // A glossy, textured, defocused scene with an area light, a point light and one bounce.
  Scene scene;
  scene.textures.push_back(make_checker_texture(8));
  Material floor;
  floor.base_color = glm::vec3(0.7f, 0.6f, 0.5f);
  floor.base_color_texture = 0;
  floor.roughness = 0.3f;
  Material metal;
  metal.base_color = glm::vec3(0.9f);
  metal.metallic = 1.0f;
  metal.roughness = 0.15f;
  scene.materials = {floor, metal, make_emitter(glm::vec3(4.0f))};
  Mesh back = make_facing_rect(-3, 3, -2, 2, 5.0f, 0);
  Mesh card = make_facing_rect(-0.6f, 0.3f, -0.5f, 0.4f, 2.0f, 1);
  for (glm::vec3& p : card.positions) p.z += 0.3f * p.x;  // tilt it
  Mesh lamp = make_facing_rect(-0.5f, 0.5f, -0.5f, 0.5f, 0.0f, 2);
  for (glm::vec3& p : lamp.positions) p = glm::vec3(p.x, 1.5f, -3.0f + p.y);  // horizontal, facing down
  for (glm::vec3& n : lamp.normals) n = glm::vec3(0, -1, 0);
  std::swap(lamp.triangles[0].y, lamp.triangles[0].z);
  std::swap(lamp.triangles[1].y, lamp.triangles[1].z);
  scene.meshes = {back, card, lamp};
  PunctualLight light;
  light.position = glm::vec3(1.0f, 1.0f, -1.0f);
  light.intensity = 2.0f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  const SceneCamera sc = make_origin_camera(0.8f);
  const int w = 24, h = 16;
  // Independent low-count renders: their spread gives the standard error honestly, fireflies
  // included, so the test holds the difference to a z-score instead of a guessed tolerance.
  const int runs = 64, low_spp = 8, high_spp = 2048;
  std::vector<double> sums;
  std::vector<double> block_sums[24];  // 6 x 4 blocks of 4x4 pixels
  for (int run = 0; run < runs; ++run) {
    const RenderResult r = render(scene, sc, w, h, 2.0f, 0.1f, low_spp, 100 + run, 1);
    double s = 0.0;
    for (int by = 0; by < h / 4; ++by)
      for (int bx = 0; bx < w / 4; ++bx) {
        double b = 0.0;
        for (int y = by * 4; y < by * 4 + 4; ++y)
          for (int x = bx * 4; x < bx * 4 + 4; ++x) b += r.beauty.at(x, y, 1);
        block_sums[by * (w / 4) + bx].push_back(b);
        s += b;
      }
    sums.push_back(s);
  }
  const RenderResult high = render(scene, sc, w, h, 2.0f, 0.1f, high_spp, 7, 1);
  auto mean_and_se = [&](const std::vector<double>& v) {
    double m = 0.0, m2 = 0.0;
    for (double x : v) m += x / double(v.size());
    for (double x : v) m2 += (x - m) * (x - m) / double(v.size() - 1);
    // Standard error of the mean of the runs, and of one render with high_spp samples.
    return std::tuple<double, double, double>(m, std::sqrt(m2 / double(v.size())),
                                              std::sqrt(m2 * double(low_spp) / double(high_spp)));
  };
  double high_sum = 0.0;
  for (size_t p = 0; p < high.beauty.pixel_count(); ++p) high_sum += high.beauty.pixels[p * 4 + 1];
  const auto [m, se_runs, se_high] = mean_and_se(sums);
  const double z = (m - high_sum) / std::sqrt(se_runs * se_runs + se_high * se_high);
  std::printf("green sum: mean of %d x %d spp = %.4f +- %.4f, %d spp = %.4f +- %.4f, z = %.2f\n", runs, low_spp, m,
              se_runs, high_spp, high_sum, se_high, z);
  ASSERT_GT(high_sum, 1.0);
  EXPECT_LT(std::abs(z), 4.0);
  EXPECT_LT(se_runs / m, 0.01);  // precise enough that a 3% bias would fail
  int outliers = 0;
  for (int b = 0; b < 24; ++b) {
    const auto [bm, bse_runs, bse_high] = mean_and_se(block_sums[b]);
    double hb = 0.0;
    const int bx = b % (w / 4), by = b / (w / 4);
    for (int y = by * 4; y < by * 4 + 4; ++y)
      for (int x = bx * 4; x < bx * 4 + 4; ++x) hb += high.beauty.at(x, y, 1);
    const double zb = (bm - hb) / std::sqrt(bse_runs * bse_runs + bse_high * bse_high + 1e-12);
    outliers += std::abs(zb) > 4.0;
  }
  EXPECT_EQ(outliers, 0);
}

TEST(ThinLensRender, ResultDoesNotDependOnTheThreadCount) {
  const CheckerSetup s;
  const Scene scene = make_checker_scene(s);
  const auto ctx = make_scene_context(scene);
  const Camera cam = make_camera(make_origin_camera(0.3f), 40, 30, LensSettings{1.0f, 0.05f, 0, 0.0f});
  RenderParams p;
  p.width = 40;
  p.height = 30;
  p.spp = 8;
  p.threads = 1;
  const RenderResult one = render_stratified(*ctx, cam, p);
  p.threads = 2;
  const RenderResult two = render_stratified(*ctx, cam, p);
  EXPECT_EQ(one.beauty.pixels, two.beauty.pixels);
  // Progressive passes give the same image as one pass of the same total.
  StratifiedRender progressive(*ctx, cam, p);
  progressive.add_samples(3);
  progressive.add_samples(5);
  const RenderResult split = progressive.result();
  for (size_t i = 0; i < one.beauty.pixels.size(); ++i) ASSERT_NEAR(split.beauty.pixels[i], one.beauty.pixels[i], 1e-5f);
}

}  // namespace
}  // namespace fdof
