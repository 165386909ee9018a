// OBJ loading: the hand-written fixtures in tests/data/obj and the shared real scenes.
#include <gtest/gtest.h>
#include <stb/stb_image_write.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/loaders.h"
#include "tests/warning_capture.h"
#include "core/scene.h"

namespace fdof {
namespace {

using fdof::testing::WarningCapture;

const std::string kData = std::string(FDOF_SOURCE_DIR) + "/tests/data/obj";
const std::string kScenes = std::string(FDOF_SHARED_DIR) + "/scenes";

void expect_vec3_near(glm::vec3 a, glm::vec3 b, float tol = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

float mesh_area(const Mesh& m) {
  float a = 0;
  for (const glm::uvec3& t : m.triangles) {
    a += 0.5f * glm::length(glm::cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]));
  }
  return a;
}

const Mesh* mesh_with_material(const Scene& s, const std::string& name) {
  for (const Mesh& m : s.meshes) {
    if (s.materials[size_t(m.material)].name == name) return &m;
  }
  return nullptr;
}

// Copies the quad fixture and its MTL into a fresh folder and writes the 2 x 2 RGB
// checker.png its map_Kd names: (255,0,0) (0,255,0) / (0,0,255) (128,128,128).
std::string staged_quad_fixture() {
  // One folder per test: ctest may run tests as parallel processes.
  const std::string dir = ::testing::TempDir() + "/fdof_obj_test_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(dir);
  for (const char* f : {"quad_negative.obj", "materials.mtl"}) {
    std::filesystem::copy_file(kData + "/" + f, dir + "/" + f, std::filesystem::copy_options::overwrite_existing);
  }
  const unsigned char px[] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 128, 128, 128};
  EXPECT_NE(stbi_write_png((dir + "/checker.png").c_str(), 2, 2, 3, px, 6), 0);
  return dir + "/quad_negative.obj";
}

TEST(LoadObj, QuadsPolygonsAndNegativeIndices) {
  WarningCapture capture;
  const Scene s = load_scene(staged_quad_fixture());
  EXPECT_TRUE(fdof::testing::captured_warnings().empty()) << capture.all();
  ASSERT_EQ(s.meshes.size(), 2u);  // one per material
  const Mesh* quad = mesh_with_material(s, "red");
  const Mesh* pentagon = mesh_with_material(s, "textured");
  ASSERT_TRUE(quad && pentagon);
  EXPECT_EQ(quad->triangles.size(), 2u);
  EXPECT_EQ(quad->positions.size(), 4u);  // corners shared between the two triangles
  EXPECT_NEAR(mesh_area(*quad), 2.0f, 1e-5f);
  EXPECT_EQ(pentagon->triangles.size(), 3u);
  EXPECT_NEAR(mesh_area(*pentagon), 3.0f, 1e-5f);
  for (const glm::vec3& n : quad->normals) expect_vec3_near(n, {0, 1, 0});  // generated, faces +Y
  for (const glm::vec3& p : pentagon->positions) EXPECT_EQ(p.y, 1.0f);
  // v flipped: vt (1, 1) at corner (2, 0, -1) becomes uv (1, 0).
  ASSERT_EQ(quad->uvs.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    if (quad->positions[i] == glm::vec3(2, 0, -1)) {
      EXPECT_EQ(quad->uvs[i], glm::vec2(1, 0));
    }
    if (quad->positions[i] == glm::vec3(2, 0, 0)) {
      EXPECT_EQ(quad->uvs[i], glm::vec2(1, 1));
    }
  }
  EXPECT_TRUE(pentagon->uvs.empty());
}

TEST(LoadObj, MtlValuesAndDiffuseMap) {
  const Scene s = load_scene(staged_quad_fixture());
  ASSERT_EQ(s.materials.size(), 2u);
  const Material& red = s.materials[0];
  EXPECT_EQ(red.name, "red");
  EXPECT_EQ(red.model, MaterialModel::specular_glossy);
  expect_vec3_near(red.base_color, {0.8f, 0.1f, 0.05f});
  expect_vec3_near(red.specular_color, {0.25f, 0.5f, 0.75f});
  EXPECT_EQ(red.phong_exponent, 120.0f);
  EXPECT_FALSE(material_is_emissive(s, red));
  EXPECT_EQ(red.base_color_texture, -1);

  const Material& tex = s.materials[1];
  expect_vec3_near(tex.emissive_factor, {2, 3, 4});
  EXPECT_TRUE(material_is_emissive(s, tex));
  EXPECT_FALSE(s.default_environment);
  ASSERT_GE(tex.base_color_texture, 0);
  const Texture& t = s.textures[size_t(tex.base_color_texture)];
  ASSERT_EQ(t.width, 2);
  ASSERT_EQ(t.height, 2);
  // Row 0 is the top of the image; 8-bit values sRGB-decoded.
  EXPECT_EQ(texture_texel_at(t, 0), glm::vec4(1, 0, 0, 1));
  EXPECT_EQ(texture_texel_at(t, 1), glm::vec4(0, 1, 0, 1));
  EXPECT_EQ(texture_texel_at(t, 2), glm::vec4(0, 0, 1, 1));
  EXPECT_NEAR(texture_texel_at(t, 3).x, srgb_to_linear(128 / 255.0f), 1e-6f);
  EXPECT_NEAR(texture_texel_at(t, 3).x, 0.2158605f, 1e-5f);
}

TEST(LoadObj, MissingMtlWarnsAndUsesDefaultMaterial) {
  WarningCapture capture;
  const Scene s = load_scene(kData + "/no_mtl.obj");
  EXPECT_GE(capture.count_containing("does_not_exist.mtl"), 1u) << capture.all();
  EXPECT_GE(capture.count_containing("ghost"), 1u) << capture.all();  // usemtl of an unknown material
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.materials[size_t(s.meshes[0].material)].name, "default");
  expect_vec3_near(s.materials[size_t(s.meshes[0].material)].base_color, glm::vec3(0.8f));
  EXPECT_TRUE(s.default_environment);
}

TEST(LoadObj, MissingTextureWarnsAndFallsBack) {
  WarningCapture capture;
  const Scene s = load_scene(kData + "/missing_texture.obj");
  ASSERT_EQ(s.materials.size(), 1u);
  ASSERT_GE(s.materials[0].base_color_texture, 0);
  const Texture& t = s.textures[size_t(s.materials[0].base_color_texture)];
  EXPECT_EQ(t.width, 8);
  EXPECT_EQ(texture_texel_at(t, 0), glm::vec4(1, 0, 1, 1));
  EXPECT_EQ(capture.count_containing("not_here.png"), 1u) << capture.all();
  EXPECT_NE(t.name.find(kData + "/textures/not_here.png"), std::string::npos) << t.name;  // resolved against the MTL folder
}

TEST(LoadObj, GivenNormalsAndUvs) {
  const Scene s = load_scene(kData + "/normals_uvs.obj");
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& m = s.meshes[0];
  ASSERT_EQ(m.normals.size(), 3u);
  for (const glm::vec3& n : m.normals) expect_vec3_near(n, {0, 0, 1});
  ASSERT_EQ(m.uvs.size(), 3u);
  EXPECT_NEAR(m.uvs[0].x, 0.25f, 1e-6f);
  EXPECT_NEAR(m.uvs[0].y, 0.25f, 1e-6f);  // 1 - 0.75
  EXPECT_NEAR(m.uvs[1].y, 0.0f, 1e-6f);
  EXPECT_NEAR(m.uvs[2].y, 0.9f, 1e-6f);
}

TEST(LoadObj, BadIndexSkippedOrRefusedNeverCrashes) {
  WarningCapture capture;
  // tinyobjloader reports the out-of-range face as a warning; the face is skipped.
  const Scene s = load_scene(kData + "/bad_index.obj");
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 1u);
  EXPECT_GE(capture.count_containing("out of"), 1u) << capture.all();

  // A zero index is malformed: tinyobjloader refuses the file.
  const std::string zero = ::testing::TempDir() + "/fdof_obj_test_zero.obj";
  {
    std::ofstream f(zero);
    f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
  }
  EXPECT_THROW(load_scene(zero), InputError);

  // Garbage and negative indices reaching before the first vertex.
  const char* hostile[] = {"f -9 -8 -7\nv 0 0 0\n", "v 1 2\nf 1 1 1\n", "f\nv\nvt\nvn\nusemtl\nmtllib\n",
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/7/9 2/1/1 3//4\n", "v nan inf 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                           "v 0 0 0\nf 1 1 1 1 1 1 1 1 1 1\n"};
  int i = 0;
  for (const char* text : hostile) {
    const std::string path = ::testing::TempDir() + "/fdof_obj_test_hostile" + std::to_string(i++) + ".obj";
    {
      std::ofstream f(path);
      f << text;
    }
    try {
      const Scene h = load_scene(path);
      for (const Mesh& m : h.meshes) {
        for (const glm::uvec3& t : m.triangles) EXPECT_TRUE(t.x < m.positions.size() && t.y < m.positions.size() && t.z < m.positions.size());
        for (const glm::vec3& p : m.positions) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
      }
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    }
  }
}

TEST(LoadObj, TextInMemoryWithItsMtl) {
  const std::string obj = "mtllib any.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::string mtl = "newmtl red\nKd 1 0 0\n";
  Scene s = load_obj_text("mem.obj", obj, &mtl, "");
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.materials[size_t(s.meshes[0].material)].name, "red");
  expect_vec3_near(s.materials[size_t(s.meshes[0].material)].base_color, {1, 0, 0});
}

TEST(LoadObj, DevicesAndDirectoriesAreNeverRead) {
  // Regression: map_Kd /dev/zero was read without end, and map_Kd naming a directory threw
  // out of the ifstream (exit code 1). mtllib went through tinyobjloader's own reader, the same.
  WarningCapture capture;
  const std::string dir = ::testing::TempDir() + "/fdof_obj_test_devices";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir + "/d.mtl") << "newmtl a\nmap_Kd /dev/zero\nnewmtl b\nmap_Kd .\n";
    std::ofstream(dir + "/d.obj") << "mtllib d.mtl\nmtllib ../../../../../../../../../dev/zero\nmtllib .\n"
                                     "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 3 2 1\n";
  }
  const Scene s = load_scene(dir + "/d.obj");
  EXPECT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(capture.count_containing("map_Kd '/dev/zero': not a regular file"), 1u) << capture.all();
  EXPECT_EQ(capture.count_containing("map_Kd '" + dir + "/.': not a regular file"), 1u) << capture.all();
  for (const Texture& t : s.textures) EXPECT_EQ(t.width, 8);  // fallbacks
  // With no folder nothing is read at all.
  const Scene m = load_obj_text("mem.obj", "mtllib d.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", nullptr, "");
  EXPECT_GE(capture.count_containing("mtllib 'd.mtl': no folder to read it from"), 1u) << capture.all();
}

TEST(LoadObj, PolygonsOfManyCornersBecomeTriangles) {
  // 300 corners: more than the 256-entry corner array the loader once had on its stack.
  std::string obj;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979 * i / n;
    obj += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
  }
  obj += "f";
  for (int i = 1; i <= n; ++i) obj += " " + std::to_string(i);
  obj += "\n";
  Scene s = load_obj_text("poly.obj", obj, nullptr, "");
  finalize_scene(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), size_t(n - 2));
  EXPECT_EQ(s.meshes[0].positions.size(), size_t(n));
}

// --- the shared real scenes -----------------------------------------------------------------

// Brute-force triangle count: a polygon face of n corners is n - 2 triangles.
size_t count_obj_triangles(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != 'f' || (line[1] != ' ' && line[1] != '\t')) continue;
    std::istringstream ss(line.substr(2));
    std::string corner;
    size_t corners = 0;
    while (ss >> corner) ++corners;
    if (corners >= 3) n += corners - 2;
  }
  return n;
}

void expect_finite_and_unit(const Scene& s) {
  for (const Mesh& m : s.meshes) {
    ASSERT_EQ(m.normals.size(), m.positions.size());
    ASSERT_TRUE(m.uvs.empty() || m.uvs.size() == m.positions.size());
    for (const glm::vec3& p : m.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    for (const glm::vec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f);
    for (const glm::vec2& uv : m.uvs) ASSERT_TRUE(std::isfinite(uv.x) && std::isfinite(uv.y));
    for (const glm::uvec3& t : m.triangles) ASSERT_TRUE(t.x < m.positions.size() && t.y < m.positions.size() && t.z < m.positions.size());
  }
}

size_t triangle_count(const Scene& s) {
  size_t n = 0;
  for (const Mesh& m : s.meshes) n += m.triangles.size();
  return n;
}

TEST(RealScenes, EveryMcGuireCornellBoxLoads) {
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kScenes + "/cornell-mcguire")) {
    if (entry.path().extension() != ".obj") continue;
    ++files;
    const std::string path = entry.path().string();
    WarningCapture capture;
    const Scene s = load_scene(path);
    SCOPED_TRACE(path);
    expect_finite_and_unit(s);
    EXPECT_EQ(triangle_count(s), count_obj_triangles(path));
    EXPECT_EQ(capture.count_containing("dropped"), 0u) << capture.all();
    const std::string name = entry.path().filename().string();
    if (name == "water.obj") {
      // It names a water.mtl that is not there.
      EXPECT_GE(capture.count_containing("water.mtl"), 1u) << capture.all();
      EXPECT_TRUE(s.default_environment);
    } else {
      // Every box has a "light" material with Ke > 0.
      bool lit = false;
      for (const Mesh& m : s.meshes) lit |= material_is_emissive(s, s.materials[size_t(m.material)]);
      EXPECT_TRUE(lit);
      EXPECT_FALSE(s.default_environment);
    }
    if (name == "CornellBox-Original.obj") {
      const Mesh* light = mesh_with_material(s, "light");
      ASSERT_TRUE(light);
      expect_vec3_near(s.materials[size_t(light->material)].emissive_factor, {17, 12, 4});
      EXPECT_EQ(triangle_count(s), 36u);
    }
    if (name == "CornellBox-Mapping.obj") {
      EXPECT_EQ(capture.count_containing("fallback"), 0u) << capture.all();
      const Mesh* back = mesh_with_material(s, "backWall");
      ASSERT_TRUE(back);
      const int tex = s.materials[size_t(back->material)].base_color_texture;
      ASSERT_GE(tex, 0);
      EXPECT_GT(s.textures[size_t(tex)].width, 8);  // the real diffuse.png, not the fallback
      EXPECT_FALSE(back->uvs.empty());
    }
  }
  EXPECT_EQ(files, 11u);
}

TEST(RealScenes, StanfordBunny) {
  WarningCapture capture;
  const auto t0 = std::chrono::steady_clock::now();
  const Scene s = load_scene(kScenes + "/bunny/stanford-bunny.obj");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("stanford-bunny.obj loaded in %.3f s\n", seconds);
  EXPECT_LT(seconds, 2.0);  // loose: shared 2-core machine; typically well under 0.1 s
  EXPECT_TRUE(fdof::testing::captured_warnings().empty()) << capture.all();
  expect_finite_and_unit(s);
  EXPECT_EQ(triangle_count(s), 69451u);  // as the scenes README states
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_TRUE(s.default_environment);  // no lights, no emitters
  // Every vertex kept is used; the file's unused ones are dropped, never more than it has.
  EXPECT_LE(s.meshes[0].positions.size(), 35947u);
  const Bounds b = scene_bounds(s);
  EXPECT_NEAR(b.max.y - b.min.y, 0.154f, 0.005f);
}

}  // namespace
}  // namespace fdof
