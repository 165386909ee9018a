// The adaptive renderer (method fourier) against the stratified method on the built-in
// scenes: convergence as the target error halves, lower error at an equal number of primary
// rays, determinism, budgets and clamps. Direct lighting only (--bounces 0, as in the paper's
// figures): one-bounce references at test sizes are dominated by fireflies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "core/adaptive.h"
#include "core/metrics.h"
#include "core/render_output.h"
#include "core/setup.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

using LoadedScene = testing::SceneView;

std::unique_ptr<LoadedScene> load(const std::string& name, int width, int height) {
  return std::make_unique<LoadedScene>(testing::builtin_scene_view(name, width, height));
}

Image reference_rgb(const LoadedScene& s, int spp, const Camera& camera) {
  RenderParams p;
  p.width = camera.width;
  p.height = camera.height;
  p.spp = spp;
  p.bounces = 0;
  p.seed = 1234;  // independent of the renders compared against it
  return beauty_rgb(render_stratified(*s.context, camera, p).beauty);
}

Image reference_rgb(const LoadedScene& s, int spp) { return reference_rgb(s, spp, s.camera); }

Camera pinhole_of(const Camera& camera) {
  Camera pinhole = camera;
  pinhole.aperture_radius = 0.0f;
  return pinhole;
}

FourierParams fourier_params(float target_error) {
  FourierParams fp;
  fp.analysis.target_error = target_error;
  fp.bounces = 0;
  return fp;
}

// Passes on below E until `rays` primary rays: a render by ray budget, as `--ray-budget` runs.
FourierParams budget_params(uint64_t rays, uint64_t seed) {
  FourierParams fp = fourier_params(0.01f);
  fp.stop_at_target = false;
  fp.ray_budget = rays;
  fp.analysis.seed = seed;
  return fp;
}

bool all_finite(const Image& image) {
  for (float v : image.pixels)
    if (!std::isfinite(v)) return false;
  return true;
}

TEST(FourierRender, ConvergesToTheReferenceAsTheTargetErrorHalves) {
  // From E = 0.4: the 0.8 pass is a preview whose error is the sparse reconstruction's.
  const auto s = load("cubes", 64, 48);
  const Image reference = reference_rgb(*s, 4096);
  double previous = INFINITY;
  uint64_t previous_rays = 0;
  for (float e : {0.4f, 0.2f, 0.1f, 0.05f, 0.025f}) {
    FourierParams fp = fourier_params(e);
    fp.first_pass_error = 0.4f;
    const RenderResult r = render_fourier(*s->context, s->camera, fp);
    const double err = relative_mse(beauty_rgb(r.beauty), reference);
    std::printf("  E %.3f: relMSE %.5f, %llu primary rays\n", double(e), err, (unsigned long long)r.stats.rays.camera);
    EXPECT_TRUE(all_finite(r.beauty));
    EXPECT_LT(err, previous) << "E " << e;
    EXPECT_GT(r.stats.rays.camera, previous_rays) << "E " << e;
    previous = err;
    previous_rays = r.stats.rays.camera;
  }
}

// At the primary rays fourier used, stratified with as many rays per pixel does worse: the
// median over seeds, since on the kitchen a few pixels (the bokeh of small bright emitters)
// hold most of any render's relMSE and decide a single comparison by luck.
void expect_fourier_beats_stratified_at_equal_rays(const std::string& scene, float target_error, int width, int height,
                                                   int reference_spp, std::vector<uint64_t> seeds) {
  const auto s = load(scene, width, height);
  const Image reference = reference_rgb(*s, reference_spp);
  const double pixels = double(s->camera.width) * double(s->camera.height);
  std::vector<double> err_f, err_s;
  for (uint64_t seed : seeds) {
    FourierParams fp = fourier_params(target_error);
    fp.analysis.seed = seed;
    const RenderResult f = render_fourier(*s->context, s->camera, fp);
    RenderParams p;
    p.width = s->camera.width;
    p.height = s->camera.height;
    p.bounces = 0;
    p.seed = seed;
    p.spp = std::max(1, int(std::lround(double(f.stats.rays.camera) / pixels)));
    const RenderResult st = render_stratified(*s->context, s->camera, p);
    err_f.push_back(relative_mse(beauty_rgb(f.beauty), reference));
    err_s.push_back(relative_mse(beauty_rgb(st.beauty), reference));
    std::printf("  %s seed %llu: fourier relMSE %.5f with %llu primary rays; stratified %.5f with %llu\n", scene.c_str(),
                (unsigned long long)seed, err_f.back(), (unsigned long long)f.stats.rays.camera, err_s.back(),
                (unsigned long long)st.stats.rays.camera);
    EXPECT_GE(double(st.stats.rays.camera), 0.95 * double(f.stats.rays.camera));
  }
  std::sort(err_f.begin(), err_f.end());
  std::sort(err_s.begin(), err_s.end());
  EXPECT_LT(err_f[err_f.size() / 2], err_s[err_s.size() / 2]);
}

TEST(FourierRender, BeatsStratifiedAtEqualPrimaryRaysOnCubes) {
  expect_fourier_beats_stratified_at_equal_rays("cubes", 0.1f, 160, 120, 1024, {0});
}

// At 320x240: at 160x120 the kitchen is 83% in focus (circles of confusion under a pixel),
// where fourier has nothing to gain over stratified and loses to it (docs/adaptive.md,
// "Measured").
TEST(FourierRender, BeatsStratifiedAtEqualPrimaryRaysOnKitchen) {
  expect_fourier_beats_stratified_at_equal_rays("kitchen", 0.1f, 320, 240, 1024, {0, 1, 2});
}

TEST(FourierRender, IsDeterministicAndIndependentOfTheThreadCount) {
  const auto s = load("cubes", 64, 48);
  FourierParams one = fourier_params(0.1f), two = fourier_params(0.1f);
  one.analysis.threads = 1;
  two.analysis.threads = 2;
  const RenderResult a = render_fourier(*s->context, s->camera, one);
  const RenderResult b = render_fourier(*s->context, s->camera, two);
  ASSERT_EQ(a.beauty.pixels.size(), b.beauty.pixels.size());
  EXPECT_EQ(a.beauty.pixels, b.beauty.pixels);
  EXPECT_EQ(a.stats.rays.camera, b.stats.rays.camera);
  FourierParams other = one;
  other.analysis.seed = 99;
  const RenderResult c = render_fourier(*s->context, s->camera, other);
  EXPECT_NE(a.beauty.pixels, c.beauty.pixels);
}

TEST(FourierRender, PassesReuseEverySampleAndFollowTheSchedule) {
  const auto s = load("cubes", 64, 48);
  FourierParams fp = fourier_params(0.05f);
  fp.first_pass_error = 0.4f;
  FourierRender render(*s->context, s->camera, fp);
  render.run();
  const auto& passes = render.passes();
  ASSERT_EQ(passes.size(), 7u);  // 0.4, 0.28, 0.2, 0.14, 0.1, 0.071, 0.05
  for (size_t i = 0; i < passes.size(); ++i) {
    EXPECT_NEAR(passes[i].target_error, 0.05f * std::exp2(float(passes.size() - 1 - i) / 2.0f), 1e-6f);
    if (i > 0) {
      EXPECT_GE(passes[i].image_samples, passes[i - 1].image_samples);
      EXPECT_GT(passes[i].primary_rays, passes[i - 1].primary_rays);
      EXPECT_GT(passes[i].seconds, passes[i - 1].seconds);
    }
  }
  // Every sample's lens count within its clamp; the sample map counts every sample.
  for (uint32_t n : render.sample_lens_counts()) {
    EXPECT_GE(n, 1u);
    EXPECT_LE(n, uint32_t(fp.analysis.max_lens_spp));
  }
  double counted = 0.0;
  for (float v : render.samples_per_pixel().pixels) counted += v;
  EXPECT_EQ(uint64_t(counted), render.stats().image_samples);
  uint64_t lens_total = 0;
  for (uint32_t n : render.sample_lens_counts()) lens_total += n;
  // The lens samples' rays and the analysis's camera rays (its cells' where the depth map was
  // drawn, as for cubes' 78 triangles: 16 x 12 of them at grid 4).
  EXPECT_TRUE(render.maps().depth_drawn);
  EXPECT_EQ(render.maps().depth_rays, uint64_t(16 * 12));
  EXPECT_EQ(lens_total + render.maps().depth_rays, render.stats().rays.camera);
  // The ray map holds every camera ray the passes traced (the tracer's count), each pixel
  // between its samples' count and N_l rays for each.
  const Image rays = render.rays_per_pixel(), samples = render.samples_per_pixel();
  double rays_counted = 0.0;
  for (size_t p = 0; p < rays.pixels.size(); ++p) {
    rays_counted += rays.pixels[p];
    EXPECT_GE(rays.pixels[p], samples.pixels[p]);
    EXPECT_LE(rays.pixels[p], samples.pixels[p] * float(fp.analysis.max_lens_spp));
  }
  EXPECT_EQ(uint64_t(rays_counted), render.stats().rays.camera - render.maps().depth_rays);
}

// What `fdof analyze` prints as the render's plan: the image samples the render places at each E
// (the density scaled and made safe, as its last pass places it), and where one pass is all
// (E at the first pass's error, no noise measured yet) its primary rays too, in expectation.
// Before, it printed the density map's sum whatever the E: 1.2 to 5.5 times off.
TEST(FourierRender, TheAnalysisEstimateIsWhatTheRenderPlaces) {
  const auto s = load("cubes", 128, 96);
  for (const float e : {1.6f, 0.4f, 0.1f}) {
    const FourierParams fp = fourier_params(e);
    FourierRender render(*s->context, s->camera, fp);
    render.run();
    const FourierEstimate planned = estimate_fourier_render(render.maps(), fp, true);
    const double samples = double(render.stats().image_samples), rays = double(render.stats().rays.camera);
    std::printf("  E %.2f: image samples %.0f planned %.0f, primary rays %.0f planned %.0f\n", double(e), samples,
                planned.image_samples, rays, planned.primary_rays);
    EXPECT_NEAR(planned.image_samples, samples, 0.05 * samples) << "E " << e;
    if (e == fp.first_pass_error) {
      ASSERT_EQ(render.passes().size(), 1u);
      EXPECT_NEAR(planned.primary_rays, rays, 0.05 * rays) << "E " << e;
    }
    // Every image sample takes a lens sample at least, and the analysis's camera rays are in.
    EXPECT_GE(planned.primary_rays, planned.image_samples + double(render.maps().depth_rays)) << "E " << e;
  }
}

// The viewer's worker takes each pass's image (moved, not copied): the same image as result()
// gives, and a result() after it reconstructs the same image again.
TEST(FourierRender, TakenResultIsTheResultAndIsMadeAgainWhenAskedFor) {
  const auto s = load("cubes", 64, 48);
  FourierParams fp = fourier_params(0.2f);
  fp.first_pass_error = 0.4f;
  FourierRender kept(*s->context, s->camera, fp), taken(*s->context, s->camera, fp);
  for (int pass = 0; pass < 2; ++pass) {
    ASSERT_TRUE(kept.run_pass());
    ASSERT_TRUE(taken.run_pass());
    const RenderResult want = kept.result();
    const RenderResult got = taken.take_result();
    ASSERT_EQ(got.beauty.width, 64);
    EXPECT_EQ(got.beauty.pixels, want.beauty.pixels) << "pass " << pass;
    EXPECT_EQ(got.normal.pixels, want.normal.pixels) << "pass " << pass;
    EXPECT_EQ(got.albedo.pixels, want.albedo.pixels) << "pass " << pass;
    EXPECT_EQ(got.depth.pixels, want.depth.pixels) << "pass " << pass;
    EXPECT_GT(got.stats.stage_seconds("reconstruction"), 0.0);
  }
  // Taken, then asked for again: reconstructed anew, the same image, its time counted again.
  const double before = taken.stats().stage_seconds("reconstruction");
  const RenderResult again = taken.result();
  EXPECT_EQ(again.beauty.pixels, kept.result().beauty.pixels);
  EXPECT_GT(again.stats.stage_seconds("reconstruction"), before);
  // Asked for twice without a pass between: kept, not made again.
  const double once = again.stats.stage_seconds("reconstruction");
  EXPECT_EQ(taken.result().stats.stage_seconds("reconstruction"), once);
}

TEST(FourierRender, StopsAfterTheLastPassThatFitsTheRayBudget) {
  const auto s = load("cubes", 64, 48);
  FourierParams fp = fourier_params(0.05f);
  fp.stop_at_target = false;
  fp.ray_budget = 200000;
  FourierRender render(*s->context, s->camera, fp);
  render.run();
  EXPECT_LE(render.stats().rays.camera, fp.ray_budget);
  EXPECT_GT(render.plan_next_pass().primary_rays + render.stats().rays.camera, fp.ray_budget);
  EXPECT_GE(render.passes().size(), 2u);
}

TEST(FourierRender, PinholeAndExtremeClampsStayFinite) {
  const auto s = load("cubes", 48, 36);
  Camera pinhole = s->camera;
  pinhole.aperture_radius = 0.0f;
  for (const auto& [e, nl] : std::vector<std::pair<float, int>>{{1e9f, 1}, {0.3f, 1}, {0.2f, 4}, {1e-9f, 2}}) {
    FourierParams fp = fourier_params(e);
    fp.analysis.max_lens_spp = nl;
    FourierRender render(*s->context, pinhole, fp);
    render.run();
    const RenderResult r = render.result();
    EXPECT_TRUE(all_finite(r.beauty)) << e;
    for (uint32_t n : render.sample_lens_counts()) EXPECT_LE(n, uint32_t(nl));
    EXPECT_GT(r.stats.image_samples, 0u);
  }
}

TEST(FourierRender, LensCountsFollowEquationSix) {
  // n_l = E^(-4/3) (sigma^2)^(2/3), clamped to [1, N_l]; a pinhole needs one.
  EXPECT_NEAR(lens_samples_for(0.01f, 0.1f, 256, true), std::pow(0.1f, -4.0f / 3.0f) * std::pow(0.01f, 2.0f / 3.0f), 1e-3);
  EXPECT_FLOAT_EQ(lens_samples_for(1.0f, 0.001f, 256, true), 256.0f);
  EXPECT_FLOAT_EQ(lens_samples_for(1e-12f, 0.1f, 256, true), 1.0f);
  EXPECT_FLOAT_EQ(lens_samples_for(1.0f, 0.001f, 256, false), 1.0f);
  EXPECT_FLOAT_EQ(noise_samples_for(0.04f, 0.1f, 256), 4.0f);
  // Halving E multiplies the lens count by 2^(4/3) until the clamp.
  EXPECT_NEAR(lens_samples_for(0.04f, 0.05f, 4096, true) / lens_samples_for(0.04f, 0.1f, 4096, true), std::exp2(4.0f / 3.0f), 1e-3);
}

// Neyman's allocation against each sample's own noise at E, on two kinds of samples: noisy ones
// where samples are dense (n = 40 at 2 per pixel) and quiet ones where they are sparse (n = 4 at
// 0.1 per pixel, each standing for 10 pixels). The same summed error sum n / (rho m) as the
// equal-error counts, with the fewest lens samples any allocation needs for it,
// (sum sqrt(n / rho))^2 / error: a quarter of the equal-error counts' 4,400.
TEST(FourierRender, NeymansAllocationGivesTheImagesErrorWithTheFewestRays) {
  std::vector<LensAsk> asks;
  for (int i = 0; i < 100; ++i) asks.push_back({1.0f, 40.0f, 2.0f});
  for (int i = 0; i < 100; ++i) asks.push_back({1.0f, 4.0f, 0.1f});
  // The summed error and the lens samples of the asks at a scale (0: equal error) and cap.
  const auto tally = [](const std::vector<LensAsk>& of, double scale, int n_max) {
    double total = 0.0, error = 0.0;
    for (const LensAsk& a : of) {
      const double m = allocated_noise_samples(a, scale, n_max);
      total += m;
      error += double(a.noise_count) / (double(a.density) * m);
    }
    return std::pair{total, error};
  };
  const int n_max = 1024;
  const double scale = neyman_noise_scale(asks, n_max);
  const auto [equal_total, equal_error] = tally(asks, 0.0, n_max);
  const auto [total, error] = tally(asks, scale, n_max);
  double roots = 0.0;
  for (const LensAsk& a : asks) roots += std::sqrt(double(a.noise_count) / double(a.density));
  EXPECT_FLOAT_EQ(allocated_noise_samples(asks[0], 0.0, n_max), 40.0f);  // scale 0: the ask itself
  EXPECT_NEAR(equal_total, 4400.0, 1e-9);
  EXPECT_NEAR(error, equal_error, 1e-3 * equal_error);
  EXPECT_NEAR(total, roots * roots / equal_error, 1e-3 * total);
  EXPECT_LT(total, 0.3 * equal_total);
  // In proportion to sqrt(n / rho): the sparse, quiet samples get more than the dense, noisy ones.
  EXPECT_NEAR(allocated_noise_samples(asks[100], scale, n_max) / allocated_noise_samples(asks[0], scale, n_max),
              std::sqrt((4.0 / 0.1) / (40.0 / 2.0)), 1e-4);
  // With the clamps binding (N_l = 8 holds the equal-error counts of 40 at 8, and 500 counts
  // under 1 are raised to it), the same error still, and fewer samples.
  std::vector<LensAsk> clamped = asks;
  for (int i = 0; i < 500; ++i) clamped.push_back({1.0f, 0.05f, 4.0f});
  const double clamped_scale = neyman_noise_scale(clamped, 8);
  const auto [clamped_equal_total, clamped_equal_error] = tally(clamped, 0.0, 8);
  const auto [clamped_total, clamped_error] = tally(clamped, clamped_scale, 8);
  EXPECT_NEAR(clamped_error, clamped_equal_error, 1e-3 * clamped_equal_error);
  EXPECT_LT(clamped_total, clamped_equal_total);
  // The same with a sample whose variance was not finite among them (n = 1e30, at N_l either
  // way): the others' error is held as before. Its error summed with theirs swamped them: 26%
  // too high.
  std::vector<LensAsk> with_outlier = clamped;
  with_outlier.push_back({1.0f, 1e30f, 1.0f});
  const double outlier_scale = neyman_noise_scale(with_outlier, 8);
  EXPECT_NEAR(tally(clamped, outlier_scale, 8).second, clamped_equal_error, 1e-3 * clamped_equal_error);
  // A sample whose variance was not finite (n = 1e30, at N_l either way) leaves the others' counts
  // as they were; summed as plain errors it swamped them and every other sample got 1.
  std::vector<LensAsk> outlier(10000, LensAsk{1.0f, 50.0f, 1.0f});
  const double without = neyman_noise_scale(outlier, 256);
  outlier.push_back({1.0f, noise_samples_unclamped(std::numeric_limits<float>::infinity(), 0.1f), 1.0f});
  EXPECT_FLOAT_EQ(outlier.back().noise_count, 1e30f);
  const double with = neyman_noise_scale(outlier, 256);
  EXPECT_NEAR(allocated_noise_samples(outlier[0], with, 256), allocated_noise_samples(outlier[0], without, 256), 1e-2);
  EXPECT_NEAR(allocated_noise_samples(outlier[0], with, 256), 50.0f, 0.05f);  // one kind: equal error
  EXPECT_FLOAT_EQ(allocated_noise_samples(outlier.back(), with, 256), 256.0f);
  // Nothing measured: no scale, each count its clamp's 1.
  EXPECT_EQ(neyman_noise_scale(std::vector<LensAsk>(10, LensAsk{1.0f, 0.0f, 1.0f}), n_max), 0.0);
  EXPECT_EQ(neyman_noise_scale({}, n_max), 0.0);
  EXPECT_FLOAT_EQ(allocated_noise_samples({1.0f, 0.0f, 1.0f}, 0.0, n_max), 1.0f);
}

TEST(FourierRender, ALastPassFittedToTheRayBudgetUsesMostOfIt) {
  // The scheduled passes grow about 2.5 times each, so stopping after the last that fits left
  // up to 60% of a budget unspent; the last pass is fitted to what is left. Budgets at several
  // points between two scheduled passes.
  const auto s = load("cubes", 64, 48);
  for (uint64_t budget : {90000ull, 150000ull, 200000ull, 260000ull}) {
    FourierParams fp = fourier_params(0.05f);
    fp.stop_at_target = false;
    fp.ray_budget = budget;
    FourierRender render(*s->context, s->camera, fp);
    render.run();
    const uint64_t rays = render.stats().rays.camera;
    EXPECT_LE(rays, budget);
    EXPECT_GE(double(rays), 0.85 * double(budget)) << "budget " << budget;
    // The fitted pass lies between the scheduled ones: its error above the next one's.
    const auto& passes = render.passes();
    ASSERT_GE(passes.size(), 2u);
    for (size_t i = 1; i < passes.size(); ++i) EXPECT_LT(passes[i].target_error, passes[i - 1].target_error);
    EXPECT_TRUE(render.finished());
  }
}

}  // namespace
}  // namespace fdof

namespace fdof {
namespace {

// Extreme lens, focus, size and clamp settings: every layer finite, every count within its
// clamp, and the render finishing.
TEST(FourierStability, ExtremeSettingsStayFiniteAndWithinClamps) {
  Scene scene = load_scene(std::string(FDOF_SOURCE_DIR) + "/assets/scenes/cubes/cubes.gltf");
  const auto context = make_scene_context(scene);
  struct Case {
    const char* what;
    int width, height;
    float focus_m, aperture_m;
    float max_image_spp;
    int max_lens_spp;
    float target_error;
  };
  const std::vector<Case> cases = {
      {"pinhole", 32, 24, 3.0f, 0.0f, 4.0f, 256, 0.1f},
      {"aperture 1e-9 m", 32, 24, 3.0f, 1e-9f, 4.0f, 256, 0.1f},
      {"aperture larger than the scene", 32, 24, 3.0f, 50.0f, 4.0f, 64, 0.2f},
      {"focus 1e-6 m", 32, 24, 1e-6f, 0.04f, 4.0f, 64, 0.2f},
      {"focus 1e9 m", 32, 24, 1e9f, 0.04f, 4.0f, 64, 0.2f},
      {"1x1 image", 1, 1, 3.0f, 0.04f, 4.0f, 64, 0.1f},
      {"7x3 image", 7, 3, 3.0f, 0.04f, 4.0f, 64, 0.1f},
      {"N_s tiny", 32, 24, 3.0f, 0.04f, 1e-6f, 64, 0.1f},
      {"N_s 1e6", 16, 12, 3.0f, 0.04f, 1e6f, 16, 0.2f},
      {"N_l 1", 32, 24, 3.0f, 0.04f, 4.0f, 1, 0.1f},
      {"N_l 1e6", 16, 12, 3.0f, 0.04f, 4.0f, 1000000, 0.4f},
      {"E 1e9", 32, 24, 3.0f, 0.04f, 4.0f, 64, 1e9f},
      {"E 1e-9", 8, 6, 3.0f, 0.04f, 4.0f, 4, 1e-9f},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    LensSettings lens;
    lens.focus_distance = c.focus_m;
    lens.aperture_diameter = c.aperture_m;
    const Camera camera = make_camera(scene.cameras.at(0), c.width, c.height, lens);
    FourierParams fp = fourier_params(c.target_error);
    fp.analysis.max_image_spp = c.max_image_spp;
    fp.analysis.min_image_spp = std::min(fp.analysis.min_image_spp, c.max_image_spp);
    fp.analysis.max_lens_spp = c.max_lens_spp;
    FourierRender render(*context, camera, fp);
    render.run();
    const RenderResult r = render.result();
    EXPECT_TRUE(all_finite(r.beauty));
    EXPECT_TRUE(all_finite(r.normal));
    EXPECT_TRUE(all_finite(r.albedo));
    EXPECT_TRUE(all_finite(render.samples_per_pixel()));
    for (const auto& [name, image] : analysis_layers(render.maps())) EXPECT_TRUE(all_finite(*image)) << name;
    EXPECT_GT(r.stats.image_samples, 0u);
    for (uint32_t n : render.sample_lens_counts()) {
      ASSERT_GE(n, 1u);
      ASSERT_LE(n, uint32_t(c.max_lens_spp));
    }
    // The density is clamped to kMaxImageDensity; stacked independent layers let a pixel's
    // count exceed it by chance (73 measured at N_s = 1e6), not by twice.
    for (float v : render.samples_per_pixel().pixels) ASSERT_LE(v, 2.0f * kMaxImageDensity);
  }
}

}  // namespace
}  // namespace fdof

namespace fdof {
namespace {

bool ran_stage(const RenderStats& stats, const std::string& name) {
  return std::any_of(stats.stages.begin(), stats.stages.end(), [&](const StageTime& t) { return t.name == name; });
}

// The refinement sets floors from the passes at E_p <= 0.1 (within half a step) and never after
// the last pass; where it acts, the image is the same on one thread and on two.
TEST(FourierRender, RefinementStartsAtATenthAndIsIndependentOfTheThreadCount) {
  const auto s = load("cubes", 64, 48);
  // A target of 0.1: the 0.1 pass is the last, so no floor is set.
  EXPECT_FALSE(ran_stage(render_fourier(*s->context, s->camera, fourier_params(0.1f)).stats, "refinement"));
  // A target of 0.07: its last two passes are 0.099 (within the start) and 0.07.
  EXPECT_TRUE(ran_stage(render_fourier(*s->context, s->camera, fourier_params(0.07f)).stats, "refinement"));
  // A target of 0.01 steps over 0.1 (0.113, then 0.08): it starts at 0.113.
  FourierParams stepped = fourier_params(0.01f);
  stepped.stop_at_target = false;
  stepped.ray_budget = 40000;
  FourierRender render(*s->context, s->camera, stepped);
  render.run();
  ASSERT_GE(render.passes().size(), 2u);
  const float last = render.passes().back().target_error, before = render.passes()[render.passes().size() - 2].target_error;
  std::printf("  target 0.01 at 40k rays: last passes E %.4f, %.4f\n", double(before), double(last));
  EXPECT_EQ(ran_stage(render.stats(), "refinement"), before < 0.12f);
  FourierParams one = fourier_params(0.025f), two = fourier_params(0.025f);
  one.analysis.threads = 1;
  two.analysis.threads = 2;
  const RenderResult a = render_fourier(*s->context, s->camera, one);
  const RenderResult b = render_fourier(*s->context, s->camera, two);
  EXPECT_TRUE(ran_stage(a.stats, "refinement"));
  EXPECT_EQ(a.stats.rays.camera, b.stats.rays.camera);
  EXPECT_EQ(a.stats.image_samples, b.stats.image_samples);
  EXPECT_EQ(a.beauty.pixels, b.beauty.pixels);
  FourierParams off = fourier_params(0.025f);
  off.refinement.enabled = false;
  EXPECT_LT(render_fourier(*s->context, s->camera, off).stats.image_samples, a.stats.image_samples);
}

// The median over seeds 3-5 of the error of variant 1 over variant 0, at a ray budget (each render
// finite, within the budget and using most of it), against a 1024-spp reference; `configure`
// sets the variant's parameters, `check` asserts what else each render shows.
double median_error_ratio(const LoadedScene& s, uint64_t ray_budget, const char* label,
                          const std::function<void(FourierParams&, int)>& configure,
                          const std::function<void(const RenderResult&, int)>& check) {
  const Image reference = reference_rgb(s, 1024);
  std::vector<double> ratio;
  for (uint64_t seed : {3, 4, 5}) {
    double err[2];
    for (int variant = 0; variant < 2; ++variant) {
      FourierParams fp = budget_params(ray_budget, seed);
      configure(fp, variant);
      const RenderResult r = render_fourier(*s.context, s.camera, fp);
      EXPECT_TRUE(all_finite(r.beauty));
      EXPECT_LE(r.stats.rays.camera, fp.ray_budget);
      EXPECT_GT(r.stats.rays.camera, fp.ray_budget * 8 / 10);
      check(r, variant);
      err[variant] = relative_mse(beauty_rgb(r.beauty), reference);
    }
    std::printf("  seed %llu: relMSE %.5f, %.5f %s\n", (unsigned long long)seed, err[0], err[1], label);
    ratio.push_back(err[1] / err[0]);
  }
  std::sort(ratio.begin(), ratio.end());
  return ratio[1];
}

// The refinement (core/jump_refinement.h) where the samples show edges the density blurs: on
// cubes (checkers, stripes and shadow edges, moderately defocused), at a budget where the
// passes reach its start (E <= 0.1), a lower error for the same primary rays than the
// analysis' density alone. The median over three seeds.
TEST(FourierRender, RefinementLowersTheErrorAtEqualRaysOnCubes) {
  const auto s = load("cubes", 160, 120);
  const double ratio = median_error_ratio(
      *s, 1000000, "without the refinement, with it", [](FourierParams& fp, int refine) { fp.refinement.enabled = refine == 1; },
      [](const RenderResult& r, int refine) { EXPECT_EQ(ran_stage(r.stats, "refinement"), refine == 1); });
  EXPECT_LT(ratio, 0.95);
}

// Where the samples show a jump the density blurs (a refinement floor), the measured-noise term
// asks for the error of one pass's step more (half the lens samples it asks for): the error
// there is the reconstruction's, and the rays go to the next passes. On cubes, whose checkers and
// stripes are moderately defocused: 0.85 and 0.83 of the error without it (seeds 3 and 4, 160x120
// and 2M rays against 4096 spp). Only there: relaxed everywhere once a floor is set, the default
// scene came out no better (session 23, before Neyman's allocation).
TEST(FourierRender, ACellWithAJumpTradesLensSamplesForTheNextPasses) {
  const auto s = load("cubes", 160, 120);
  const double ratio = median_error_ratio(
      *s, 2000000, "with the noise term's error as elsewhere, relaxed where a jump is",
      [](FourierParams& fp, int relaxed) {
        if (!relaxed) fp.refinement.noise_samples_fraction = 1.0f;
      },
      [](const RenderResult& r, int) { EXPECT_TRUE(ran_stage(r.stats, "refinement")); });
  EXPECT_LT(ratio, 0.93);
}

// Neyman's allocation (FourierParams::neyman_noise_samples) on the default scene, whose blurred
// backdrop has few image samples, each standing for many pixels: for the same rays, less error
// than each sample's own noise at E. At 160x120 and 700k rays, seeds 3-5: 0.41, 0.94 and 0.39 of
// the error against this test's 1024-spp reference, 0.42, 0.54 and 0.47 against 4096 spp
// (docs/adaptive.md, "Sharing the noise term's samples"). At 500k rays the equal-error render of
// seed 4 left a fifth of the budget unspent.
TEST(FourierRender, NeymansAllocationLowersTheErrorAtEqualRays) {
  const auto s = load("default", 160, 120);
  const double ratio = median_error_ratio(
      *s, 700000, "each sample's noise at E, Neyman's allocation",
      [](FourierParams& fp, int neyman) { fp.neyman_noise_samples = neyman == 1; }, [](const RenderResult&, int) {});
  EXPECT_LT(ratio, 0.8);
}

// Through a pinhole every image sample is a few paths, and a path that found its light blocked
// reads 0. The kitchen's cabinets came out speckled with black pixels (640-670 of 16,700 lit
// pixels below a tenth of the reference at 250k rays, against stratified's 40 at as many
// rays): the reconstruction's bright-neighbour limit trusted a pixel's own dark samples and
// held every neighbour to 0.01. With the limit's witness and the pinhole's spread paths, 44
// and 52 are left, mostly the plant's sub-pixel leaves.
TEST(FourierRender, APinholeRenderHasNoBlackSpecklesWhereItIsLit) {
  const auto s = load("kitchen", 160, 120);
  const Camera pinhole = pinhole_of(s->camera);
  const Image reference = reference_rgb(*s, 256, pinhole);
  const auto luminance = [](const Image& image, size_t p) {
    return 0.2126f * image.pixels[p * 3] + 0.7152f * image.pixels[p * 3 + 1] + 0.0722f * image.pixels[p * 3 + 2];
  };
  for (uint64_t seed : {3, 4}) {
    FourierParams fp = budget_params(250000, seed);
    const RenderResult r = render_fourier(*s->context, pinhole, fp);
    const Image beauty = beauty_rgb(r.beauty);
    int lit = 0, black = 0;
    for (size_t p = 0; p < size_t(pinhole.width) * size_t(pinhole.height); ++p) {
      const float truth = luminance(reference, p);
      if (!(truth > 0.05f)) continue;
      ++lit;
      if (luminance(beauty, p) < 0.1f * truth) ++black;
    }
    std::printf("  seed %llu: %d of %d lit pixels below a tenth of the reference (%llu primary rays)\n",
                (unsigned long long)seed, black, lit, (unsigned long long)r.stats.rays.camera);
    EXPECT_GT(lit, 10000);
    EXPECT_LT(black, 300) << "seed " << seed;
  }
}

// Through a pinhole the paths of a sample denser than one per pixel spread over its share of the
// pixel: each sample then estimates an area of the pixel, as stratified's do, and the error at
// equal rays falls (cubes, the median over three seeds). With a lens the setting changes
// nothing; through a pinhole the result does not depend on the thread count.
TEST(FourierRender, PinholePathsSpreadOverTheSamplesShareOfThePixel) {
  const auto s = load("cubes", 160, 120);
  const Camera pinhole = pinhole_of(s->camera);
  const Image reference = reference_rgb(*s, 1024, pinhole);
  std::vector<double> ratio;
  for (uint64_t seed : {3, 4, 5}) {
    double err[2];
    for (int spread = 0; spread < 2; ++spread) {
      FourierParams fp = budget_params(800000, seed);
      fp.pinhole_paths_spread = spread == 1;
      const RenderResult r = render_fourier(*s->context, pinhole, fp);
      EXPECT_TRUE(all_finite(r.beauty));
      err[spread] = relative_mse(beauty_rgb(r.beauty), reference);
    }
    std::printf("  seed %llu: relMSE %.5f with every path at its sample's point, %.5f spread\n", (unsigned long long)seed,
                err[0], err[1]);
    ratio.push_back(err[1] / err[0]);
  }
  std::sort(ratio.begin(), ratio.end());
  EXPECT_LT(ratio[1], 0.95);

  const auto small = load("cubes", 64, 48);
  const Camera small_pinhole = pinhole_of(small->camera);
  FourierParams fp = fourier_params(0.05f);
  std::vector<float> images[3];
  for (int i = 0; i < 3; ++i) {
    fp.pinhole_paths_spread = i != 1;
    fp.analysis.threads = i == 2 ? 1 : 2;
    images[i] = render_fourier(*small->context, i == 2 ? small_pinhole : small->camera, fp).beauty.pixels;
  }
  EXPECT_EQ(images[0], images[1]);  // with a lens: the same bits either way
  fp.pinhole_paths_spread = true;
  fp.analysis.threads = 2;
  EXPECT_EQ(render_fourier(*small->context, small_pinhole, fp).beauty.pixels, images[2]);
}

// Through a pinhole with one path per sample, a sample's path sits at its point plus a jitter
// of its share of the pixel. The jitter is the sequence's point 0, one scramble for all
// samples, moved by each sample's own film offset: without that, every sample's path would be
// shifted by the same vector, and the whole image with it. An emissive half-plane (radiance 1)
// whose edge is the image's centre column, against black: every row holds w / 2 pixels of
// light, so the image's sum less w h / 2, over h, is how far the edge moved (pixels). With the
// paths at the samples' points the reconstruction moves it by -0.03 to -0.045 px (seeds 3-6);
// spread, by -0.034 to 0.006, and without the film offset by up to 0.22.
TEST(FourierRender, APinholeSamplesJitterDoesNotShiftTheImage) {
  Scene scene;
  scene.materials.push_back(testing::make_emitter(glm::vec3(1.0f)));
  scene.meshes.push_back(testing::make_facing_rect(-50.0f, 0.0f, -50.0f, 50.0f, 2.0f, 0));
  finalize_scene(scene);
  const auto context = make_scene_context(scene);
  const int w = 96, h = 48;
  const Camera pinhole = make_camera(testing::make_origin_camera(2.0f * std::atan(0.1f)), w, h, LensSettings{2.0f, 0.0f, 0, 0.0f});
  const auto edge_shift = [&](uint64_t seed, bool spread) {
    FourierParams fp = fourier_params(0.02f);
    fp.analysis.max_lens_spp = 1;
    fp.analysis.seed = seed;
    fp.pinhole_paths_spread = spread;
    const RenderResult r = render_fourier(*context, pinhole, fp);
    double sum = 0.0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) sum += r.beauty.at(x, y, 1);
    return (sum - 0.5 * w * h) / h;
  };
  for (uint64_t seed : {3, 4, 5, 6}) {
    const double at_points = edge_shift(seed, false), spread = edge_shift(seed, true);
    std::printf("  seed %llu: the edge moved %.4f px with the paths at the samples' points, %.4f spread\n",
                (unsigned long long)seed, at_points, spread);
    EXPECT_LT(std::abs(spread), 0.06) << "seed " << seed;
    EXPECT_LT(std::abs(spread - at_points), 0.06) << "seed " << seed;
  }
}

}  // namespace
}  // namespace fdof
