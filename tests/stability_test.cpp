// The stability matrix: scenes built in code at the extremes of every parameter (lens, focus,
// depth range, materials, textures, lights, image size, field of view, degenerate geometry,
// N_s, N_l, target error), each rendered with the stratified and the fourier method. Every
// layer (beauty, Z, normal, albedo, every analysis map, samples) must be finite, every count
// within its clamp, every render quick, and where a reference exists the renders must agree
// with it. Values that are invalid rather than extreme are refused by the command line with
// exit code 2 and a message naming the flag (StabilityCli below).
//
// Per value, extreme but valid (rendered) or invalid (refused by fdof render and fdof analyze):
//   aperture  0, 1e-9 m, 100 m, 1e15 m: valid. < 0, NaN, > 1e15 m (lens points past the
//             coordinates Embree traces): refused.
//   f-number  0.01: valid. <= 0, one giving an aperture > 1e15 m (1e-20), 1e-300 (0 as a float): refused.
//   focus     the near clip 0.01 m, 1e-6 m, 1.2e-38 m (FLT_MIN), 1e9 m, 3.4e38 m, behind every
//             object, exactly on a surface: valid. <= 0, NaN, inf, below FLT_MIN (1e-40, a
//             denormal that flush-to-zero makes 0) or above FLT_MAX (1e39): refused.
//   width/height  1x1, 7x3: valid. 0 or negative: refused.
//   N_s (--max-image-spp)  1, 1e6: valid. 0, negative, > 1e6: refused.
//   N_l (--max-lens-spp)   1, 1e6 (also written "1e6"): valid. 0, negative, 1.5, > 2^24: refused.
//   E (--target-error)     1e9: valid (one pass, the floor density). 0, negative, NaN: refused.
// The library itself (for callers other than the command line) clamps the refused values to the
// nearest valid one and stays finite (ValuesTheCommandLineRefusesAreClampedByTheLibrary).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>

#include "core/adaptive.h"
#include "core/camera.h"
#include "core/metrics.h"
#include "core/render.h"
#include "core/render_output.h"
#include "core/sample_placement.h"
#include "tests/cli_run.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

using testing::CliRun;
using testing::make_emitter;
using testing::make_facing_rect;
using testing::make_origin_camera;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Generous: a case takes well under a second here; 20 s means a hang or a runaway count.
// A hang fails this; a sanitizer build, 5-15x slower on a loaded machine, gets 10x the time.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr double kMaxSecondsPerRender = 200.0;
#else
constexpr double kMaxSecondsPerRender = 20.0;
#endif

// ---------------------------------------------------------------------------------------------
// Scenes.

Material diffuse(glm::vec3 colour) {
  Material m;
  m.base_color = colour;
  m.metallic = 0.0f;
  m.roughness = 1.0f;
  return m;
}

Material specular(float metallic, float roughness) {
  Material m;
  m.base_color = glm::vec3(0.9f, 0.8f, 0.6f);
  m.metallic = metallic;
  m.roughness = roughness;
  return m;
}

// A UV sphere of `segments` x `segments / 2` quads with exact normals.
Mesh make_sphere(glm::vec3 centre, float radius_m, int segments, int material) {
  Mesh m;
  m.name = "sphere";
  const int rings = std::max(2, segments / 2);
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const float theta = 3.14159265f * float(j) / float(rings), phi = 6.2831853f * float(i) / float(segments);
      const glm::vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
      m.positions.push_back(centre + radius_m * n);
      m.normals.push_back(n);
      m.uvs.push_back({float(i) / float(segments), float(j) / float(rings)});
    }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const unsigned a = unsigned(j * (segments + 1) + i), b = a + 1, c = a + unsigned(segments + 1), d = c + 1;
      m.triangles.push_back({a, c, b});
      m.triangles.push_back({b, c, d});
    }
  m.material = material;
  return m;
}

PunctualLight point_light(glm::vec3 position, float intensity) {
  PunctualLight l;
  l.type = LightType::point;
  l.position = position;
  l.intensity = intensity;
  return l;
}

// Three facing rectangles at 1.5, 3 and 6 m (the middle one red), a point light and a small
// area emitter: depth edges, a shadow, an emitter's bokeh.
Scene make_box_scene(Material middle_material = diffuse(glm::vec3(0.8f, 0.2f, 0.2f))) {
  Scene scene;
  scene.materials.push_back(diffuse(glm::vec3(0.7f)));
  scene.materials.push_back(middle_material);
  scene.materials.push_back(make_emitter(glm::vec3(8.0f)));
  scene.meshes.push_back(make_facing_rect(-4.0f, 4.0f, -3.0f, 3.0f, 6.0f, 0));
  scene.meshes.push_back(make_facing_rect(-1.0f, 0.5f, -0.8f, 0.8f, 3.0f, 1));
  scene.meshes.push_back(make_facing_rect(0.2f, 0.5f, -0.3f, 0.2f, 1.5f, 0));
  scene.meshes.push_back(make_facing_rect(1.0f, 1.3f, 0.6f, 0.9f, 4.0f, 2));
  scene.lights.push_back(point_light(glm::vec3(1.0f, 1.5f, -0.5f), 20.0f));
  finalize_scene(scene);
  return scene;
}

// Six strips at 1e-4, 1e-2, 1, 1e2, 1e4 and 1e6 m side by side across the view (ten decades),
// under a directional light (whose irradiance does not fall with distance).
Scene make_depth_range_scene() {
  Scene scene;
  scene.materials.push_back(diffuse(glm::vec3(0.6f)));
  scene.materials.push_back(diffuse(glm::vec3(0.2f, 0.5f, 0.8f)));
  const float tan_half_x = 0.364f * 4.0f / 3.0f;
  for (int i = 0; i < 6; ++i) {
    const float d = std::pow(10.0f, float(-4 + 2 * i));
    const float x0 = (-1.0f + float(i) / 3.0f) * tan_half_x, x1 = (-1.0f + float(i + 1) / 3.0f) * tan_half_x;
    scene.meshes.push_back(make_facing_rect(x0 * d, x1 * d, -0.5f * d, 0.5f * d, d, i % 2));
  }
  PunctualLight sun;
  sun.type = LightType::directional;
  sun.direction = glm::normalize(glm::vec3(0.2f, -0.3f, -1.0f));
  sun.intensity = 2.0f;
  scene.lights.push_back(sun);
  finalize_scene(scene);
  return scene;
}

// A mirror (metallic 1, roughness 0) facing the camera at 3 m that reflects an emitter behind
// the camera, with a near-mirror dielectric beside it; `point_glint` adds a point light, whose
// reflection is a glint of radiance ~1e5 a few hundredths of a pixel wide.
Scene make_mirror_scene(bool point_glint) {
  Scene scene;
  scene.materials.push_back(specular(1.0f, 0.0f));
  scene.materials.push_back(make_emitter(glm::vec3(4.0f, 3.0f, 2.0f)));
  scene.materials.push_back(specular(0.0f, 0.0f));
  scene.meshes.push_back(make_facing_rect(-2.0f, 0.5f, -2.0f, 2.0f, 3.0f, 0));
  scene.meshes.push_back(make_facing_rect(0.5f, 2.0f, -2.0f, 2.0f, 3.5f, 2));
  Mesh behind = make_facing_rect(-0.5f, 0.5f, -0.5f, 0.5f, -2.0f, 1);
  for (glm::vec3& n : behind.normals) n = -n;  // faces the mirror
  scene.meshes.push_back(behind);
  if (point_glint) scene.lights.push_back(point_light(glm::vec3(0.0f, 0.5f, -1.0f), 5.0f));
  finalize_scene(scene);
  return scene;
}

// A 5 x 4 grid of 2 mm specular spheres at 1 m (curvature 500 per metre), a 10 micron one (far
// below a pixel), in front of a diffuse wall, with a point light and an emitter.
Scene make_tiny_spheres_scene() {
  Scene scene;
  scene.materials.push_back(diffuse(glm::vec3(0.5f)));
  scene.materials.push_back(specular(1.0f, 0.05f));
  scene.materials.push_back(make_emitter(glm::vec3(20.0f)));
  scene.meshes.push_back(make_facing_rect(-3.0f, 3.0f, -3.0f, 3.0f, 4.0f, 0));
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 5; ++i)
      scene.meshes.push_back(make_sphere(glm::vec3(-0.2f + 0.1f * float(i), -0.15f + 0.1f * float(j), -1.0f), 2e-3f, 16, 1));
  scene.meshes.push_back(make_sphere(glm::vec3(0.0f, 0.0f, -0.8f), 1e-5f, 12, 1));
  scene.meshes.push_back(make_facing_rect(-0.3f, 0.3f, 1.0f, 1.2f, 2.0f, 2));
  scene.lights.push_back(point_light(glm::vec3(0.5f, 0.5f, 0.0f), 3.0f));
  finalize_scene(scene);
  return scene;
}

// A 16384 x 16 texture on a plane filling the view, dark grey with single white texels: every
// 1021st texel of every row, and in the 400 texels around the middle column every texel with
// (x + 2y) % 5 == 0 (no two of them 4-neighbours), plus one red texel. `uv_span` scales the uvs
// about the centre: (1, 1) shows 512 texels per pixel across, (1/256, 1) about one.
Scene make_16k_texture_scene(glm::vec2 uv_span) {
  Scene scene;
  Texture t;
  t.name = "16k";
  t.width = 16384;
  t.height = 16;
  t.mag_filter = TextureFilter::nearest;
  t.min_filter = TextureFilter::nearest;
  t.texels.assign(size_t(t.width) * size_t(t.height), glm::vec4(0.1f, 0.1f, 0.1f, 1.0f));
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x)
      if (x % 1021 == 7 * y || (std::abs(x - 8192) < 200 && (x + 2 * y) % 5 == 0))
        t.texels[size_t(y) * size_t(t.width) + size_t(x)] = glm::vec4(1.0f);
  t.texels[size_t(9) * size_t(t.width) + 8190] = glm::vec4(1.0f, 0.0f, 0.0f, 1.0f);
  scene.textures.push_back(t);
  Material m = diffuse(glm::vec3(1.0f));
  m.base_color_texture = 0;
  scene.materials.push_back(m);
  Mesh plane = make_facing_rect(-2.0f, 2.0f, -1.5f, 1.5f, 2.0f, 0);
  for (glm::vec2& uv : plane.uvs) uv = glm::vec2(0.5f) + (uv - glm::vec2(0.5f)) * uv_span;
  scene.meshes.push_back(plane);
  scene.lights.push_back(point_light(glm::vec3(0.0f, 0.0f, 0.0f), 4.0f));
  finalize_scene(scene);
  return scene;
}

// Emitters only: no punctual light and no reflecting surface.
Scene make_emitters_only_scene() {
  Scene scene;
  scene.materials.push_back(make_emitter(glm::vec3(1.0f, 0.5f, 0.25f)));
  scene.materials.push_back(make_emitter(glm::vec3(0.1f, 0.2f, 3.0f)));
  scene.meshes.push_back(make_facing_rect(-1.0f, 0.0f, -0.5f, 0.5f, 2.0f, 0));
  scene.meshes.push_back(make_facing_rect(-0.5f, 3.0f, -1.0f, 1.0f, 5.0f, 1));
  finalize_scene(scene);
  return scene;
}

// Diffuse geometry and nothing that emits: not even the default environment.
Scene make_unlit_scene() {
  Scene scene = make_box_scene();
  scene.lights.clear();
  scene.materials[2] = diffuse(glm::vec3(0.5f));
  finalize_scene(scene);
  scene.environment = glm::vec3(0.0f);
  scene.default_environment = false;
  return scene;
}

// No geometry at all: the default environment (radiance 1) fills the view.
Scene make_empty_scene() {
  Scene scene;
  finalize_scene(scene);
  return scene;
}

// No geometry, one light, no environment: black.
Scene make_empty_lit_scene() {
  Scene scene;
  scene.lights.push_back(point_light(glm::vec3(0.0f), 1.0f));
  finalize_scene(scene);
  scene.environment = glm::vec3(0.0f);
  return scene;
}

// Degenerate triangles beside a lit wall: points, segments, collinear vertices, a sliver of area
// 1e-14 m^2, a triangle whose vertex normals cancel, and zero-length normals. Added after
// finalize_scene, which would drop some of them, so that the renderer sees them all.
Scene make_degenerate_scene() {
  Scene scene = make_box_scene();
  Mesh m;
  m.name = "degenerate";
  m.material = 1;
  const auto add = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 na, glm::vec3 nb, glm::vec3 nc) {
    const unsigned base = unsigned(m.positions.size());
    m.positions.insert(m.positions.end(), {a, b, c});
    m.normals.insert(m.normals.end(), {na, nb, nc});
    m.uvs.insert(m.uvs.end(), {glm::vec2(0.0f), glm::vec2(0.0f), glm::vec2(0.0f)});
    m.triangles.push_back({base, base + 1, base + 2});
  };
  const glm::vec3 z(0, 0, 1);
  add({0, 0, -2}, {0, 0, -2}, {0, 0, -2}, z, z, z);                            // a point
  add({-0.3f, 0, -2}, {0.3f, 0, -2}, {0.3f, 0, -2}, z, z, z);                  // a segment
  add({-0.3f, 0.1f, -2}, {0, 0.1f, -2}, {0.3f, 0.1f, -2}, z, z, z);            // collinear
  add({-0.3f, -0.1f, -2}, {0.3f, -0.1f, -2}, {0.0f, -0.1f + 1e-7f, -2}, z, z, z);  // a sliver
  add({-0.2f, -0.3f, -2}, {0.2f, -0.3f, -2}, {0.0f, 0.1f, -2}, z, -z, z);      // cancelling normals
  add({-0.6f, 0.2f, -2.5f}, {-0.2f, 0.2f, -2.5f}, {-0.4f, 0.5f, -2.5f}, glm::vec3(0.0f), glm::vec3(0.0f),
      glm::vec3(0.0f));                                                        // zero normals
  // Edge-on to the camera: zero projected area.
  add({0.4f, -0.2f, -1.0f}, {0.4f, 0.2f, -1.0f}, {0.4f, 0.0f, -3.0f}, glm::vec3(1, 0, 0), glm::vec3(1, 0, 0),
      glm::vec3(1, 0, 0));
  scene.meshes.push_back(m);
  // The same through finalize_scene, as a loader would hand them over.
  Scene through = scene;
  through.meshes.back().material = 0;
  for (glm::vec3& p : through.meshes.back().positions) p.z -= 0.5f;
  finalize_scene(through);
  scene.meshes.push_back(through.meshes.back());
  return scene;
}

// ---------------------------------------------------------------------------------------------
// The matrix.

struct LoadedScene {
  Scene scene;
  std::unique_ptr<SceneContext> context;
};

const LoadedScene& scene_named(const std::string& name) {
  static std::map<std::string, std::unique_ptr<LoadedScene>> cache;
  auto& slot = cache[name];
  if (!slot) {
    static const std::map<std::string, std::function<Scene()>> builders = {
        {"box", [] { return make_box_scene(); }},
        {"depth-range", make_depth_range_scene},
        {"roughness-0", [] { return make_box_scene(specular(0.0f, 0.0f)); }},
        {"roughness-1", [] { return make_box_scene(specular(1.0f, 1.0f)); }},
        {"mirror", [] { return make_mirror_scene(false); }},
        {"mirror-glint", [] { return make_mirror_scene(true); }},
        {"tiny-spheres", make_tiny_spheres_scene},
        {"16k-minified", [] { return make_16k_texture_scene(glm::vec2(1.0f)); }},
        {"16k-magnified", [] { return make_16k_texture_scene(glm::vec2(1.0f / 256.0f, 1.0f)); }},
        {"box-environment", [] {
           Scene s = make_box_scene();
           s.environment = glm::vec3(0.3f, 0.4f, 0.5f);
           return s;
         }},
        {"emitters-only", make_emitters_only_scene},
        {"unlit", make_unlit_scene},
        {"empty", make_empty_scene},
        {"empty-lit", make_empty_lit_scene},
        {"degenerate", make_degenerate_scene},
    };
    slot = std::make_unique<LoadedScene>();
    slot->scene = builders.at(name)();
    slot->context = make_scene_context(slot->scene);
  }
  return *slot;
}

enum class Expect {
  reference,  // agrees with a 256-spp stratified render
  finite,     // no reference within reach: finite, clamped and quick only
  constant,   // every pixel's RGB is `value` exactly (no geometry or no light)
};

struct Case {
  std::string name;
  std::string scene = "box";
  int width = 32, height = 24;
  float yfov_degrees = 40.0f;
  float focus_m = 3.0f;
  float aperture_m = 0.05f;
  float fstop = 0.0f;  // > 0: the aperture is F / fstop
  int blades = 0;
  float max_image_spp = 4.0f;  // N_s
  int max_lens_spp = 64;       // N_l
  float target_error = 0.05f;  // E
  Expect expect = Expect::reference;
  float value = 0.0f;          // Expect::constant
  double relmse_bound = 0.0;   // > 0: fourier's relMSE bound, where the default does not apply
};

Camera camera_for(const Case& c) {
  LensSettings lens;
  lens.focus_distance = c.focus_m;
  const float yfov = c.yfov_degrees * 3.14159265f / 180.0f;
  lens.aperture_diameter = c.fstop > 0.0f ? aperture_from_fstop(yfov, c.fstop) : c.aperture_m;
  lens.blades = c.blades;
  lens.blade_rotation = 10.0f;
  return make_camera(make_origin_camera(yfov), c.width, c.height, lens);
}

::testing::AssertionResult all_finite(const Image& image, const char* layer) {
  for (size_t i = 0; i < image.pixels.size(); ++i)
    if (!std::isfinite(image.pixels[i]))
      return ::testing::AssertionFailure() << layer << " value " << i << " is " << image.pixels[i];
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult all_within(const Image& image, const char* layer, float lo, float hi) {
  for (size_t i = 0; i < image.pixels.size(); ++i)
    if (!(image.pixels[i] >= lo && image.pixels[i] <= hi))
      return ::testing::AssertionFailure() << layer << " value " << i << " is " << image.pixels[i] << ", outside [" << lo
                                           << ", " << hi << "]";
  return ::testing::AssertionSuccess();
}

void expect_render_layers_finite(const RenderResult& r, int width, int height) {
  ASSERT_EQ(r.beauty.width, width);
  ASSERT_EQ(r.beauty.height, height);
  EXPECT_TRUE(all_finite(r.beauty, "beauty"));
  EXPECT_TRUE(all_finite(r.depth, "Z"));
  EXPECT_TRUE(all_finite(r.normal, "normal"));
  EXPECT_TRUE(all_finite(r.albedo, "albedo"));
  EXPECT_TRUE(all_within(r.depth, "Z", 0.0f, kMissDepth));
  for (size_t i = 0; i < r.beauty.pixel_count(); ++i) {
    ASSERT_GE(r.beauty.pixels[i * 4 + 0], 0.0f);
    ASSERT_GE(r.beauty.pixels[i * 4 + 1], 0.0f);
    ASSERT_GE(r.beauty.pixels[i * 4 + 2], 0.0f);
    ASSERT_GE(r.beauty.pixels[i * 4 + 3], 0.0f);  // coverage in [0, 1]
    ASSERT_LE(r.beauty.pixels[i * 4 + 3], 1.0f + 1e-6f);
  }
}

void expect_analysis_layers_finite(const AnalysisMaps& maps) {
  for (const auto& [name, image] : analysis_layers(maps)) EXPECT_TRUE(all_finite(*image, name.c_str()));
}

// A cheap stratified render (2 spp), for its finiteness only.
void expect_stratified_finite(const SceneContext& context, const Camera& camera, int width, int height) {
  RenderParams rp;
  rp.width = width;
  rp.height = height;
  rp.spp = 2;
  expect_render_layers_finite(render_stratified(context, camera, rp), width, height);
}

double mean_rgb(const Image& rgba) {
  double s = 0.0;
  for (size_t i = 0; i < rgba.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) s += double(rgba.pixels[i * 4 + size_t(c)]);
  return s / (3.0 * double(rgba.pixel_count()));
}

// Samples per pixel of the stratified renders: the low count every method is compared at,
// and the reference's.
constexpr int kStratifiedSpp = 4;
constexpr int kReferenceSpp = 256;

// Agreement with the reference is judged on the image mean, which any consistent method keeps
// whatever its noise, over kSeeds seeds of each method: the seeds' spread gives the mean's
// standard error, so the bound follows the case's own noise (a 1x1 image of the whole scene or
// a tiny bright emitter is noisy at any method's counts). Each method's mean over the seeds must
// lie within 4 standard errors of the reference's, plus a relative allowance: 2% for the
// reference's own noise (stratified is unbiased), 5% for fourier, whose reconstruction
// interpolates. Measured: no case's mean lies more than 0.15% (stratified, the 5-bladed 100 m
// aperture) or 0.22% (fourier, N_l 1) of the reference beyond its 4 standard errors.
constexpr int kSeeds = 4;
constexpr double kStratifiedBias = 0.02, kFourierBias = 0.05;
// relMSE against the reference of the first seed's render, which sees the noise pixel by pixel:
// fourier's at most 3 times the 4-spp stratified render's plus 0.05, unless a case sets its own
// bound. Measured: at most 0.82 of that bound (the magnified 16k texture, 0.079).
constexpr double kRelMseRatio = 3.0, kRelMseFloor = 0.05;

struct SeedStats {
  double mean = 0.0, standard_error = 0.0;
};
SeedStats over_seeds(const std::vector<double>& means) {
  SeedStats s;
  for (double m : means) s.mean += m;
  s.mean /= double(means.size());
  double var = 0.0;
  for (double m : means) var += (m - s.mean) * (m - s.mean);
  var /= double(means.size() - 1);
  s.standard_error = std::sqrt(var / double(means.size()));
  return s;
}

void run_case(const Case& c) {
  SCOPED_TRACE(c.name);
  const LoadedScene& loaded = scene_named(c.scene);
  const SceneContext& context = *loaded.context;
  const Camera camera = camera_for(c);
  const bool has_lens = camera.aperture_radius > 0.0f;

  // Stratified, at a few samples per pixel.
  RenderParams rp;
  rp.width = c.width;
  rp.height = c.height;
  rp.spp = kStratifiedSpp;
  rp.bounces = 1;
  rp.seed = 7;
  auto t0 = Clock::now();
  const RenderResult strat = render_stratified(context, camera, rp);
  const double strat_seconds = seconds_since(t0);
  EXPECT_LT(strat_seconds, kMaxSecondsPerRender);
  expect_render_layers_finite(strat, c.width, c.height);
  // The depth map's rays count as camera rays too.
  EXPECT_GE(strat.stats.rays.camera, uint64_t(c.width) * uint64_t(c.height) * uint64_t(kStratifiedSpp));

  // Fourier: the analysis and the adaptive passes down to E.
  FourierParams fp;
  fp.bounces = 1;
  fp.analysis.target_error = c.target_error;
  fp.analysis.max_image_spp = c.max_image_spp;
  fp.analysis.min_image_spp = std::min(fp.analysis.min_image_spp, c.max_image_spp);
  fp.analysis.max_lens_spp = c.max_lens_spp;
  fp.analysis.seed = 7;
  t0 = Clock::now();
  FourierRender render(context, camera, fp);
  render.run();
  const RenderResult four = render.result();
  const double fourier_seconds = seconds_since(t0);
  EXPECT_LT(fourier_seconds, kMaxSecondsPerRender);
  expect_render_layers_finite(four, c.width, c.height);
  EXPECT_GT(four.stats.image_samples, 0u);
  EXPECT_GE(render.passes().size(), 1u);

  // Every analysis map finite and within its documented range.
  const AnalysisMaps& maps = render.maps();
  ASSERT_EQ(maps.width, c.width);
  ASSERT_EQ(maps.height, c.height);
  const auto layers = analysis_layers(maps);
  EXPECT_EQ(layers.size(), 7u);
  for (const auto& [name, image] : layers) {
    ASSERT_EQ(image->width, c.width) << name;
    ASSERT_EQ(image->height, c.height) << name;
    EXPECT_TRUE(all_finite(*image, name.c_str()));
  }
  const float n_l = float(std::clamp(c.max_lens_spp, 1, 1 << 24));
  EXPECT_TRUE(all_within(maps.depth, "Z", 0.0f, kMissDepth));
  EXPECT_TRUE(all_within(maps.coc, "coc", 0.0f, INFINITY));
  if (!has_lens) EXPECT_TRUE(all_within(maps.coc, "coc", 0.0f, 0.0f));
  // xi is clamped to sqrt(N_s)/2 cycles per pixel.
  EXPECT_TRUE(all_within(maps.bandwidth, "bandwidth", 0.0f, 0.5f * std::sqrt(c.max_image_spp) * 1.001f));
  EXPECT_TRUE(all_within(maps.density, "density", fp.analysis.min_image_spp * 0.999f, c.max_image_spp * 1.001f));
  EXPECT_TRUE(all_within(maps.lens_variance, "lens variance", 0.0f, INFINITY));
  EXPECT_TRUE(all_within(maps.lens_spp, "lens spp", 1.0f, has_lens ? n_l : 1.0f));
  EXPECT_TRUE(all_within(maps.occlusion, "occlusion", 0.0f, INFINITY));
  EXPECT_TRUE(std::isfinite(maps.image_samples) && maps.image_samples >= 0.0);
  EXPECT_TRUE(std::isfinite(maps.primary_rays) && maps.primary_rays >= 0.0);

  // Samples: finite, each sample's lens count within [1, N_l], the map counting every sample, and
  // no pixel above the placement's density cap by more than chance (stacked independent layers).
  const Image samples = render.samples_per_pixel();
  EXPECT_TRUE(all_finite(samples, "samples"));
  EXPECT_TRUE(all_within(samples, "samples", 0.0f, 2.0f * kMaxImageDensity));
  double counted = 0.0;
  for (float v : samples.pixels) counted += v;
  EXPECT_EQ(uint64_t(counted), render.stats().image_samples);
  uint64_t lens_total = 0;
  for (uint32_t n : render.sample_lens_counts()) {
    ASSERT_GE(n, 1u);
    ASSERT_LE(n, uint32_t(n_l));
    lens_total += n;
  }
  EXPECT_EQ(lens_total + render.maps().depth_rays, four.stats.rays.camera);  // and the analysis's
  for (glm::vec2 p : render.sample_positions()) {
    ASSERT_TRUE(p.x >= 0.0f && p.x <= float(c.width) && p.y >= 0.0f && p.y <= float(c.height)) << p.x << "," << p.y;
  }

  const double m_strat = mean_rgb(strat.beauty), m_four = mean_rgb(four.beauty);
  if (c.expect == Expect::constant) {
    for (const RenderResult* r : {&strat, &four})
      for (size_t i = 0; i < r->beauty.pixel_count(); ++i)
        for (int ch = 0; ch < 3; ++ch) ASSERT_EQ(r->beauty.pixels[i * 4 + size_t(ch)], c.value) << r->stats.method;
    std::printf("  %-34s strat %.3fs fourier %.3fs (%llu rays, %zu passes): constant %g\n", c.name.c_str(), strat_seconds,
                fourier_seconds, (unsigned long long)four.stats.rays.camera, render.passes().size(), double(c.value));
    return;
  }

  if (c.expect == Expect::finite) {
    std::printf("  %-34s strat %.3fs fourier %.3fs (%llu rays, %zu passes): means %.4g, %.4g\n", c.name.c_str(),
                strat_seconds, fourier_seconds, (unsigned long long)four.stats.rays.camera, render.passes().size(), m_strat,
                m_four);
    return;
  }

  // Against a 256-spp stratified reference with its own seed.
  rp.spp = kReferenceSpp;
  rp.seed = 1234;
  t0 = Clock::now();
  const RenderResult ref = render_stratified(context, camera, rp);
  EXPECT_LT(seconds_since(t0), kMaxSecondsPerRender);
  expect_render_layers_finite(ref, c.width, c.height);
  const double m_ref = mean_rgb(ref.beauty), scale = m_ref + 0.01;
  std::vector<double> strat_means{m_strat}, four_means{m_four};
  for (int k = 1; k < kSeeds; ++k) {
    rp.spp = kStratifiedSpp;
    rp.seed = 7 + uint64_t(k);
    const RenderResult s = render_stratified(context, camera, rp);
    EXPECT_TRUE(all_finite(s.beauty, "beauty"));
    strat_means.push_back(mean_rgb(s.beauty));
    fp.analysis.seed = 7 + uint64_t(k);
    const RenderResult f = render_fourier(context, camera, fp);
    EXPECT_TRUE(all_finite(f.beauty, "beauty"));
    four_means.push_back(mean_rgb(f.beauty));
  }
  const SeedStats ss = over_seeds(strat_means), sf = over_seeds(four_means);
  const Image ref_rgb = beauty_rgb(ref.beauty);
  const double e_strat = relative_mse(beauty_rgb(strat.beauty), ref_rgb);
  const double e_four = relative_mse(beauty_rgb(four.beauty), ref_rgb);
  const double relmse_bound = c.relmse_bound > 0.0 ? c.relmse_bound : kRelMseRatio * e_strat + kRelMseFloor;
  std::printf("  %-40s strat %.3fs fourier %.3fs (%6llu rays, %zu passes); mean ref %.4g; rel. diff strat %.4f (se %.4f) "
              "fourier %.4f (se %.4f); relMSE strat %.4f fourier %.4f (bound %.3f)\n",
              c.name.c_str(), strat_seconds, fourier_seconds, (unsigned long long)four.stats.rays.camera,
              render.passes().size(), m_ref, std::abs(ss.mean - m_ref) / scale, ss.standard_error / scale,
              std::abs(sf.mean - m_ref) / scale, sf.standard_error / scale, e_strat, e_four, relmse_bound);
  EXPECT_LE(std::abs(ss.mean - m_ref), 4.0 * ss.standard_error + kStratifiedBias * scale);
  EXPECT_LE(std::abs(sf.mean - m_ref), 4.0 * sf.standard_error + kFourierBias * scale);
  EXPECT_TRUE(std::isfinite(e_strat) && std::isfinite(e_four));
  EXPECT_LT(e_four, relmse_bound);
}

std::vector<Case> matrix() {
  return {
      // The lens.
      {.name = "aperture 0 (pinhole)", .aperture_m = 0.0f},
      {.name = "aperture 1e-9 m", .aperture_m = 1e-9f},
      // Only the rectangle in the focal plane is seen (every other lens ray misses the scene); its
      // sharp edges against black bleed by 0.1 to 0.2 into the black in fourier's reconstruction:
      // measured 0.0555 against 0.0032 for stratified (an accuracy limit at this extreme, not a
      // stability one).
      {.name = "aperture 100 m (larger than the scene)", .aperture_m = 100.0f, .relmse_bound = 0.1},
      // As above: measured 0.0551 against 0.0054.
      {.name = "aperture 100 m, 5 blades", .aperture_m = 100.0f, .blades = 5, .relmse_bound = 0.1},
      {.name = "f-number 0.01", .fstop = 0.01f},
      // Focus. In "box-environment" the rays that miss see the environment.
      {.name = "focus at the near clip (0.01 m)", .scene = "box-environment", .focus_m = 0.01f},
      {.name = "focus 1e-6 m", .scene = "box-environment", .focus_m = 1e-6f},
      {.name = "focus 1e9 m", .focus_m = 1e9f},
      {.name = "focus 1.2e-38 m (the smallest normal float)", .scene = "box-environment", .focus_m = kMinFocusDistance},
      {.name = "focus 3.4e38 m (the largest float)", .focus_m = kMaxFocusDistance},
      {.name = "aperture 1e15 m (the largest accepted)", .scene = "box-environment", .aperture_m = kMaxApertureDiameter},
      {.name = "focus behind every object (50 m)", .focus_m = 50.0f},
      {.name = "focus exactly on a surface (3 m)", .focus_m = 3.0f, .aperture_m = 0.2f},
      // Ten decades of depth.
      {.name = "depth 1e-4 to 1e6 m, focus 1 m", .scene = "depth-range", .focus_m = 1.0f},
      {.name = "depth 1e-4 to 1e6 m, focus 1e-4 m", .scene = "depth-range", .focus_m = 1e-4f, .aperture_m = 1e-3f},
      {.name = "depth 1e-4 to 1e6 m, focus 1e6 m", .scene = "depth-range", .focus_m = 1e6f, .aperture_m = 10.0f},
      // Materials.
      {.name = "roughness 0 (dielectric)", .scene = "roughness-0"},
      {.name = "roughness 1 (metal)", .scene = "roughness-1"},
      {.name = "mirror, in focus", .scene = "mirror"},
      {.name = "mirror, defocused", .scene = "mirror", .focus_m = 1.0f, .aperture_m = 0.2f},
      // The glint holds most of the image's mean; 4096 spp do not resolve it.
      {.name = "mirror glint of a point light", .scene = "mirror-glint", .expect = Expect::finite},
      {.name = "tiny specular spheres, in focus", .scene = "tiny-spheres", .focus_m = 1.0f},
      {.name = "tiny specular spheres, pinhole", .scene = "tiny-spheres", .aperture_m = 0.0f},
      // Textures.
      {.name = "16k texture, minified", .scene = "16k-minified", .focus_m = 2.0f},
      {.name = "16k texture, single texels magnified", .scene = "16k-magnified", .focus_m = 2.0f},
      // Lights.
      {.name = "emitters only", .scene = "emitters-only"},
      {.name = "no light (black)", .scene = "unlit", .expect = Expect::constant, .value = 0.0f},
      {.name = "empty scene (environment 1)",
       .scene = "empty",
       .expect = Expect::constant,
       .value = kDefaultEnvironmentRadiance},
      {.name = "empty scene with a light (black)", .scene = "empty-lit", .expect = Expect::constant, .value = 0.0f},
      // Image size and field of view (box-environment, as for focus, where the rays miss).
      // One pixel holding the whole field: 3 image samples (4 rays) against the reference's 256.
      // Its relMSE is its squared relative error, measured 0.148 (0.38^2); the seeds' spread of
      // that error is 0.11, and the mean test above bounds it by 4 of those.
      {.name = "1x1 image", .width = 1, .height = 1, .relmse_bound = 0.3},
      {.name = "7x3 image", .width = 7, .height = 3},
      {.name = "field of view 0.1 degrees", .scene = "box-environment", .yfov_degrees = 0.1f},
      {.name = "field of view 170 degrees", .scene = "box-environment", .yfov_degrees = 170.0f},
      // Geometry.
      {.name = "degenerate and zero-area triangles", .scene = "degenerate", .focus_m = 2.0f},
      // N_s, N_l and E.
      // At most one image sample per pixel: the 12-neighbour reconstruction spreads over ~2 pixels
      // and blurs the edges of the 8-radiance emitter (its 6 edge pixels hold most of the measured
      // 0.381; the mean agrees to 0.2%).
      {.name = "N_s 1", .max_image_spp = 1.0f, .relmse_bound = 0.6},
      {.name = "N_s 1e6", .max_image_spp = 1e6f},
      {.name = "N_l 1", .max_lens_spp = 1},
      {.name = "N_l 1e6", .max_lens_spp = 1000000},
      // An error of 1e9 allows any image.
      {.name = "target error 1e9", .target_error = 1e9f, .expect = Expect::finite},
      {.name = "every extreme at once, 7x3",
       .scene = "box-environment",
       .width = 7,
       .height = 3,
       .yfov_degrees = 170.0f,
       .focus_m = 1e-6f,
       .aperture_m = 100.0f,
       .max_image_spp = 1e6f,
       .max_lens_spp = 1000000},
      {.name = "N_l 1e6, N_s 1e6, E 0.05, wide aperture",
       .width = 16,
       .height = 12,
       .aperture_m = 0.5f,
       .max_image_spp = 1e6f,
       .max_lens_spp = 1000000,
       .target_error = 0.05f},
  };
}

TEST(StabilityMatrix, EveryCaseIsFiniteClampedQuickAndAgreesWithTheReference) {
  const std::vector<Case> cases = matrix();
  EXPECT_GE(cases.size(), 30u);
  const auto t0 = Clock::now();
  for (const Case& c : cases) run_case(c);
  std::printf("  %zu cases in %.2f s\n", cases.size(), seconds_since(t0));
}

// What the command line refuses can still reach the library from other callers (the viewer's
// fields, code): the library clamps it to the nearest valid value (NaN to the default) and every
// layer stays finite and within the clamps it then applies.
TEST(StabilityMatrix, ValuesTheCommandLineRefusesAreClampedByTheLibrary) {
  const LoadedScene& loaded = scene_named("box");
  struct Invalid {
    const char* what;
    float target_error = 0.05f, max_image_spp = 4.0f, min_image_spp = 1.0f / 64.0f;
    int max_lens_spp = 64, grid = 4;
    float focus_m = 3.0f, aperture_m = 0.05f;
  };
  const float nan = std::nanf("");
  const std::vector<Invalid> cases = {
      {.what = "E 0", .target_error = 0.0f},
      {.what = "E -1", .target_error = -1.0f},
      {.what = "E NaN", .target_error = nan},
      {.what = "E inf", .target_error = INFINITY},
      {.what = "N_s 0", .max_image_spp = 0.0f},
      {.what = "N_s -1", .max_image_spp = -1.0f},
      {.what = "N_s NaN", .max_image_spp = nan},
      {.what = "rho_min NaN", .min_image_spp = nan},
      {.what = "N_l 0", .max_lens_spp = 0},
      {.what = "N_l -5", .max_lens_spp = -5},
      {.what = "grid 0", .grid = 0},
      {.what = "focus 0", .focus_m = 0.0f},
      {.what = "focus -3 m", .focus_m = -3.0f},
      {.what = "aperture -0.1 m", .aperture_m = -0.1f},
      {.what = "focus NaN", .focus_m = nan},
      {.what = "aperture NaN", .aperture_m = nan},
      {.what = "aperture 1e30 m", .aperture_m = 1e30f},
      {.what = "focus 1e-40 m (a denormal)", .focus_m = 1e-40f},
  };
  for (const Invalid& c : cases) {
    SCOPED_TRACE(c.what);
    LensSettings lens;
    lens.focus_distance = c.focus_m;
    lens.aperture_diameter = c.aperture_m;
    const Camera camera = make_camera(make_origin_camera(40.0f * 3.14159265f / 180.0f), 32, 24, lens);
    EXPECT_TRUE(camera.focus_distance >= kMinFocusDistance && camera.focus_distance <= kMaxFocusDistance);
    EXPECT_TRUE(camera.aperture_radius >= 0.0f && camera.aperture_radius <= 0.5f * kMaxApertureDiameter);
    FourierParams fp;
    fp.bounces = 1;
    fp.analysis.target_error = c.target_error;
    fp.analysis.max_image_spp = c.max_image_spp;
    fp.analysis.min_image_spp = c.min_image_spp;
    fp.analysis.max_lens_spp = c.max_lens_spp;
    fp.analysis.grid = c.grid;
    const auto t0 = Clock::now();
    FourierRender render(*loaded.context, camera, fp);
    render.run();
    const RenderResult r = render.result();
    EXPECT_LT(seconds_since(t0), kMaxSecondsPerRender);
    expect_render_layers_finite(r, 32, 24);
    expect_analysis_layers_finite(render.maps());
    const float n_s = std::isnan(c.max_image_spp) ? 4.0f : std::clamp(c.max_image_spp, 1e-6f, 1e6f);
    EXPECT_TRUE(all_within(render.maps().density, "density", 0.0f, n_s * 1.001f));
    EXPECT_TRUE(all_within(render.maps().lens_spp, "lens spp", 1.0f, float(std::max(1, c.max_lens_spp))));
    for (uint32_t n : render.sample_lens_counts()) ASSERT_LE(n, uint32_t(std::max(1, c.max_lens_spp)));
    EXPECT_GT(r.stats.image_samples, 0u);
    expect_stratified_finite(*loaded.context, camera, 32, 24);
  }
}

// A Camera filled in directly bypasses make_camera's clamps: its rays must still be finite unit
// vectors (a NaN ray aborted the process inside Embree), and renders finite.
TEST(StabilityMatrix, CamerasBuiltDirectlyGiveFiniteRays) {
  const LoadedScene& loaded = scene_named("box-environment");
  Camera base = make_camera(make_origin_camera(0.7f), 16, 12, LensSettings{3.0f, 0.1f, 0, 0.0f});
  const float nan = std::nanf("");
  for (float focus : {0.0f, -1.0f, nan, 1e-45f, 1e-40f, INFINITY, 3e38f})
    for (float radius : {0.0f, 0.05f, 1e15f, nan}) {
      SCOPED_TRACE(::testing::Message() << "focus " << focus << " aperture radius " << radius);
      Camera camera = base;
      camera.focus_distance = focus;
      camera.aperture_radius = radius;
      for (float u : {0.0f, 0.5f, 0.999f})
        for (float v : {0.0f, 0.5f, 0.999f}) {
          const Ray ray = generate_camera_ray(camera, glm::vec2(3.5f, 7.5f), glm::vec2(u, v));
          ASSERT_TRUE(std::isfinite(ray.origin.x) && std::isfinite(ray.origin.y) && std::isfinite(ray.origin.z));
          ASSERT_NEAR(glm::length(ray.direction), 1.0f, 1e-5f);
        }
      EXPECT_TRUE(std::isfinite(coc_diameter_pixels(camera, 2.0f)));
      expect_stratified_finite(*loaded.context, camera, 16, 12);
      FourierParams fp;
      fp.analysis.target_error = 0.2f;
      FourierRender render(*loaded.context, camera, fp);
      render.run();
      expect_render_layers_finite(render.result(), 16, 12);
      expect_analysis_layers_finite(render.maps());
    }
}

// ---------------------------------------------------------------------------------------------
// The command line: extreme values render, invalid ones are refused.

namespace fs = std::filesystem;

class StabilityCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::path(::testing::TempDir()) / ("fdof_stability_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    scene = std::string(FDOF_SOURCE_DIR) + "/assets/scenes/cubes/cubes.gltf";
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string out(const std::string& name) const { return (dir / name).string(); }
  fs::path dir;
  std::string scene;
};

TEST_F(StabilityCli, InvalidValuesAreRefusedNamingTheFlagAndWhy) {
  struct Refused {
    std::string args;
    std::string flag;
    std::string why;  // a part of the reason
  };
  const std::vector<Refused> cases = {
      {"--focus 0", "--focus", "> 0"},
      {"--focus -2", "--focus", "> 0"},
      {"--focus inf", "--focus", "finite"},
      {"--aperture -0.01", "--aperture", ">= 0"},
      {"--aperture nan", "--aperture", "finite"},
      {"--aperture 1e19", "--aperture", "at most 1e15"},
      {"--fstop 1e-20", "--fstop", "at most 1e15 metres"},
      {"--fstop 1e-300", "--fstop", "positive f-number"},
      {"--focus 1e-40", "--focus", "1.2e-38"},
      {"--focus 1e-60", "--focus", "1.2e-38"},
      {"--focus 1e39", "--focus", "3.4e38"},
      {"--fstop 0", "--fstop", "positive"},
      {"--fstop -1", "--fstop", "positive"},
      {"--width 0", "--width", "between 1 and"},
      {"--height 0", "--height", "between 1 and"},
      {"--width -5", "--width", "between 1 and"},
      {"--method fourier --max-image-spp 0", "--max-image-spp", "(0, 1e6]"},
      {"--method fourier --max-image-spp -1", "--max-image-spp", "(0, 1e6]"},
      {"--method fourier --max-image-spp 2e6", "--max-image-spp", "(0, 1e6]"},
      {"--method fourier --max-lens-spp 0", "--max-lens-spp", "between 1 and"},
      {"--method fourier --max-lens-spp -3", "--max-lens-spp", "between 1 and"},
      {"--method fourier --max-lens-spp 1.5", "--max-lens-spp", "not an integer"},
      {"--method fourier --max-lens-spp 1e9", "--max-lens-spp", "between 1 and"},
      {"--method fourier --target-error 0", "--target-error", "from 1e-06 to 1e+09"},
      {"--method fourier --target-error -0.1", "--target-error", "from 1e-06 to 1e+09"},
      {"--method fourier --target-error nan", "--target-error", "finite"},
      {"--method fourier --grid 0", "--grid", "between"},
  };
  for (const Refused& c : cases) {
    for (const std::string command : {"render", "analyze"}) {
      std::string args = c.args;
      if (command == "analyze") {
        const std::string method = "--method fourier ";
        if (args.rfind(method, 0) == 0) args = args.substr(method.size());
      }
      // The small size, but for the dimension under test (a flag may be given once).
      std::string size;
      if (args.find("--width") == std::string::npos) size += " --width 8";
      if (args.find("--height") == std::string::npos) size += " --height 6";
      const CliRun r = testing::run_fdof(command + " " + scene + size + " --quiet " + args + " -o " + out("x.exr"));
      EXPECT_EQ(r.exit_code, 2) << command << " " << args << "\n" << r.output;
      EXPECT_NE(r.output.find(c.flag), std::string::npos) << command << " " << args << "\n" << r.output;
      EXPECT_NE(r.output.find(c.why), std::string::npos) << command << " " << args << "\n" << r.output;
      EXPECT_FALSE(fs::exists(out("x.exr"))) << command << " " << args;
    }
  }
}

TEST_F(StabilityCli, ExtremeButValidValuesRender) {
  const std::vector<std::string> cases = {
      "--aperture 0 --spp 2",
      "--aperture 1e-9 --spp 2",
      "--aperture 100 --spp 2",
      "--fstop 0.01 --spp 2",
      "--focus 1e-6 --spp 2",
      "--focus 1e9 --spp 2",
      "--focus 1.2e-38 --aperture 1 --spp 2",
      "--focus 3.4e38 --spp 2",
      "--aperture 1e15 --spp 2",
      "--method fourier --focus 1.2e-38 --aperture 1 --target-error 0.3",
      "--width 1 --height 1 --spp 2",
      "--width 7 --height 3 --spp 2",
      "--method fourier --max-image-spp 1e6 --max-lens-spp 1000000 --target-error 0.3",
      "--method fourier --max-image-spp 1 --max-lens-spp 1 --target-error 0.3",
      "--method fourier --max-lens-spp 1e6 --target-error 0.3",  // 1e6 read as an integer
      "--method fourier --target-error 1e9",
      "--method fourier --ray-budget 2e4",  // as docs/adaptive.md writes budgets
      "--method blur --focus 1e-6 --aperture 100 --spp 2",
      "--method adaptive-lens --target-error 1e9 --fstop 0.01",
  };
  for (const std::string& args : cases) {
    const std::string path = out("ok.exr");
    std::string size = args.find("--width") == std::string::npos ? "--width 16 --height 12 " : "";
    const auto t0 = Clock::now();
    const CliRun r = testing::run_fdof("render " + scene + " " + size + "--bounces 0 --quiet " + args + " -o " + path);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.output;
    EXPECT_LT(seconds_since(t0), kMaxSecondsPerRender) << args;
    EXPECT_TRUE(fs::exists(path)) << args;
    fs::remove(path);
  }
}

}  // namespace
}  // namespace fdof
