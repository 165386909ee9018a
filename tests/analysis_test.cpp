// The Fourier analysis on scenes with known answers: what runs, what it predicts where the
// answer is analytic, and that nothing goes non-finite at the extremes.
#include "core/analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/setup.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

using testing::make_checker_texture;
using testing::make_emitter;
using testing::make_facing_rect;
using testing::builtin_scene_view;
using testing::make_origin_camera;
using testing::SceneView;

bool ran(const AnalysisMaps& m, const std::string& stage) {
  return std::any_of(m.stages.begin(), m.stages.end(), [&](const StageTime& s) { return s.name == stage; });
}

void expect_finite_and_clamped(const AnalysisMaps& m, const AnalysisParams& p) {
  for (const auto& [name, img] : analysis_layers(m)) {
    ASSERT_EQ(img->width, m.width) << name;
    for (float v : img->pixels) ASSERT_TRUE(std::isfinite(v)) << name;
  }
  for (float v : m.density.pixels) {
    ASSERT_GE(v, p.min_image_spp * 0.999f);
    ASSERT_LE(v, p.max_image_spp * 1.001f);
  }
  for (float v : m.lens_spp.pixels) {
    ASSERT_GE(v, 1.0f);
    ASSERT_LE(v, float(p.max_lens_spp));
  }
  ASSERT_TRUE(std::isfinite(m.image_samples) && std::isfinite(m.primary_rays));
}

// A lit diffuse plane at `depth` with a checker of `cells` squares across 4 m, under a point light.
Scene make_plane_scene(float depth, int cells, bool textured) {
  Scene scene;
  if (textured) scene.textures.push_back(make_checker_texture(2));
  Material m;
  m.base_color = glm::vec3(0.8f);
  m.base_color_texture = textured ? 0 : -1;
  m.model = MaterialModel::specular_glossy;
  scene.materials.push_back(m);
  Mesh plane = make_facing_rect(-2.0f, 2.0f, -2.0f, 2.0f, depth, 0);
  for (glm::vec2& uv : plane.uvs) uv *= float(cells) / 2.0f;
  scene.meshes.push_back(plane);
  PunctualLight light;
  light.position = glm::vec3(0.0f, 0.0f, 0.0f);
  light.intensity = depth * depth;
  scene.lights.push_back(light);
  finalize_scene(scene);
  return scene;
}

AnalysisMaps run(const Scene& scene, float tan_half, int w, int h, float focus, float aperture, AnalysisParams p = {}) {
  const auto ctx = make_scene_context(scene);
  const Camera cam = make_camera(make_origin_camera(2.0f * std::atan(tan_half)), w, h, LensSettings{focus, aperture, 0, 0.0f});
  return analyze(*ctx, cam, p);
}

double mean(const Image& img, int x0, int y0, int x1, int y1) {
  double s = 0.0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) s += img.at(x, y, 0);
  return s / double((x1 - x0) * (y1 - y0));
}

TEST(Analysis, PinholeRunsNoLensStagesAndUsesOneLensSample) {
  const Scene scene = make_plane_scene(3.0f, 40, true);
  const AnalysisParams p;
  const AnalysisMaps m = run(scene, 0.3f, 80, 60, 3.0f, 0.0f, p);
  expect_finite_and_clamped(m, p);
  EXPECT_TRUE(ran(m, "depth"));
  EXPECT_TRUE(ran(m, "texture"));
  EXPECT_FALSE(ran(m, "coc"));
  EXPECT_FALSE(ran(m, "occlusion"));
  EXPECT_FALSE(ran(m, "spectra+aperture"));
  for (float v : m.lens_spp.pixels) ASSERT_EQ(v, 1.0f);
  for (float v : m.lens_variance.pixels) ASSERT_EQ(v, 0.0f);
}

TEST(Analysis, UntexturedScenesSkipTheTextureStage) {
  const AnalysisMaps m = run(make_plane_scene(3.0f, 40, false), 0.3f, 80, 60, 2.0f, 0.05f);
  EXPECT_FALSE(ran(m, "texture"));
  EXPECT_TRUE(ran(m, "occlusion"));
  EXPECT_TRUE(ran(m, "spectra+aperture"));
  // A flat, untextured, evenly lit plane: nothing varies, one lens sample does, no occluder anywhere.
  for (float v : m.occlusion.pixels) ASSERT_EQ(v, 0.0f);
}

TEST(Analysis, InFocusCheckerBandwidthIsConservativeAndNotWasteful) {
  // 40 squares across 4 m at 3 m, 80 px across: tan_half_x = 0.3 * 80/60 = 0.4 -> the plane spans
  // 2 * 0.4 * 3 = 2.4 m = 80 px: a square of 0.1 m is 3.33 px, the checker's fundamental period is 2
  // squares: 1 / 6.67 = 0.15 cycles per pixel, and its edges reach the pixel Nyquist 0.5.
  const AnalysisMaps m = run(make_plane_scene(3.0f, 40, true), 0.3f, 80, 60, 3.0f, 0.05f);
  const double b = mean(m.bandwidth, 20, 15, 60, 45);
  std::printf("in-focus checker: predicted bandwidth %.3f cycles/px (fundamental 0.15)\n", b);
  EXPECT_GE(b, 0.15);
  EXPECT_LE(b, 3.0 * 0.5);
}

TEST(Analysis, DefocusLowersBandwidthAndRaisesLensVariance) {
  const Scene scene = make_plane_scene(3.0f, 40, true);
  const AnalysisMaps focused = run(scene, 0.3f, 80, 60, 3.0f, 0.1f);
  // Focus at 0.5 m: the circle of confusion at 3 m is 0.1 * 2.5 / 1.5 * 100 px/rad = 16.7 px, two
  // and a half checker periods, past the jinc's first zero (pi * 16.7 * 0.15 = 7.9 > 3.83).
  const AnalysisMaps blurred = run(scene, 0.3f, 80, 60, 0.5f, 0.1f);
  const double bf = mean(focused.bandwidth, 20, 15, 60, 45), bb = mean(blurred.bandwidth, 20, 15, 60, 45);
  const double vf = mean(focused.lens_variance, 20, 15, 60, 45), vb = mean(blurred.lens_variance, 20, 15, 60, 45);
  const double nf = mean(focused.lens_spp, 20, 15, 60, 45), nb = mean(blurred.lens_spp, 20, 15, 60, 45);
  std::printf("focused: bandwidth %.3f, variance %.4g, n_l %.2f; defocused: %.3f, %.4g, %.2f\n", bf, vf, nf, bb, vb, nb);
  // A disk's transfer function (jinc^2) keeps side lobes at every frequency, so the 98th
  // percentile of a blurred checker's energy stays near its fundamental (the windowed-FFT
  // measurement agrees): the bandwidth must not grow; the lens variance must.
  EXPECT_LE(bb, 1.05 * bf);
  EXPECT_GT(vb, 10.0 * vf + 1e-6);
  EXPECT_GT(nb, nf);
  EXPECT_LT(nf, 2.0);  // an in-focus diffuse region needs few lens samples
}

// The depth map is drawn where the scene has no more triangles than the image has pixels, else
// traced; either way it is the traced rays' depths, to rounding but for pixel centres within
// rounding of a silhouette.
TEST(Analysis, DrawsTheDepthMapWhereTheSceneHasFewerTrianglesThanPixels) {
  for (const char* name : {"cubes", "kitchen"}) {
    const SceneView view = builtin_scene_view(name, 160, 120);
    const SceneContext& context = *view.context;
    const Camera& camera = view.camera;
    const AnalysisMaps m = analyze(context, camera, AnalysisParams{});
    // cubes: 78 triangles; the kitchen: 186,520, against 19,200 pixels.
    EXPECT_EQ(m.depth_drawn, std::string(name) == "cubes") << name;
    // Drawn, the stage traces only the cells' rays (grid 4: 40 x 30); traced, every pixel's.
    EXPECT_EQ(m.depth_rays, m.depth_drawn ? uint64_t(40 * 30) : uint64_t(160 * 120)) << name;
    EXPECT_LE(m.depth_rays, m.analysis_rays) << name;
    int differ = 0;
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x) {
        const std::optional<float> z = depth_at_pixel(context, camera, glm::vec2(float(x) + 0.5f, float(y) + 0.5f));
        const float got = m.depth.at(x, y, 0);
        if (!z) {
          differ += got < kMissDepth;
          continue;
        }
        differ += !(std::abs(got - *z) <= 1e-5f * *z);
      }
    EXPECT_LE(differ, 3) << name << (m.depth_drawn ? " (drawn)" : " (traced)");
  }
}

// The memory budget: the analysis holds at most 64 bytes per pixel beyond the image,
// its 7 float maps included, with the pose kept as the viewer keeps it (the depth map and the
// pixels' texture codes held for the next call) and the depth map drawn: the kitchen at
// 640x480 has fewer triangles (186,520) than pixels. Kept past its stage, the rasterizer's
// scratch alone is 21 bytes per pixel here.
TEST(Analysis, HoldsAtMost64BytesPerPixelWithItsMaps) {
  const SceneView view = builtin_scene_view("kitchen", 640, 480);
  const SceneContext& context = *view.context;
  const Camera& camera = view.camera;
  AnalysisCache cache;  // keep_pose
  const AnalysisMaps drawn = analyze(context, camera, AnalysisParams{}, cache);
  ASSERT_TRUE(drawn.depth_drawn);
  Camera refocused = camera;
  refocused.focus_distance *= 1.5f;
  const AnalysisMaps kept = analyze(context, refocused, AnalysisParams{}, cache);  // the pose kept
  for (const AnalysisMaps* m : {&drawn, &kept}) {
    const double pixels = double(m->width) * double(m->height);
    const double maps_bytes = 7.0 * 4.0 * pixels;
    EXPECT_LE((double(m->transient_bytes) + maps_bytes) / pixels, 64.0);
    EXPECT_GT(double(m->transient_bytes) / pixels, 8.0);  // the figure is measured, not left at 0
  }
}

TEST(Analysis, UnshadowedCellsTakeTheirVisibilityFromTheEvenCells) {
  // A plane lit by a point light at the camera: nothing casts a shadow, so only the cells on even
  // rows and columns trace a shadow ray (80x60 at grid 4: 20x15 cells, 10x8 of them even). The
  // plane's two triangles are drawn into the depth map, so the rays are the cells' 300 analysis
  // rays plus those 80.
  const AnalysisMaps m = run(make_plane_scene(3.0f, 40, false), 0.3f, 80, 60, 2.0f, 0.05f);
  EXPECT_TRUE(m.depth_drawn);
  EXPECT_EQ(m.analysis_rays, uint64_t(20 * 15 + 10 * 8));
  EXPECT_EQ(m.depth_rays, uint64_t(20 * 15));
}

TEST(Analysis, LensVarianceIsPerPixelAndFollowsTheSurfaceAcrossADepthEdge) {
  // A textured plane at 3 m in front of a textured plane at 6 m, the edge at the image centre,
  // focus at 6 m: the near plane is blurred (large variance), the far one sharp (small). The
  // edge-aware interpolation gives each pixel beside the edge its own surface's variance.
  Scene scene;
  scene.textures.push_back(make_checker_texture(2));
  Material m;
  m.base_color = glm::vec3(0.8f);
  m.base_color_texture = 0;
  scene.materials.push_back(m);
  Mesh near_plane = make_facing_rect(-50.0f, 0.0f, -50.0f, 50.0f, 3.0f, 0);
  for (glm::vec2& uv : near_plane.uvs) uv *= 200.0f;
  Mesh far_plane = make_facing_rect(-100.0f, 100.0f, -100.0f, 100.0f, 6.0f, 0);
  for (glm::vec2& uv : far_plane.uvs) uv *= 400.0f;
  scene.meshes.push_back(near_plane);
  scene.meshes.push_back(far_plane);
  PunctualLight light;
  light.intensity = 36.0f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  const int w = 160, h = 40;
  const AnalysisMaps a = run(scene, 0.1f, w, h, 6.0f, 0.06f);
  const float near_v = a.lens_variance.at(20, h / 2, 0), far_v = a.lens_variance.at(w - 20, h / 2, 0);
  EXPECT_GT(near_v, 10.0f * far_v + 1e-6f);
  // The first far pixels past the edge lie between a near cell's centre and a far one's: a plain
  // bilinear interpolation would give them a half and a quarter of the near level; the near
  // plane's circle there (coc(3 m) / 2 = 0.06 * 3 / 18 * 200 / 2 = 1 px) does not reach them.
  EXPECT_LT(a.lens_variance.at(w / 2, h / 2, 0), 0.1f * near_v);
  EXPECT_LT(a.lens_variance.at(w / 2 + 1, h / 2, 0), 0.1f * near_v);
  EXPECT_GT(a.lens_variance.at(w / 2 - 1, h / 2, 0), 0.5f * near_v);
}

TEST(Analysis, LensVarianceOfATextureIsPlacedPerPixelAtItsEdges) {
  // A plane at 3 m with a checker of 8-texel squares (albedo 0.2 and 1.0, 64x64 texels per
  // repeat, 0.18 m a square: 16 pixels), under a point light at the camera, focus 1.6 m: the
  // lens rays through a pixel cover a disk of 0.05 * (3 / 1.6 - 1) = 0.044 m (4 px) on the plane.
  // The analysis points (every 4th pixel) fall inside squares, yet a pixel on an edge sees both
  // colours: the variance of a half-and-half step, relative to L^2 + 0.01. A pixel at a
  // square's centre, 8 px from every edge, sees one colour: about nothing.
  Scene scene;
  Texture t;
  t.name = "checker8";
  t.width = t.height = 64;
  t.mag_filter = t.min_filter = TextureFilter::nearest;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float v = ((x / 8 + y / 8) % 2) ? 1.0f : 0.2f;
      t.texels.push_back(glm::vec4(v, v, v, 1.0f));
    }
  scene.textures.push_back(t);
  Material m;
  m.model = MaterialModel::specular_glossy;
  m.base_color = glm::vec3(1.0f);
  m.specular_color = glm::vec3(0.0f);
  m.base_color_texture = 0;
  scene.materials.push_back(m);
  Mesh plane = make_facing_rect(-1.44f, 1.44f, -1.44f, 1.44f, 3.0f, 0);
  for (glm::vec2& uv : plane.uvs) uv *= 2.0f;  // square edges at x, y = 0
  scene.meshes.push_back(plane);
  PunctualLight light;
  light.intensity = 9.0f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  const AnalysisMaps a = run(scene, 0.3f, 160, 120, 1.6f, 0.05f);
  // The image centre (80, 60) is the corner where four squares meet; squares' centres are 8 px
  // off both edges: (72, 52) and (88, 68). Pixel 79 (centre 79.5) lies on the vertical edge.
  const float edge = std::max(a.lens_variance.at(79, 52, 0), a.lens_variance.at(80, 52, 0));
  const float inside = std::max(a.lens_variance.at(72, 52, 0), a.lens_variance.at(88, 68, 0));
  const double l1 = 0.2 / M_PI, l2 = 1.0 / M_PI, mean = 0.5 * (l1 + l2);
  const double step = 0.25 * (l2 - l1) * (l2 - l1) / (mean * mean + 0.01);
  std::printf("checker edge: predicted %.4g (a step seen half and half: %.4g), square centre %.4g\n", edge, step, inside);
  EXPECT_GT(edge, 0.25 * step);
  EXPECT_LT(edge, 2.0 * step);
  EXPECT_LT(inside, 0.02 * edge);
}

TEST(Analysis, TargetErrorScalesLensSamplesByTheFourThirdsLaw) {
  const Scene scene = make_plane_scene(3.0f, 40, true);
  AnalysisParams p;
  p.target_error = 0.02f;
  p.max_lens_spp = 1 << 20;
  const AnalysisMaps a = run(scene, 0.3f, 80, 60, 1.0f, 0.1f, p);
  p.target_error = 0.01f;
  const AnalysisMaps b = run(scene, 0.3f, 80, 60, 1.0f, 0.1f, p);
  int checked = 0;
  for (size_t i = 0; i < a.lens_spp.pixels.size(); ++i) {
    if (a.lens_spp.pixels[i] <= 2.0f) continue;  // clamped at 1
    EXPECT_NEAR(b.lens_spp.pixels[i] / a.lens_spp.pixels[i], std::pow(2.0f, 4.0f / 3.0f), 1e-3f);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(Analysis, LensSamplesFollowTheVarianceMapAtEveryPixel) {
  // n_l = k (sigma^2)^(2/3) with k = E^(-4/3), clamped to [1, N_l], pixel by pixel, on cubes
  // (creases, shadows, textures, occluders). 83 pixels wide: rows are not a whole number of
  // the four-pixel groups the counts are computed in.
  const SceneView cubes = builtin_scene_view("cubes", 83, 61);
  AnalysisParams p;
  p.target_error = 0.1f;
  p.max_lens_spp = 64;
  const AnalysisMaps m = analyze(*cubes.context, cubes.camera, p);
  const double k = std::pow(double(p.target_error), -4.0 / 3.0);
  int low = 0, high = 0, between = 0;
  for (size_t i = 0; i < m.lens_spp.pixels.size(); ++i) {
    const double want = std::clamp(k * std::pow(double(m.lens_variance.pixels[i]), 2.0 / 3.0), 1.0, double(p.max_lens_spp));
    ASSERT_NEAR(m.lens_spp.pixels[i], want, 1e-4 * want) << "pixel " << i % 83 << ", " << i / 83;
    low += want == 1.0;
    high += want == double(p.max_lens_spp);
    between += want > 1.0 && want < double(p.max_lens_spp);
  }
  // Both clamps and the law between them are met somewhere.
  EXPECT_GT(low, 0);
  EXPECT_GT(high, 0);
  EXPECT_GT(between, 100);
}

TEST(Analysis, OcclusionBufferCoversTheEdgeBandWithinTheCircleOfConfusion) {
  // An emissive half-plane x < 0 at 2 m in front of a background at 6 m, focus on the background:
  // at the edge the circle of confusion at 2 m is 0.06 * 4 / 12 * ppr.
  Scene scene;
  scene.materials.push_back(make_emitter(glm::vec3(1.0f)));
  scene.materials.push_back(make_emitter(glm::vec3(0.25f)));
  scene.meshes.push_back(make_facing_rect(-50.0f, 0.0f, -50.0f, 50.0f, 2.0f, 0));
  scene.meshes.push_back(make_facing_rect(-100.0f, 100.0f, -100.0f, 100.0f, 6.0f, 1));
  finalize_scene(scene);
  const int w = 160, h = 40;
  const float tan_half = 0.1f;
  const AnalysisMaps m = run(scene, tan_half, w, h, 6.0f, 0.06f);
  const float ppr = 0.5f * float(h) / tan_half;
  const float radius = 0.5f * 0.06f * 4.0f / 12.0f * ppr;  // 2 px
  // The edge is at the image centre column.
  for (int x = 0; x < w; ++x) {
    const float d = std::abs(float(x) + 0.5f - 0.5f * float(w));
    const float occ = m.occlusion.at(x, h / 2, 0);
    if (d < radius) EXPECT_GT(occ, 0.0f) << "x " << x;            // inside the circle: found
    if (d > radius + 2.0f * 4.0f + 2.0f) EXPECT_EQ(occ, 0.0f) << "x " << x;  // beyond circle + cell slack: none
  }
  // The lens variance is highest at the edge.
  EXPECT_GT(m.lens_variance.at(w / 2, h / 2, 0), 10.0f * m.lens_variance.at(10, h / 2, 0) + 1e-6f);
}

TEST(Analysis, DeterministicAndIndependentOfThreads) {
  const Scene scene = make_plane_scene(3.0f, 40, true);
  AnalysisParams p;
  p.threads = 1;
  const AnalysisMaps a = run(scene, 0.3f, 80, 60, 1.5f, 0.05f, p);
  p.threads = 2;
  const AnalysisMaps b = run(scene, 0.3f, 80, 60, 1.5f, 0.05f, p);
  for (const auto& [name, img] : analysis_layers(a)) {
    const Image* other = nullptr;
    for (const auto& [n2, i2] : analysis_layers(b))
      if (n2 == name) other = i2;
    EXPECT_EQ(img->pixels, other->pixels) << name;
  }
}

TEST(Analysis, ExtremeSettingsStayFiniteAndWithinClamps) {
  const Scene scene = make_plane_scene(3.0f, 40, true);
  // Mirror and near-mirror materials, grazing planes and a zero-area triangle, in a second scene.
  Scene hard = scene;
  Material mirror;
  mirror.base_color = glm::vec3(1.0f);
  mirror.metallic = 1.0f;
  mirror.roughness = 0.0f;
  hard.materials.push_back(mirror);
  Mesh grazing = make_facing_rect(-1.0f, 1.0f, -1.0f, 1.0f, 2.0f, 1);
  for (glm::vec3& q : grazing.positions) q.z = -2.0f - 50.0f * (q.x + 1.0f);  // nearly edge-on
  hard.meshes.push_back(grazing);
  // A 1024x1024 black texture with one white texel (a single-texel feature), magnified.
  Texture speck;
  speck.name = "speck";
  speck.width = speck.height = 1024;
  speck.texels.assign(size_t(1024) * 1024, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  speck.texels[size_t(512) * 1024 + 512] = glm::vec4(1.0f);
  hard.textures.push_back(speck);
  Material specked;
  specked.base_color_texture = int(hard.textures.size()) - 1;
  hard.materials.push_back(specked);
  hard.meshes.push_back(make_facing_rect(-0.2f, 0.2f, -0.2f, 0.2f, 1.0f, int(hard.materials.size()) - 1));
  finalize_scene(hard);
  struct Case {
    float focus, aperture;
    AnalysisParams p;
  };
  std::vector<Case> cases;
  for (float focus : {1e-6f, 0.05f, 3.0f, 1e9f})
    for (float aperture : {0.0f, 1e-9f, 0.05f, 100.0f}) cases.push_back({focus, aperture, AnalysisParams{}});
  AnalysisParams extreme;
  extreme.target_error = 1e-6f;
  extreme.max_lens_spp = 1 << 20;
  extreme.max_image_spp = 1e6f;
  cases.push_back({1.0f, 0.05f, extreme});
  extreme.target_error = 1e9f;
  extreme.max_lens_spp = 1;
  extreme.max_image_spp = 1e-3f;
  extreme.min_image_spp = 1e-4f;
  cases.push_back({1.0f, 0.05f, extreme});
  for (const Case& c : cases)
    for (const Scene* s : std::initializer_list<const Scene*>{&scene, &hard}) {
      SCOPED_TRACE(::testing::Message() << "focus " << c.focus << " aperture " << c.aperture);
      const AnalysisMaps m = run(*s, 0.3f, 40, 30, c.focus, c.aperture, c.p);
      expect_finite_and_clamped(m, c.p);
    }
}

// One stiff case per test: each builds the scene that isolates it.
Scene lit(Scene scene) {
  PunctualLight light;
  light.position = glm::vec3(0.3f, 0.5f, 0.0f);
  light.intensity = 5.0f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  return scene;
}

TEST(AnalysisStability, GrazingPlane) {
  Scene scene;
  scene.materials.push_back(Material{});
  Mesh plane = make_facing_rect(-1.0f, 1.0f, -1.0f, 1.0f, 2.0f, 0);
  for (glm::vec3& q : plane.positions) q.z = -2.0f - 1000.0f * (q.x + 1.0f);  // 0.06 degrees from edge-on
  scene.meshes.push_back(plane);
  const AnalysisParams p;
  expect_finite_and_clamped(run(lit(scene), 0.3f, 40, 30, 2.0f, 0.05f, p), p);
}

TEST(AnalysisStability, SurfaceAndFocusNearZeroAndHuge) {
  Scene scene;
  scene.materials.push_back(Material{});
  scene.meshes.push_back(make_facing_rect(-1e-4f, 1e-4f, -1e-4f, 1e-4f, 1e-4f, 0));  // 0.1 mm away
  scene.meshes.push_back(make_facing_rect(-1e9f, 1e9f, -1e9f, 1e9f, 1e8f, 0));       // 1e8 m away
  const Scene s = lit(scene);
  const AnalysisParams p;
  for (float focus : {1e-6f, 1e-4f, 1.0f, 1e8f, 1e9f}) {
    SCOPED_TRACE(focus);
    expect_finite_and_clamped(run(s, 0.3f, 40, 30, focus, 0.05f, p), p);
  }
}

TEST(AnalysisStability, ZeroVarianceGivesOneLensSample) {
  // A uniform emitter in focus: nothing varies over the lens, sigma^2 ~ 0, and n_l = 1 exactly.
  Scene scene;
  scene.materials.push_back(make_emitter(glm::vec3(1.0f)));
  scene.meshes.push_back(make_facing_rect(-100.0f, 100.0f, -100.0f, 100.0f, 3.0f, 0));
  finalize_scene(scene);
  const AnalysisParams p;
  const AnalysisMaps m = run(scene, 0.3f, 40, 30, 3.0f, 0.05f, p);
  expect_finite_and_clamped(m, p);
  for (float v : m.lens_variance.pixels) ASSERT_LT(v, 1e-3f);
  for (float v : m.lens_spp.pixels) ASSERT_EQ(v, 1.0f);
}

TEST(AnalysisStability, MirrorBrdf) {
  Scene scene;
  Material mirror;
  mirror.base_color = glm::vec3(1.0f);
  mirror.metallic = 1.0f;
  mirror.roughness = 0.0f;
  scene.materials.push_back(mirror);
  scene.meshes.push_back(make_facing_rect(-2.0f, 2.0f, -2.0f, 2.0f, 2.0f, 0));
  AnalysisParams p;
  p.max_lens_spp = 2500;
  const AnalysisMaps m = run(lit(scene), 0.3f, 40, 30, 1.0f, 0.05f, p);
  expect_finite_and_clamped(m, p);
}

TEST(AnalysisStability, SingleTexelFeatureRaisesTheBandwidthWhereItIs) {
  Scene scene;
  Texture speck;
  speck.name = "speck";
  speck.width = speck.height = 256;
  speck.texels.assign(size_t(256) * 256, glm::vec4(0.2f, 0.2f, 0.2f, 1.0f));
  speck.texels[size_t(128) * 256 + 128] = glm::vec4(1.0f);
  scene.textures.push_back(speck);
  Material m;
  m.base_color = glm::vec3(1.0f);
  m.base_color_texture = 0;
  m.model = MaterialModel::specular_glossy;
  scene.materials.push_back(m);
  scene.meshes.push_back(make_facing_rect(-1.0f, 1.0f, -1.0f, 1.0f, 2.0f, 0));  // the plane fills the view
  const AnalysisParams p;
  const AnalysisMaps maps = run(lit(scene), 0.3f, 80, 60, 2.0f, 0.0f, p);
  expect_finite_and_clamped(maps, p);
  // The speck is at the image centre; a corner has only the constant part of the texture.
  EXPECT_GT(maps.bandwidth.at(40, 30, 0), 2.0f * maps.bandwidth.at(4, 4, 0));
}

TEST(AnalysisStability, ZeroAreaTrianglesAreHarmless) {
  Scene scene;
  scene.materials.push_back(Material{});
  Mesh m = make_facing_rect(-1.0f, 1.0f, -1.0f, 1.0f, 2.0f, 0);
  m.positions.push_back(glm::vec3(0.0f, 0.0f, -1.0f));
  m.normals.push_back(glm::vec3(0, 0, 1));
  m.uvs.push_back(glm::vec2(0.5f));
  const unsigned v = unsigned(m.positions.size() - 1);
  m.triangles.push_back(glm::uvec3(v, v, v));  // a point
  m.triangles.push_back(glm::uvec3(0, 1, 1));  // a segment
  scene.meshes.push_back(m);
  const AnalysisParams p;
  expect_finite_and_clamped(run(lit(scene), 0.3f, 40, 30, 2.0f, 0.05f, p), p);
}

}  // namespace
}  // namespace fdof

namespace fdof {
namespace {

void expect_same_maps(const AnalysisMaps& a, const AnalysisMaps& b, const char* what) {
  const auto la = analysis_layers(a), lb = analysis_layers(b);
  ASSERT_EQ(la.size(), lb.size());
  for (size_t i = 0; i < la.size(); ++i) EXPECT_EQ(la[i].second->pixels, lb[i].second->pixels) << what << ": " << la[i].first;
  EXPECT_EQ(a.image_samples, b.image_samples) << what;
  EXPECT_EQ(a.primary_rays, b.primary_rays) << what;
}

// The viewer's focus and aperture drags: with the pose unchanged the cache's depth map, visible
// points and shadows serve, no ray is traced, and the maps are a fresh call's, bit for bit.
TEST(Analysis, FocusAndApertureChangesReuseThePoseAndGiveAFreshCallsMaps) {
  const SceneView cubes = builtin_scene_view("cubes", 160, 120);
  const auto& ctx = cubes.context;
  Camera cam = cubes.camera;
  ASSERT_GT(cam.aperture_radius, 0.0f);
  AnalysisCache cache;
  const AnalysisMaps first = analyze(*ctx, cam, {}, cache);
  EXPECT_TRUE(ran(first, "depth") && ran(first, "illumination") && ran(first, "texture"));
  EXPECT_GT(first.analysis_rays, 0u);

  const auto check = [&](const Camera& c, const char* what, bool pose_kept) {
    const AnalysisMaps kept = analyze(*ctx, c, {}, cache);
    const AnalysisMaps fresh = analyze(*ctx, c, {});
    expect_same_maps(kept, fresh, what);
    EXPECT_EQ(ran(kept, "depth"), !pose_kept) << what;
    EXPECT_EQ(ran(kept, "coc"), pose_kept) << what;
    EXPECT_EQ(ran(kept, "illumination"), !pose_kept) << what;
    EXPECT_FALSE(ran(kept, "texture")) << what << ": the pyramids are built once";
    if (pose_kept) EXPECT_EQ(kept.analysis_rays, 0u) << what;
    EXPECT_TRUE(ran(fresh, "depth")) << what;
  };
  Camera c = cam;
  c.focus_distance = cam.focus_distance * 0.5f;
  check(c, "nearer focus", true);
  c.aperture_radius = cam.aperture_radius * 3.0f;
  check(c, "wider aperture", true);
  c.aperture_radius = 0.0f;
  check(c, "pinhole", true);
  c.aperture_radius = cam.aperture_radius;
  c.focus_distance = 1e30f;
  check(c, "focus at infinity", true);
  // A new pose: everything again, and the cache then serves the new pose.
  c.origin += glm::vec3(0.1f, 0.0f, 0.0f);
  check(c, "moved camera", false);
  c.focus_distance = cam.focus_distance;
  check(c, "moved camera, focus back", true);
  // Another image size is another pose.
  c.width = 80;
  c.height = 60;
  check(c, "smaller image", false);
}

// The kept per-pixel texture reads (each pixel's plane and its two-texel variance) where a
// cell's lens texture changes with the blur: a fine low-contrast base colour wins at small
// blurs, a coarse high-contrast emission at large ones. Over a sweep of the focus with the pose
// kept, every call's maps are a fresh call's.
TEST(Analysis, KeptTextureReadsFollowTheTextureTheBlurPicks) {
  Scene scene;
  Texture fine = make_checker_texture(64);
  for (glm::vec4& t : fine.texels) t = glm::vec4(glm::vec3(0.4f + 0.2f * t.x), 1.0f);
  scene.textures.push_back(fine);
  scene.textures.push_back(make_checker_texture(2));
  Material m;
  m.base_color = glm::vec3(0.8f);
  m.base_color_texture = 0;
  m.emissive_factor = glm::vec3(0.5f);
  m.emissive_texture = 1;
  scene.materials.push_back(m);
  Mesh plane = make_facing_rect(-2.0f, 2.0f, -2.0f, 2.0f, 3.0f, 0);
  for (glm::vec2& uv : plane.uvs) uv *= 8.0f;
  scene.meshes.push_back(plane);
  PunctualLight light;
  light.intensity = 9.0f;
  scene.lights.push_back(light);
  finalize_scene(scene);
  const auto ctx = make_scene_context(scene);
  AnalysisCache cache;
  int calls = 0;
  for (const float focus : {2.9f, 1.0f, 2.5f, 6.0f, 2.95f, 0.5f, 3.2f, 20.0f, 2.8f}) {
    const Camera cam = make_camera(make_origin_camera(2.0f * std::atan(0.3f)), 96, 72, LensSettings{focus, 0.1f, 0, 0.0f});
    const AnalysisMaps kept = analyze(*ctx, cam, {}, cache);
    EXPECT_EQ(ran(kept, "depth"), calls == 0);
    expect_same_maps(kept, analyze(*ctx, cam, {}), ("focus " + std::to_string(focus)).c_str());
    ++calls;
  }
}

}  // namespace
}  // namespace fdof
