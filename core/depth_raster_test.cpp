// The rasterized depth map against the ray tracer's (brute force: Embree, one ray a pixel), and
// against analytic depths where pixel centres fall exactly on shared edges and triangles cross
// the camera's plane.
#include "core/depth_raster.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "core/image.h"
#include "core/integrator.h"
#include "core/raytracer.h"
#include "core/setup.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {

using testing::make_origin_camera;

glm::vec3 pixel_direction(const Camera& camera, int x, int y) {
  const float fx = (2.0f * (float(x) + 0.5f) / float(camera.width) - 1.0f) * camera.tan_half_x;
  const float fy = (1.0f - 2.0f * (float(y) + 0.5f) / float(camera.height)) * camera.tan_half_y;
  return camera.rotation * glm::vec3(fx, fy, -1.0f);
}

// The analysis' traced depth map: from the lens centre through each pixel centre, t along
// R (x_film, y_film, -1), which is the view depth.
Image traced_depth(const Scene& scene, const Camera& camera) {
  const RayTracer tracer(scene);
  Image z(camera.width, camera.height, 1, kMissDepth);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      const Hit hit = tracer.intersect(camera.origin, pixel_direction(camera, x, y), 0.0f);
      if (hit.valid() && std::isfinite(hit.t)) z.at(x, y, 0) = std::max(hit.t, 0.0f);
    }
  return z;
}

Image drawn_depth(const Scene& scene, const Camera& camera, int threads, RasterBlocks blocks = RasterBlocks::widest) {
  tbb::task_arena arena(threads);
  Image z(camera.width, camera.height, 1, kMissDepth);
  rasterize_depth(scene, camera, camera.width, camera.height, z.pixels.data(), arena, blocks);
  return z;
}

// The same floats bit for bit (== would take -0 for 0).
bool same_bits(const Image& a, const Image& b) {
  return a.pixels.size() == b.pixels.size() && std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

Camera origin_camera(int width, int height, float yfov = 0.8f) {
  return make_camera(make_origin_camera(yfov), width, height, LensSettings{1.0f, 0.0f, 0, 0.0f});
}

Mesh mesh_of(std::vector<glm::vec3> positions, std::vector<glm::uvec3> triangles) {
  Mesh m;
  m.name = "test";
  m.normals.assign(positions.size(), glm::vec3(0, 0, 1));
  m.positions = std::move(positions);
  m.triangles = std::move(triangles);
  return m;
}

Scene scene_of(std::vector<Mesh> meshes) {
  Scene s;
  s.materials.push_back(Material{});
  s.meshes = std::move(meshes);
  return s;
}

TEST(DepthRaster, MatchesTheTracedDepthMapOnTheBuiltInScenes) {
  std::vector<std::string> paths;
  for (const char* name : {"cubes", "snooker", "kitchen", "default"})
    paths.push_back(std::string(FDOF_SOURCE_DIR) + "/assets/scenes/" + name + "/" + name + ".gltf");
  const std::string helmet = std::string(FDOF_SHARED_DIR) + "/scenes/damaged-helmet/HelmetRow.gltf";
  if (std::filesystem::exists(helmet)) paths.push_back(helmet);
  for (const std::string& path : paths) {
    // Neither a multiple of 4 (a row's last group) nor of 16 (the last band).
    const testing::SceneView view = testing::load_scene_view(path, 161, 97);
    const Scene& scene = *view.scene;
    const Camera& camera = view.camera;
    const Image traced = traced_depth(scene, camera);
    const Image drawn = drawn_depth(scene, camera, 2);
    int hits = 0, agree = 0, coverage_differs = 0;
    for (size_t i = 0; i < traced.pixels.size(); ++i) {
      const float a = traced.pixels[i], b = drawn.pixels[i];
      ASSERT_TRUE(std::isfinite(b)) << path << " pixel " << i;
      if ((a < kMissDepth) != (b < kMissDepth)) {
        ++coverage_differs;
        continue;
      }
      if (!(a < kMissDepth)) continue;
      ++hits;
      if (std::abs(a - b) <= 1e-5f * a) ++agree;
    }
    // A ray through a pixel centre within rounding of a silhouette edge may meet either side:
    // at 1280x720 the kitchen's 921,600 pixels had 23 such; at this size none of these scenes
    // has any.
    EXPECT_GT(hits, 1000) << path;
    const int allowed = 2;
    EXPECT_LE(coverage_differs, allowed) << path;
    EXPECT_GE(agree, hits - allowed) << path << ": " << hits - agree << " of " << hits << " depths differ";
    // The same bits whatever the threads.
    EXPECT_EQ(drawn_depth(scene, camera, 1).pixels, drawn.pixels) << path;
  }
}

// The eight-pixel blocks (AVX2) against the four-pixel ones (SSE): the same bits, on the shipped
// scenes at a size that is no multiple of either (a row's last block is partial) and at the
// viewer's 1280x720, and on a floor seen at a grazing angle. (The watertightness test below
// compares them where pixel centres lie exactly on edges.)
TEST(DepthRaster, EightPixelBlocksDrawTheSameBitsAsFour) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2: only the four-pixel blocks run";
  for (const char* name : {"cubes", "kitchen", "default"})
    for (const glm::ivec2 size : {glm::ivec2(161, 97), glm::ivec2(1280, 720)}) {
      const std::string path = std::string(FDOF_SOURCE_DIR) + "/assets/scenes/" + name + "/" + name + ".gltf";
      const testing::SceneView view = testing::load_scene_view(path, size.x, size.y);
      const Image sse = drawn_depth(*view.scene, view.camera, 2, RasterBlocks::sse);
      const Image wide = drawn_depth(*view.scene, view.camera, 2, RasterBlocks::widest);
      int covered = 0;
      for (float z : sse.pixels) covered += z < kMissDepth;
      EXPECT_GT(covered, size.x * size.y / 2) << name;
      EXPECT_TRUE(same_bits(wide, sse)) << name << " at " << size.x << "x" << size.y;
    }
  // A floor 1 cm below the eye, from 5 cm to 200 m, its triangles seen edge-on toward the horizon.
  const int w = 83, h = 61;
  const Camera camera = origin_camera(w, h);
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;
  const int n = 40;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) positions.push_back({-50.0f + 100.0f * float(i) / n, -0.01f, -0.05f - 200.0f * float(j) / n});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
      triangles.push_back((i + j) % 2 ? glm::uvec3(a, b, d) : glm::uvec3(a, b, c));
      triangles.push_back((i + j) % 2 ? glm::uvec3(a, d, c) : glm::uvec3(b, d, c));
    }
  const Scene floor = scene_of({mesh_of(positions, triangles)});
  const Image sse = drawn_depth(floor, camera, 1, RasterBlocks::sse);
  EXPECT_TRUE(same_bits(drawn_depth(floor, camera, 1, RasterBlocks::widest), sse));
  int covered = 0;
  for (float z : sse.pixels) covered += z < kMissDepth;
  EXPECT_GT(covered, w * h / 5);
}

// A block whose pixels are all at the triangle's nearest depth or nearer is skipped; a pixel's
// depth computed a few ulps in front of that corner must not then depend on how the pixels are
// grouped into blocks (a review found 468 of 4,000 such cases differing: 2 against 1.99999988).
// A quad at depth 2 over the left columns, then triangles whose nearest corner is at depth 2 on
// a pixel centre's ray among them, reaching into the empty columns.
TEST(DepthRaster, ATriangleAtTheDepthOfWhatIsDrawnDrawsAlikeInEveryBlockSize) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2: only the four-pixel blocks run";
  const int w = 16, h = 8;
  const Camera camera = origin_camera(w, h);
  const auto ray = [&](float px, float py) { return glm::vec3(pixel_direction(camera, int(px), int(py))); };
  std::mt19937 rng(25);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int differing = 0, below_corner = 0;
  for (int k = 0; k < 1000; ++k) {
    // The quad over columns 0 to 7, at depth 2 exactly (its corners on the view's -z axis' plane).
    const float d = 2.0f, tx = camera.tan_half_x, ty = camera.tan_half_y;
    Mesh quad = mesh_of({{-tx * d, -ty * d, -d}, {0.0f, -ty * d, -d}, {0.0f, ty * d, -d}, {-tx * d, ty * d, -d}}, {{0, 1, 2}, {0, 2, 3}});
    // A triangle with its nearest corner on the ray of pixel (4-7, y), at depth 2, the others
    // deeper and to the right.
    const glm::vec3 corner = ray(4.0f + 4.0f * u(rng), float(h) * u(rng)) * d;
    const glm::vec3 b = ray(8.0f + 8.0f * u(rng), float(h) * u(rng)) * (d + 0.5f + 3.0f * u(rng));
    const glm::vec3 c = ray(8.0f + 8.0f * u(rng), float(h) * u(rng)) * (d + 0.5f + 3.0f * u(rng));
    const Scene scene = scene_of({quad, mesh_of({corner, b, c}, {{0, 1, 2}})});
    const Image sse = drawn_depth(scene, camera, 1, RasterBlocks::sse);
    const Image wide = drawn_depth(scene, camera, 1, RasterBlocks::widest);
    differing += !same_bits(sse, wide);
    for (float z : sse.pixels) below_corner += z < d;
  }
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(below_corner, 0) << "a depth in front of the triangle's nearest corner";
}

// A plane cut into a grid of triangles whose vertices sit on pixel-centre rays, so that pixel
// centres lie on shared edges and at shared vertices (exactly, at a power-of-two depth, where
// the vertices are the rays' directions scaled exactly); the diagonals alternate and half the
// triangles are wound the other way. No pixel may fall through the cracks (the 3D edge test
// alone left pixels at vertices to none of the six triangles around them; the 2D test decided
// per triangle left pixels along the edge between a triangle in front and one crossing the
// camera's plane to neither), and each takes the plane's depth.
TEST(DepthRaster, WatertightWherePixelCentresLieOnSharedEdgesAndVertices) {
  const int w = 64, h = 48;
  const Camera camera = origin_camera(w, h);
  for (const float depth : {3.0f, 2.0f, 0.7f, 1024.0f})
    for (const int n : {16, 7})
      for (const bool last_row_behind : {false, true}) {
      std::vector<glm::vec3> positions;
      std::vector<glm::uvec3> triangles;
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          // On the rays of whole pixels, from past the image's left and top edges to past its right
          // and bottom ones.
          const float px = std::round(-1.5f + float(i) * float(w + 2) / float(n));
          const float py = std::round(-1.5f + float(j) * float(h + 2) / float(n));
          const float fx = (2.0f * (px + 0.5f) / float(w) - 1.0f) * camera.tan_half_x;
          const float fy = (1.0f - 2.0f * (py + 0.5f) / float(h)) * camera.tan_half_y;
          glm::vec3 p = glm::vec3(fx, fy, -1.0f) * depth;
          // The last row of triangles then crosses the camera's plane: along their edge with the
          // row above, a triangle in front meets one that reaches behind the camera.
          if (last_row_behind && j == n) p = glm::vec3(p.x, p.y - 10.0f, 1.0f);
          positions.push_back(p);
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
          const bool flip = (i + j) % 2 == 0;
          if (i % 2 == 0) {
            triangles.push_back(flip ? glm::uvec3(a, b, d) : glm::uvec3(a, d, b));
            triangles.push_back(flip ? glm::uvec3(a, d, c) : glm::uvec3(a, c, d));
          } else {
            triangles.push_back(flip ? glm::uvec3(a, b, c) : glm::uvec3(a, c, b));
            triangles.push_back(flip ? glm::uvec3(b, d, c) : glm::uvec3(b, c, d));
          }
        }
      const Scene scene = scene_of({mesh_of(positions, triangles)});
      const Image drawn = drawn_depth(scene, camera, 2);
      // The four-pixel blocks too, where the processor's eight-pixel ones drew the above.
      ASSERT_TRUE(same_bits(drawn_depth(scene, camera, 2, RasterBlocks::sse), drawn));
      // Against the traced map where the surface bends behind the camera (the tracer has no
      // hole there either), else against the plane.
      const Image traced = last_row_behind ? traced_depth(scene, camera) : Image();
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const float expected = last_row_behind ? traced.at(x, y, 0) : depth;
          ASSERT_LT(expected, kMissDepth);
          ASSERT_NEAR(drawn.at(x, y, 0), expected, 1e-5f * expected)
              << "pixel " << x << ", " << y << ", depth " << depth << ", n " << n << (last_row_behind ? ", last row behind" : "");
        }
      }
}

// A floor far wider than the view, passing under and behind the camera: the part behind is left
// out, every pixel below the horizon takes the floor's analytic depth, none above it.
TEST(DepthRaster, ClipsTrianglesThatCrossTheCameraPlane) {
  const int w = 80, h = 60;
  const Camera camera = origin_camera(w, h);
  const float floor_y = -1.0f;
  // Up to 1e15 m: a clip of the part nearer than 1e-5 of the triangle's depth extent lost the
  // whole visible floor from 1e8 m.
  for (const float reach : {1e4f, 1e8f, 1e15f}) {
  const Scene scene = scene_of({mesh_of({{-reach, floor_y, reach}, {reach, floor_y, reach}, {reach, floor_y, -reach}, {-reach, floor_y, -reach}},
                                        {{0, 1, 2}, {0, 2, 3}})});
  const Image drawn = drawn_depth(scene, camera, 2);
  int floor_pixels = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float fy = (1.0f - 2.0f * (float(y) + 0.5f) / float(h)) * camera.tan_half_y;
      const float z = drawn.at(x, y, 0);
      if (fy >= 0.0f) {
        EXPECT_EQ(z, kMissDepth) << x << ", " << y;
        continue;
      }
      const float expected = floor_y / fy;  // t (x, fy, -1) meets y = floor_y
      if (expected > reach) continue;       // past the floor's far edge
      ++floor_pixels;
      EXPECT_NEAR(z, expected, 1e-5f * expected) << x << ", " << y << ", reach " << reach;
    }
  EXPECT_GT(floor_pixels, w * h / 3) << "reach " << reach;
  }
}

// A floor seen from 1 cm and 10 cm above it by a camera turned about all three axes, in
// triangles of 20 and 250 m: the plane's depth in camera space is a small difference of large
// terms. Within 1e-4 (the traced rays, whose world-space floor normal is exact, within 2e-7; in
// float the triple product missed by 4e-5 at 1 cm before it was taken in double).
TEST(DepthRaster, FloorAtAGrazingAngle) {
  const int w = 160, h = 120;
  for (const float height : {0.01f, 0.1f})
    for (const int n : {4, 50}) {
      Camera camera = origin_camera(w, h);
      camera.origin = glm::vec3(0.123f, height, 0.456f);
      const float a = 0.37f, b = 0.02f, c = 0.05f;  // radians about y, x and z
      const glm::mat3 ry(std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a));
      const glm::mat3 rx(1, 0, 0, 0, std::cos(b), std::sin(b), 0, -std::sin(b), std::cos(b));
      const glm::mat3 rz(std::cos(c), std::sin(c), 0, -std::sin(c), std::cos(c), 0, 0, 0, 1);
      camera.rotation = ry * rx * rz;
      std::vector<glm::vec3> positions;
      std::vector<glm::uvec3> triangles;
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) positions.push_back({-500.0f + 1000.0f * float(i) / float(n), 0.0f, -1000.0f * float(j) / float(n)});
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const uint32_t p = uint32_t(j * (n + 1) + i), q = p + 1, r = p + uint32_t(n + 1), t = r + 1;
          triangles.push_back({p, q, t});
          triangles.push_back({p, t, r});
        }
      const Image drawn = drawn_depth(scene_of({mesh_of(positions, triangles)}), camera, 2);
      int floor_pixels = 0, past_1e5 = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const glm::vec3 d = pixel_direction(camera, x, y);
          const double t = -double(camera.origin.y) / double(d.y);  // t along d to y = 0
          const glm::dvec3 p = glm::dvec3(camera.origin) + t * glm::dvec3(d);
          if (!(t > 0.0) || std::abs(p.x) > 499.0 || p.z > -1.0 || p.z < -999.0) continue;  // off the floor or by its edge
          ++floor_pixels;
          const double z = drawn.at(x, y, 0);
          EXPECT_NEAR(z, t, 1e-4 * t) << x << ", " << y << ", height " << height << ", cells " << n;
          past_1e5 += std::abs(z - t) > 1e-5 * t;
        }
      EXPECT_GT(floor_pixels, 100) << "height " << height;
      // The float triple product put two thirds of them past 1e-5; the double one, a few.
      EXPECT_LE(past_1e5, floor_pixels / 20) << "height " << height << ", cells " << n;
    }
}

// Zero-area triangles, NaN and infinite vertices, indices past the vertices and a triangle in
// the camera's plane draw nothing; a valid triangle among them is drawn as if alone.
TEST(DepthRaster, LeavesOutDegenerateAndNonFiniteTriangles) {
  const int w = 40, h = 30;
  const Camera camera = origin_camera(w, h);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Mesh bad = mesh_of({{0, 0, -2}, {0, 0, -2}, {1, 1, -2}, {nan, 0, -2}, {0, inf, -2}, {-1, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 2, -2}},
                     {{0, 1, 2}, {0, 2, 8}, {3, 0, 2}, {4, 0, 2}, {0, 2, 99}, {5, 6, 7}});
  const Mesh good = mesh_of({{-0.5f, -0.5f, -2.0f}, {0.5f, -0.5f, -2.0f}, {0.0f, 0.5f, -2.0f}}, {{0, 1, 2}});
  const Image alone = drawn_depth(scene_of({good}), camera, 2);
  const Image among = drawn_depth(scene_of({bad, good}), camera, 2);
  int drawn = 0;
  for (size_t i = 0; i < alone.pixels.size(); ++i) {
    ASSERT_TRUE(std::isfinite(among.pixels[i]));
    ASSERT_EQ(among.pixels[i], alone.pixels[i]) << i;
    drawn += alone.pixels[i] < kMissDepth;
  }
  EXPECT_GT(drawn, 20);
}

// Depths from 1e-3 to 1e6 m in one image, and a triangle far from the origin seen from a
// camera beside it: the depths are the planes' to 1e-5.
TEST(DepthRaster, DepthsOverManyDecadesAndFarFromTheOrigin) {
  const int w = 48, h = 36;
  Camera camera = origin_camera(w, h);
  std::vector<Mesh> meshes;
  const float depths[4] = {1e-3f, 1.0f, 1e3f, 1e6f};
  for (int k = 0; k < 4; ++k) {
    // Quadrant k of the view, a plane facing the camera at depths[k].
    const float d = depths[k], sx = (k % 2 == 0 ? -1.0f : 1.0f), sy = (k / 2 == 0 ? 1.0f : -1.0f);
    meshes.push_back(mesh_of({{0, 0, -d}, {sx * d, 0, -d}, {sx * d, sy * d, -d}, {0, sy * d, -d}}, {{0, 1, 2}, {0, 2, 3}}));
  }
  const Image drawn = drawn_depth(scene_of(meshes), camera, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float expected = depths[(x < w / 2 ? 0 : 1) + (y < h / 2 ? 0 : 2)];
      EXPECT_NEAR(drawn.at(x, y, 0), expected, 1e-5f * expected) << x << ", " << y;
    }
  // The same image 1e5 m from the origin.
  const glm::vec3 far(1e5f, -2e5f, 3e5f);
  for (Mesh& m : meshes)
    for (glm::vec3& p : m.positions) p += far;
  camera.origin += far;
  const Image moved = drawn_depth(scene_of(meshes), camera, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float expected = depths[(x < w / 2 ? 0 : 1) + (y < h / 2 ? 0 : 2)];
      // Float positions 1e5 m out are 8 mm apart: the nearest plane (1 mm) is lost in them.
      if (expected < 1.0f) continue;
      EXPECT_NEAR(moved.at(x, y, 0), expected, 2e-2f + 1e-5f * expected) << x << ", " << y;
    }
}

}  // namespace
}  // namespace fdof
