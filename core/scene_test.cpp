#include "core/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/loaders.h"
#include "tests/warning_capture.h"

namespace fdof {
namespace {

using fdof::testing::WarningCapture;

const float kNan = std::numeric_limits<float>::quiet_NaN();

void expect_vec3_near(glm::vec3 a, glm::vec3 b, float tol = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

Mesh unit_quad_xy() {
  Mesh m;
  m.name = "quad";
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(FinalizeScene, EmptySceneGetsDefaultMaterialAndEnvironment) {
  Scene s;
  finalize_scene(s);
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].name, "default");
  expect_vec3_near(s.materials[0].base_color, glm::vec3(0.8f));
  expect_vec3_near(s.materials[0].specular_color, glm::vec3(0.0f));  // Lambertian: no specular lobe
  EXPECT_FALSE(material_is_emissive(s, s.materials[0]));
  EXPECT_TRUE(s.default_environment);
  EXPECT_EQ(s.environment, glm::vec3(kDefaultEnvironmentRadiance));
}

TEST(FinalizeScene, MaterialIndexClampedIntoRange) {
  WarningCapture capture;
  Scene s;
  s.materials.resize(2);
  Mesh a = unit_quad_xy(), b = unit_quad_xy();
  a.material = 7;
  b.material = -3;
  s.meshes = {a, b};
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0].material, 1);
  EXPECT_EQ(s.meshes[1].material, 0);
  EXPECT_EQ(capture.count_containing("material index"), 2u);
}

TEST(FinalizeScene, GeneratedNormalsAreAreaWeighted) {
  // Vertex 0 at the origin is shared by a triangle in the XY plane (area 2, normal +Z) and
  // one in the XZ plane (area 1, normal -Y): its normal is normalize(2 * (0,0,1) + 1 * (0,-1,0)).
  Scene s;
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}};
  // (0,1,2): cross((2,0,0), (0,2,0)) = (0,0,4), area 2. (0,1,3): cross((2,0,0), (0,0,1)) = (0,-2,0), area 1.
  m.triangles = {{0, 1, 2}, {0, 1, 3}};
  s.meshes = {m};
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& out = s.meshes[0];
  ASSERT_EQ(out.normals.size(), 4u);
  expect_vec3_near(out.normals[0], glm::normalize(glm::vec3(0, -1, 2)));
  expect_vec3_near(out.normals[1], glm::normalize(glm::vec3(0, -1, 2)));
  expect_vec3_near(out.normals[2], glm::vec3(0, 0, 1));
  expect_vec3_near(out.normals[3], glm::vec3(0, -1, 0));
}

TEST(FinalizeScene, CancellingFacesFallBackToFaceNormal) {
  // The same triangle twice with opposite winding: the area-weighted sum is zero at every
  // vertex, so each vertex takes the normal of a face it belongs to.
  Scene s;
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 1}};
  s.meshes = {m};
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  for (const glm::vec3& n : s.meshes[0].normals) {
    EXPECT_NEAR(std::abs(n.z), 1.0f, 1e-6f);
    EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
  }
}

TEST(FinalizeScene, GivenNormalsAreNormalisedAndBadOnesReplaced) {
  WarningCapture capture;
  Scene s;
  Mesh m = unit_quad_xy();
  m.normals = {{0, 0, 5}, {0, 0.6f, 0.8f}, {kNan, 0, 1}, {0, 0, 0}};
  m.uvs = {{0, 0}, {1, kNan}, {1, 1}, {0, 1}};
  s.meshes = {m};
  finalize_scene(s);
  const Mesh& out = s.meshes[0];
  expect_vec3_near(out.normals[0], {0, 0, 1});
  expect_vec3_near(out.normals[1], {0, 0.6f, 0.8f});
  expect_vec3_near(out.normals[2], {0, 0, 1});  // generated: the quad faces +Z
  expect_vec3_near(out.normals[3], {0, 0, 1});
  EXPECT_EQ(out.uvs[1], glm::vec2(0, 0));
  EXPECT_EQ(out.uvs[2], glm::vec2(1, 1));
  EXPECT_EQ(capture.count_containing("normals replaced"), 1u);
  EXPECT_EQ(capture.count_containing("texture coordinates replaced"), 1u);
}

TEST(FinalizeScene, BadTrianglesDroppedWithOneWarningPerMesh) {
  WarningCapture capture;
  Scene s;
  Mesh m;
  m.name = "mixed";
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {kNan, 0, 0}, {2, 0, 0}, {0, 0, 7}};
  m.triangles = {
      {0, 1, 2},   // good
      {0, 1, 9},   // index out of range
      {0, 3, 2},   // non-finite vertex
      {0, 1, 4},   // collinear: zero area
      {1, 1, 2},   // repeated vertex: zero area
      {0, 5, 1},   // good
  };
  s.meshes = {m};
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& out = s.meshes[0];
  ASSERT_EQ(out.triangles.size(), 2u);
  // Vertices 3 (NaN) and 4 (only in a dropped triangle) are gone; the rest keep their order.
  ASSERT_EQ(out.positions.size(), 4u);
  EXPECT_EQ(out.positions[3], glm::vec3(0, 0, 7));
  EXPECT_EQ(out.triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(out.triangles[1], glm::uvec3(0, 3, 1));
  for (const glm::vec3& p : out.positions) EXPECT_TRUE(std::isfinite(p.x + p.y + p.z));
  ASSERT_EQ(fdof::testing::captured_warnings().size(), 1u);
  const std::string& w = fdof::testing::captured_warnings()[0];
  EXPECT_NE(w.find("mixed"), std::string::npos) << w;
  EXPECT_NE(w.find("dropped 4 of 6"), std::string::npos) << w;
  EXPECT_NE(w.find("1 with vertex indices out of range"), std::string::npos) << w;
  EXPECT_NE(w.find("1 with non-finite positions"), std::string::npos) << w;
  EXPECT_NE(w.find("2 with zero area"), std::string::npos) << w;
}

TEST(FinalizeScene, EmptiedMeshesAreRemoved) {
  WarningCapture capture;
  Scene s;
  Mesh bad;
  bad.name = "allbad";
  bad.positions = {{kNan, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad.triangles = {{0, 1, 2}};
  Mesh none;  // no triangles at all
  s.meshes = {bad, unit_quad_xy(), none};
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].name, "quad");
  EXPECT_EQ(capture.count_containing("removed"), 1u);
}

TEST(FinalizeScene, MismatchedAttributeArraysAreRepaired) {
  WarningCapture capture;
  Scene s;
  Mesh m = unit_quad_xy();
  m.normals = {{1, 0, 0}};  // one normal for four vertices
  m.uvs = {{0, 0}, {1, 1}};
  s.meshes = {m};
  finalize_scene(s);
  const Mesh& out = s.meshes[0];
  ASSERT_EQ(out.normals.size(), 4u);
  expect_vec3_near(out.normals[0], {0, 0, 1});
  EXPECT_TRUE(out.uvs.empty());
  EXPECT_EQ(fdof::testing::captured_warnings().size(), 2u);
}

TEST(FinalizeScene, DefaultEnvironmentOnlyWhenNothingLights) {
  {
    Scene s;
    s.meshes = {unit_quad_xy()};
    s.lights.push_back(PunctualLight{});
    finalize_scene(s);
    EXPECT_FALSE(s.default_environment);
    EXPECT_EQ(s.environment, glm::vec3(0.0f));
  }
  {
    Scene s;
    Material emitter;
    emitter.emissive_factor = glm::vec3(1, 1, 1);
    s.materials = {Material{}, emitter};
    Mesh m = unit_quad_xy();
    m.material = 1;
    s.meshes = {m};
    finalize_scene(s);
    EXPECT_FALSE(s.default_environment);
  }
  {
    // An emissive material no mesh uses lights nothing.
    Scene s;
    Material emitter;
    emitter.emissive_factor = glm::vec3(1, 1, 1);
    s.materials = {Material{}, emitter};
    s.meshes = {unit_quad_xy()};
    finalize_scene(s);
    EXPECT_TRUE(s.default_environment);
  }
  {
    // Emission only through an emissive texture (a glow map) does not count as lighting.
    Scene s;
    Material glow;
    glow.emissive_factor = glm::vec3(1, 1, 1);
    glow.emissive_texture = 0;
    s.textures = {make_fallback_texture("glow")};
    s.materials = {glow};
    s.meshes = {unit_quad_xy()};
    finalize_scene(s);
    EXPECT_TRUE(s.default_environment);
    EXPECT_TRUE(material_is_emissive(s, s.materials[0]));
  }
}

TEST(Scene, MaterialIsEmissive) {
  Scene s;
  Material m;
  EXPECT_FALSE(material_is_emissive(s, m));
  m.emissive_factor = glm::vec3(0, 0.5f, 0);
  EXPECT_TRUE(material_is_emissive(s, m));
  m.emissive_strength = 0.0f;
  EXPECT_FALSE(material_is_emissive(s, m));
  m.emissive_strength = 20.0f;
  EXPECT_TRUE(material_is_emissive(s, m));
}

TEST(Scene, BoundsCoverAllMeshes) {
  Scene s;
  EXPECT_TRUE(scene_bounds(s).empty());
  Mesh a = unit_quad_xy();
  Mesh b;
  b.positions = {{-2, 5, 1}, {3, -1, -4}};
  s.meshes = {a, b};
  const Bounds bb = scene_bounds(s);
  EXPECT_FALSE(bb.empty());
  EXPECT_EQ(bb.min, glm::vec3(-2, -1, -4));
  EXPECT_EQ(bb.max, glm::vec3(3, 5, 1));
}

TEST(LoadScene, UnknownExtensionNamesTheFile) {
  try {
    load_scene("/some/where/model.ply");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/some/where/model.ply"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_scene("no_extension"), InputError);
  EXPECT_THROW(load_scene("/tmp.dir/file"), InputError);
}

TEST(LoadScene, ExtensionIsCaseInsensitiveAndFinalizes) {
  const std::string path = ::testing::TempDir() + "/fdof_scene_test_TRIANGLE.OBJ";
  {
    std::ofstream f(path);
    f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  }
  const Scene s = load_scene(path);
  EXPECT_EQ(s.path, path);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 1u);
  ASSERT_EQ(s.meshes[0].normals.size(), 3u);  // finalize_scene ran: normals generated
  expect_vec3_near(s.meshes[0].normals[0], {0, 0, 1});
  EXPECT_TRUE(s.default_environment);
}

TEST(LoadScene, MissingFileIsInputError) {
  for (const char* name : {"/nonexistent/a.gltf", "/nonexistent/a.glb", "/nonexistent/a.obj"}) {
    try {
      load_scene(name);
      FAIL() << name;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

// --- hostile values that finalize_scene repairs or refuses (tests/bad_input_test.cpp runs the
// same through the command line) ----------------------------------------------------------------

const float kInf = std::numeric_limits<float>::infinity();

TEST(FinalizeScene, NonFiniteAndNegativeMaterialFactorsAreRepaired) {
  WarningCapture capture;
  Scene s;
  s.path = "m.gltf";
  Material m;
  m.name = "bad";
  m.base_color = {kNan, 0.5f, 0.5f};
  m.specular_color = {-1.0f, 0.25f, 0.0f};
  m.metallic = kInf;
  m.roughness = -3.0f;
  m.phong_exponent = kNan;
  m.normal_scale = -kInf;
  m.emissive_factor = {kInf, 1.0f, -2.0f};
  m.emissive_strength = kNan;
  m.base_color_texture = 5;  // no textures at all
  Material fine;
  fine.name = "fine";
  fine.base_color = {1.1f, 1.05f, 0.8f};  // above 1 on purpose (the kitchen does this): left alone
  s.materials = {m, fine};
  Mesh quad = unit_quad_xy();
  s.meshes = {quad};
  finalize_scene(s);
  const Material& a = s.materials[0];
  EXPECT_EQ(a.base_color, glm::vec3(0.8f));
  EXPECT_EQ(a.specular_color, glm::vec3(0.0f, 0.25f, 0.0f));
  EXPECT_EQ(a.metallic, 0.0f);
  EXPECT_EQ(a.roughness, 0.0f);
  EXPECT_EQ(a.phong_exponent, 0.0f);
  EXPECT_EQ(a.normal_scale, 1.0f);
  EXPECT_EQ(a.emissive_strength, 1.0f);
  EXPECT_EQ(a.emissive_factor, glm::vec3(0.0f));  // non-finite: the whole factor is dropped
  EXPECT_EQ(a.base_color_texture, -1);
  EXPECT_EQ(s.materials[1].base_color, glm::vec3(1.1f, 1.05f, 0.8f));
  // One warning for the bad material, naming the file and the material, none for the fine one.
  EXPECT_EQ(capture.count_containing("m.gltf: material 0 'bad': base colour (nan"), 1u) << capture.all();
  EXPECT_EQ(capture.count_containing("'fine'"), 0u) << capture.all();
  EXPECT_EQ(capture.count_containing("base colour texture 5 does not exist"), 1u) << capture.all();
}

TEST(FinalizeScene, NonFiniteFloatTexelsAndShortTexturesAreRepaired) {
  WarningCapture capture;
  Scene s;
  Texture t;
  t.name = "hdr";
  t.width = 2;
  t.height = 1;
  t.texels = {{kNan, 0.5f, kInf, 1.0f}, {0.25f, 0.5f, 0.75f, 1.0f}};
  Texture short_one;
  short_one.name = "short";
  short_one.width = 4;
  short_one.height = 4;
  short_one.texels.resize(3);
  s.textures = {t, short_one};
  finalize_scene(s);
  EXPECT_EQ(texture_texel_at(s.textures[0], 0), glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(texture_texel_at(s.textures[0], 1), glm::vec4(0.25f, 0.5f, 0.75f, 1.0f));
  EXPECT_EQ(s.textures[1].width, 8);  // the 8x8 fallback checker
  EXPECT_EQ(texture_texel_count(s.textures[1]), 64u);
  EXPECT_EQ(capture.count_containing("'hdr': 1 non-finite texels"), 1u) << capture.all();
  EXPECT_EQ(capture.count_containing("'short': 3 texels for 4x4"), 1u) << capture.all();
}

TEST(FinalizeScene, UnusableLightsAndCamerasAreDropped) {
  WarningCapture capture;
  Scene s;
  PunctualLight good, far, bright, dark;
  good.name = "good";
  good.direction = {0, 0, -2};
  far.name = "far";
  far.position = {2e15f, 0, 0};
  bright.name = "bright";
  bright.intensity = kInf;
  dark.name = "negative";
  dark.intensity = -1.0f;
  PunctualLight spot = good;
  spot.name = "spot";
  spot.type = LightType::spot;
  spot.inner_cone_angle = kNan;
  spot.range = -kInf;
  s.lights = {good, far, bright, dark, spot};
  SceneCamera cam, nan_cam, far_cam;
  cam.name = "cam";
  cam.yfov = kInf;
  cam.znear = 0.0f;
  cam.focus_distance = kNan;
  nan_cam.name = "nan";
  nan_cam.camera_to_world[1][1] = kNan;
  far_cam.name = "far";
  far_cam.camera_to_world[3] = glm::vec4(0, 0, 1e16f, 1);
  s.cameras = {nan_cam, cam, far_cam};
  finalize_scene(s);
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].name, "good");
  expect_vec3_near(s.lights[0].direction, {0, 0, -1});  // normalised
  EXPECT_EQ(s.lights[1].name, "spot");
  EXPECT_EQ(s.lights[1].inner_cone_angle, 0.0f);
  EXPECT_EQ(s.lights[1].range, 0.0f);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.cameras[0].name, "cam");
  EXPECT_EQ(s.cameras[0].yfov, SceneCamera().yfov);
  EXPECT_EQ(s.cameras[0].znear, SceneCamera().znear);
  EXPECT_EQ(s.cameras[0].focus_distance, 0.0f);
  EXPECT_EQ(capture.count_containing("the light is ignored"), 3u) << capture.all();
  EXPECT_EQ(capture.count_containing("the camera is ignored"), 2u) << capture.all();
}

TEST(FinalizeScene, FarAwayVerticesAreDroppedLikeNonFiniteOnes) {
  WarningCapture capture;
  Scene s;
  Mesh m = unit_quad_xy();
  m.positions.push_back({0, 0, 3e38f});  // finite, but beyond what a ray can reach
  m.triangles.push_back({0, 1, 4});
  s.meshes = {m};
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 2u);
  EXPECT_EQ(s.meshes[0].positions.size(), 4u);
  EXPECT_EQ(capture.count_containing("1 with positions beyond 1e15 m"), 1u) << capture.all();
  const Bounds b = scene_bounds(s);
  EXPECT_EQ(b.max, glm::vec3(1, 1, 0));
}

TEST(ReadInputFile, RefusesDevicesDirectoriesAndOversizedFiles) {
  std::vector<std::uint8_t> bytes;
  std::string why;
  EXPECT_FALSE(read_input_file("/dev/zero", 1 << 20, bytes, why));
  EXPECT_EQ(why, "not a regular file");
  EXPECT_FALSE(read_input_file(::testing::TempDir(), 1 << 20, bytes, why));
  EXPECT_EQ(why, "not a regular file");
  EXPECT_FALSE(read_input_file("/nonexistent/x", 1 << 20, bytes, why));
  EXPECT_EQ(why, "no such file");
  const std::string path = ::testing::TempDir() + "/fdof_scene_test_read.bin";
  {
    std::ofstream f(path, std::ios::binary);
    f << "0123456789";
  }
  EXPECT_FALSE(read_input_file(path, 9, bytes, why));
  EXPECT_NE(why.find("larger than the limit of 9"), std::string::npos) << why;
  ASSERT_TRUE(read_input_file(path, 10, bytes, why)) << why;
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "0123456789");
}

TEST(LoadScene, AnEmptySceneWarns) {
  WarningCapture capture;
  const std::string path = ::testing::TempDir() + "/fdof_scene_test_empty.obj";
  {
    std::ofstream f(path);
    f << "# nothing\n";
  }
  const Scene s = load_scene(path);
  EXPECT_TRUE(s.meshes.empty());
  EXPECT_EQ(capture.count_containing(path + ": the scene has no renderable triangles"), 1u) << capture.all();
}

TEST(Paths, JoinAndParent) {
  EXPECT_EQ(parent_folder("/a/b/c.obj"), "/a/b");
  EXPECT_EQ(parent_folder("c.obj"), "");
  EXPECT_EQ(parent_folder("/c.obj"), "/");
  EXPECT_EQ(join_path("/a/b", "./t/x.png"), "/a/b/t/x.png");
  EXPECT_EQ(join_path("/a/b/", "x.png"), "/a/b/x.png");
  EXPECT_EQ(join_path("/a/b", "/abs/x.png"), "/abs/x.png");
  EXPECT_EQ(join_path("", "x.png"), "x.png");
}

}  // namespace
}  // namespace fdof
