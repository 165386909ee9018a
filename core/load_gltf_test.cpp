// glTF loading: small files written by the tests (JSON built with nlohmann::json, buffers
// embedded as base64 data: URIs or written beside as .bin), and the shared real scenes.
#include <gtest/gtest.h>

#include "tests/png16.h"
#include <stb/stb_image_write.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/loaders.h"
#include "tests/warning_capture.h"
#include "core/scene.h"

namespace fdof {
namespace {

using nlohmann::json;

using fdof::testing::WarningCapture;

constexpr int kByte = 5121, kShort = 5123, kUint = 5125, kFloat = 5126;
constexpr double kPi = 3.14159265358979323846;

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "/fdof_gltf_test_" + name; }

std::string base64(const std::vector<uint8_t>& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    const uint32_t v = (uint32_t(data[i]) << 16) | (uint32_t(data[i + 1]) << 8) | data[i + 2];
    for (int k = 3; k >= 0; --k) out += table[(v >> (6 * k)) & 63];
  }
  if (i + 1 == data.size()) {
    const uint32_t v = uint32_t(data[i]) << 16;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == data.size()) {
    const uint32_t v = (uint32_t(data[i]) << 16) | (uint32_t(data[i + 1]) << 8);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

// Builds a glTF document with one buffer.
struct Gltf {
  std::vector<uint8_t> bin;
  json doc = {{"asset", {{"version", "2.0"}}}};

  int push(const char* array, json value) {
    doc[array].push_back(std::move(value));
    return int(doc[array].size()) - 1;
  }

  int view(const void* data, size_t bytes, size_t stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t offset = bin.size();
    bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + bytes);
    json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}};
    if (stride) v["byteStride"] = stride;
    return push("bufferViews", v);
  }

  int accessor(int view_index, int component_type, size_t count, const char* type, size_t offset = 0, bool normalized = false) {
    json a = {{"bufferView", view_index}, {"componentType", component_type}, {"count", count}, {"type", type}};
    if (offset) a["byteOffset"] = offset;
    if (normalized) a["normalized"] = true;
    return push("accessors", a);
  }

  int vec3s(const std::vector<glm::vec3>& v) { return accessor(view(v.data(), v.size() * 12), kFloat, v.size(), "VEC3"); }
  int vec2s(const std::vector<glm::vec2>& v) { return accessor(view(v.data(), v.size() * 8), kFloat, v.size(), "VEC2"); }
  template <typename T>
  int indices(const std::vector<T>& idx) {
    const int type = sizeof(T) == 1 ? kByte : sizeof(T) == 2 ? kShort : kUint;
    return accessor(view(idx.data(), idx.size() * sizeof(T)), type, idx.size(), "SCALAR");
  }

  // A mesh with one primitive; returns the mesh index.
  int mesh(json attributes, int indices_accessor = -1, int mode = -1, int material = -1) {
    json prim = {{"attributes", attributes}};
    if (indices_accessor >= 0) prim["indices"] = indices_accessor;
    if (mode >= 0) prim["mode"] = mode;
    if (material >= 0) prim["material"] = material;
    return push("meshes", {{"primitives", json::array({prim})}});
  }

  int triangle_mesh(int material = -1) {
    const int pos = vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    return mesh({{"POSITION", pos}}, indices(std::vector<uint16_t>{0, 1, 2}), -1, material);
  }

  void finish_buffer(const std::string& bin_uri = "") {
    while (bin.size() % 4) bin.push_back(0);
    if (bin.empty()) return;
    json b = {{"byteLength", bin.size()}};
    if (bin_uri.empty()) {
      b["uri"] = "data:application/octet-stream;base64," + base64(bin);
    } else {
      b["uri"] = bin_uri;
    }
    doc["buffers"] = json::array({b});
  }

  // Writes name.gltf (buffer embedded, or beside it as name.bin) and returns the path.
  std::string write(const std::string& name, bool external_bin = false) {
    const std::string bin_name = "fdof_gltf_test_" + name + ".bin";
    while (bin.size() % 4) bin.push_back(0);
    if (external_bin) {
      write_file(::testing::TempDir() + "/" + bin_name, std::string(bin.begin(), bin.end()));
      finish_buffer(bin_name);
    } else {
      finish_buffer();
    }
    const std::string path = temp_path(name + ".gltf");
    write_file(path, doc.dump(1));
    return path;
  }

  std::string glb_bytes() {
    while (bin.size() % 4) bin.push_back(0);
    if (!bin.empty()) doc["buffers"] = json::array({{{"byteLength", bin.size()}}});
    std::string js = doc.dump();
    while (js.size() % 4) js += ' ';
    auto u32 = [](std::string& s, uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); };
    std::string out = "glTF";
    u32(out, 2);
    u32(out, uint32_t(12 + 8 + js.size() + (bin.empty() ? 0 : 8 + bin.size())));
    u32(out, uint32_t(js.size()));
    u32(out, 0x4E4F534A);
    out += js;
    if (!bin.empty()) {
      u32(out, uint32_t(bin.size()));
      u32(out, 0x004E4942);
      out.append(reinterpret_cast<const char*>(bin.data()), bin.size());
    }
    return out;
  }

  void scene_with(std::vector<int> roots) {
    doc["scenes"] = json::array({{{"nodes", roots}}});
    doc["scene"] = 0;
  }
};

void expect_vec3_near(glm::vec3 a, glm::vec3 b, float tol = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tol) << "got (" << a.x << "," << a.y << "," << a.z << ") want (" << b.x << "," << b.y << "," << b.z << ")";
  EXPECT_NEAR(a.y, b.y, tol) << "got (" << a.x << "," << a.y << "," << a.z << ") want (" << b.x << "," << b.y << "," << b.z << ")";
  EXPECT_NEAR(a.z, b.z, tol) << "got (" << a.x << "," << a.y << "," << a.z << ") want (" << b.x << "," << b.y << "," << b.z << ")";
}

glm::vec3 geometric_normal(const Mesh& m, size_t t) {
  const glm::uvec3 tri = m.triangles[t];
  return glm::normalize(glm::cross(m.positions[tri.y] - m.positions[tri.x], m.positions[tri.z] - m.positions[tri.x]));
}

std::string error_of(const std::string& path) {
  try {
    load_scene(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------

TEST(LoadGltf, NodeHierarchyTrsAndMatrix) {
  Gltf g;
  const int mesh = g.triangle_mesh();
  const double s45 = std::sqrt(0.5);
  // Child: column-major matrix translating by (1, 0, 0).
  const int child = g.push("nodes", {{"mesh", mesh}, {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1}}});
  // Parent: T(1,2,3) * Rz(90 degrees) * S(2).
  const int parent = g.push("nodes", {{"mesh", mesh},
                                      {"translation", {1, 2, 3}},
                                      {"rotation", {0, 0, s45, s45}},
                                      {"scale", {2, 2, 2}},
                                      {"children", {child}}});
  g.scene_with({parent});
  const Scene s = load_scene(g.write("hierarchy"));
  ASSERT_EQ(s.meshes.size(), 2u);
  // Rz(90) maps (x, y, z) to (-y, x, z). Parent: p -> (1,2,3) + Rz(2p).
  const Mesh& p = s.meshes[0];
  expect_vec3_near(p.positions[0], {1, 2, 3});
  expect_vec3_near(p.positions[1], {1, 4, 3});
  expect_vec3_near(p.positions[2], {-1, 2, 3});
  // Child: p -> parent(p + (1,0,0)).
  const Mesh& c = s.meshes[1];
  expect_vec3_near(c.positions[0], {1, 4, 3});
  expect_vec3_near(c.positions[1], {1, 6, 3});
  expect_vec3_near(c.positions[2], {-1, 4, 3});
}

TEST(LoadGltf, NormalsUseInverseTransposeAndMirroringFlipsWinding) {
  Gltf g;
  // Triangle in the plane x + y + z = 1 with its true normal; scaled by (2,1,1) its normal
  // becomes normalize(0.5, 1, 1) = (1, 2, 2) / 3.
  const float r3 = 1.0f / std::sqrt(3.0f);
  const int pos = g.vec3s({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  const int nrm = g.vec3s({{r3, r3, r3}, {r3, r3, r3}, {r3, r3, r3}});
  const int mesh = g.mesh({{"POSITION", pos}, {"NORMAL", nrm}});
  const int a = g.push("nodes", {{"mesh", mesh}, {"scale", {2, 1, 1}}});
  const int b = g.push("nodes", {{"mesh", mesh}, {"scale", {-1, 1, 1}}});  // mirror: det < 0
  g.scene_with({a, b});
  const Scene s = load_scene(g.write("normals"));
  ASSERT_EQ(s.meshes.size(), 2u);
  for (const glm::vec3& n : s.meshes[0].normals) expect_vec3_near(n, glm::vec3(1, 2, 2) / 3.0f);
  expect_vec3_near(geometric_normal(s.meshes[0], 0), glm::vec3(1, 2, 2) / 3.0f);
  // Mirrored: the shading normal is (-1, 1, 1)/sqrt3 and the winding is flipped so that the
  // geometric normal still agrees with it.
  for (const glm::vec3& n : s.meshes[1].normals) expect_vec3_near(n, glm::vec3(-r3, r3, r3));
  expect_vec3_near(geometric_normal(s.meshes[1], 0), glm::vec3(-r3, r3, r3));
}

TEST(LoadGltf, NormalsGeneratedWhenAbsent) {
  Gltf g;
  const int mesh = g.triangle_mesh();
  g.scene_with({g.push("nodes", {{"mesh", mesh}, {"rotation", {std::sqrt(0.5), 0, 0, std::sqrt(0.5)}}})});
  const Scene s = load_scene(g.write("gen_normals"));
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.meshes[0].normals.size(), 3u);
  // +Z rotated 90 degrees about X is -Y.
  for (const glm::vec3& n : s.meshes[0].normals) expect_vec3_near(n, {0, -1, 0});
}

TEST(LoadGltf, IndexTypesU8U16U32AndNonIndexed) {
  Gltf g;
  const int pos = g.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  std::vector<int> nodes;
  nodes.push_back(g.push("nodes", {{"mesh", g.mesh({{"POSITION", pos}}, g.indices(std::vector<uint8_t>{0, 1, 2, 0, 2, 3}))}}));
  nodes.push_back(g.push("nodes", {{"mesh", g.mesh({{"POSITION", pos}}, g.indices(std::vector<uint16_t>{0, 1, 2, 0, 2, 3}))}}));
  nodes.push_back(g.push("nodes", {{"mesh", g.mesh({{"POSITION", pos}}, g.indices(std::vector<uint32_t>{0, 1, 2, 0, 2, 3}))}}));
  const int six = g.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}});
  nodes.push_back(g.push("nodes", {{"mesh", g.mesh({{"POSITION", six}})}}));
  g.scene_with(nodes);
  const Scene s = load_scene(g.write("index_types"));
  ASSERT_EQ(s.meshes.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(s.meshes[i].triangles.size(), 2u) << i;
    EXPECT_EQ(s.meshes[i].triangles[0], glm::uvec3(0, 1, 2));
    EXPECT_EQ(s.meshes[i].triangles[1], glm::uvec3(0, 2, 3));
  }
  ASSERT_EQ(s.meshes[3].triangles.size(), 2u);
  EXPECT_EQ(s.meshes[3].triangles[1], glm::uvec3(3, 4, 5));
}

TEST(LoadGltf, StripsAndFans) {
  WarningCapture capture;
  Gltf g;
  const int pos = g.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}});
  const int strip = g.mesh({{"POSITION", pos}}, -1, 5);
  const int fan_pos = g.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {-1, 1, 0}});
  const int fan = g.mesh({{"POSITION", fan_pos}}, g.indices(std::vector<uint16_t>{0, 1, 2, 3, 4}), 6);
  const int points = g.mesh({{"POSITION", pos}}, -1, 0);
  g.scene_with({g.push("nodes", {{"mesh", strip}}), g.push("nodes", {{"mesh", fan}}), g.push("nodes", {{"mesh", points}})});
  const Scene s = load_scene(g.write("strips_fans"));
  ASSERT_EQ(s.meshes.size(), 2u);  // the POINTS primitive is skipped
  // glTF spec: strip triangle i = (i, i + 1 + i%2, i + 2 - i%2); fan triangle i = (i+1, i+2, 0).
  const std::vector<glm::uvec3> strip_want = {{0, 1, 2}, {1, 3, 2}, {2, 3, 4}};
  const std::vector<glm::uvec3> fan_want = {{1, 2, 0}, {2, 3, 0}, {3, 4, 0}};
  EXPECT_EQ(s.meshes[0].triangles, strip_want);
  EXPECT_EQ(s.meshes[1].triangles, fan_want);
  // Every strip triangle faces +Z: the winding is consistent.
  for (size_t t = 0; t < 3; ++t) expect_vec3_near(geometric_normal(s.meshes[0], t), {0, 0, 1});
  for (size_t t = 0; t < 3; ++t) expect_vec3_near(geometric_normal(s.meshes[1], t), {0, 0, 1});
  EXPECT_EQ(capture.count_containing("mode 0"), 1u) << capture.all();
}

TEST(LoadGltf, InterleavedStrideAndNormalizedTexcoords) {
  Gltf g;
  // Interleaved position + normal, stride 24.
  const float inter[] = {0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1};
  const int v = g.view(inter, sizeof inter, 24);
  const int pos = g.accessor(v, kFloat, 3, "VEC3", 0);
  const int nrm = g.accessor(v, kFloat, 3, "VEC3", 12);
  const uint16_t uv16[] = {0, 65535, 32768, 0, 65535, 65535};
  const int uv = g.accessor(g.view(uv16, sizeof uv16), kShort, 3, "VEC2", 0, true);
  const int mesh = g.mesh({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}});
  const uint8_t uv8[] = {0, 255, 51, 102, 255, 0};
  const int uvb = g.accessor(g.view(uv8, sizeof uv8), kByte, 3, "VEC2", 0, true);
  const int mesh8 = g.mesh({{"POSITION", pos}, {"TEXCOORD_0", uvb}});
  g.scene_with({g.push("nodes", {{"mesh", mesh}}), g.push("nodes", {{"mesh", mesh8}})});
  const Scene s = load_scene(g.write("interleaved"));
  ASSERT_EQ(s.meshes.size(), 2u);
  expect_vec3_near(s.meshes[0].positions[1], {1, 0, 0});
  expect_vec3_near(s.meshes[0].positions[2], {0, 1, 0});
  expect_vec3_near(s.meshes[0].normals[2], {0, 0, 1});
  ASSERT_EQ(s.meshes[0].uvs.size(), 3u);
  EXPECT_NEAR(s.meshes[0].uvs[0].y, 1.0f, 1e-6f);
  EXPECT_NEAR(s.meshes[0].uvs[1].x, 32768 / 65535.0f, 1e-6f);
  ASSERT_EQ(s.meshes[1].uvs.size(), 3u);
  EXPECT_NEAR(s.meshes[1].uvs[1].x, 0.2f, 1e-6f);
  EXPECT_NEAR(s.meshes[1].uvs[1].y, 0.4f, 1e-6f);
}

TEST(LoadGltf, ExternalBinAndGlb) {
  Gltf g;
  const int mesh = g.triangle_mesh();
  g.scene_with({g.push("nodes", {{"mesh", mesh}, {"translation", {0, 0, -2}}})});
  Gltf copy = g;
  const Scene s = load_scene(g.write("external", true));
  ASSERT_EQ(s.meshes.size(), 1u);
  expect_vec3_near(s.meshes[0].positions[1], {1, 0, -2});

  const std::string glb = temp_path("binary.glb");
  write_file(glb, copy.glb_bytes());
  const Scene b = load_scene(glb);
  ASSERT_EQ(b.meshes.size(), 1u);
  expect_vec3_near(b.meshes[0].positions[1], {1, 0, -2});
}

TEST(LoadGltf, NoScenesMeansAllRootNodes) {
  Gltf g;
  const int mesh = g.triangle_mesh();
  const int child = g.push("nodes", {{"mesh", mesh}, {"translation", {0, 0, 1}}});
  g.push("nodes", {{"mesh", mesh}, {"children", {child}}});
  g.push("nodes", {{"mesh", mesh}, {"translation", {5, 0, 0}}});
  const Scene s = load_scene(g.write("no_scenes"));
  ASSERT_EQ(s.meshes.size(), 3u);  // two roots and the child, each once
}

TEST(LoadGltf, CameraWithExtras) {
  WarningCapture capture;
  Gltf g;
  g.push("cameras", {{"type", "perspective"},
                     {"name", "lens"},
                     {"perspective", {{"yfov", 0.5}, {"aspectRatio", 1.5}, {"znear", 0.1}, {"zfar", 100}}},
                     {"extras", {{"fdof", {{"focus_distance", 4.25}, {"fstop", 2.8}}}}}});
  g.push("cameras", {{"type", "orthographic"}, {"orthographic", {{"xmag", 1}, {"ymag", 1}, {"znear", 0.1}, {"zfar", 10}}}});
  // Rotation 90 degrees about Y, scale 3 (removed), translation (1, 2, 3).
  const double s45 = std::sqrt(0.5);
  const int cam = g.push("nodes", {{"camera", 0}, {"translation", {1, 2, 3}}, {"rotation", {0, s45, 0, s45}}, {"scale", {3, 3, 3}}});
  const int ortho = g.push("nodes", {{"camera", 1}});
  const int mesh = g.push("nodes", {{"mesh", g.triangle_mesh()}});
  g.scene_with({cam, ortho, mesh});
  const Scene s = load_scene(g.write("camera"));
  ASSERT_EQ(s.cameras.size(), 1u);
  const SceneCamera& c = s.cameras[0];
  EXPECT_EQ(c.name, "lens");
  EXPECT_NEAR(c.yfov, 0.5f, 1e-6f);
  EXPECT_NEAR(c.aspect_ratio, 1.5f, 1e-6f);
  EXPECT_NEAR(c.znear, 0.1f, 1e-6f);
  EXPECT_NEAR(c.zfar, 100.0f, 1e-4f);
  EXPECT_NEAR(c.focus_distance, 4.25f, 1e-6f);
  EXPECT_NEAR(c.fstop, 2.8f, 1e-6f);
  // Ry(90) maps x -> -z, z -> x. Looking down local -Z: world view direction is -X.
  expect_vec3_near(glm::vec3(c.camera_to_world[0]), {0, 0, -1});
  expect_vec3_near(glm::vec3(c.camera_to_world[1]), {0, 1, 0});
  expect_vec3_near(glm::vec3(c.camera_to_world[2]), {1, 0, 0});
  expect_vec3_near(glm::vec3(c.camera_to_world[3]), {1, 2, 3});
  EXPECT_EQ(c.camera_to_world[3][3], 1.0f);
  EXPECT_EQ(capture.count_containing("orthographic"), 1u) << capture.all();
}

TEST(LoadGltf, PunctualLights) {
  Gltf g;
  g.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  g.doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"type", "point"}, {"name", "bulb"}, {"color", {1, 0.5, 0.25}}, {"intensity", 40}, {"range", 12}},
      {{"type", "spot"}, {"intensity", 7}, {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.6}}}},
      {{"type", "directional"}, {"intensity", 3}},
  };
  const double s45 = std::sqrt(0.5);
  const int point = g.push("nodes", {{"translation", {1, 2, 3}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  // Spot rotated 90 degrees about X: local -Z becomes +Y.
  const int spot = g.push("nodes", {{"translation", {0, -1, 0}},
                                    {"rotation", {s45, 0, 0, s45}},
                                    {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}});
  // Directional as the child of a node rotated 90 degrees about Y: -Z becomes -X.
  const int sun = g.push("nodes", {{"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
  const int sun_parent = g.push("nodes", {{"rotation", {0, s45, 0, s45}}, {"translation", {0, 10, 0}}, {"children", {sun}}});
  g.scene_with({point, spot, sun_parent, g.push("nodes", {{"mesh", g.triangle_mesh()}})});
  const Scene s = load_scene(g.write("lights"));
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_FALSE(s.default_environment);  // lights present

  const PunctualLight& p = s.lights[0];
  EXPECT_EQ(p.type, LightType::point);
  EXPECT_EQ(p.name, "bulb");
  expect_vec3_near(p.position, {1, 2, 3});
  expect_vec3_near(p.color, {1, 0.5f, 0.25f});
  EXPECT_EQ(p.intensity, 40.0f);
  EXPECT_EQ(p.range, 12.0f);

  const PunctualLight& sp = s.lights[1];
  EXPECT_EQ(sp.type, LightType::spot);
  expect_vec3_near(sp.position, {0, -1, 0});
  expect_vec3_near(sp.direction, {0, 1, 0});
  EXPECT_NEAR(sp.inner_cone_angle, 0.2f, 1e-6f);
  EXPECT_NEAR(sp.outer_cone_angle, 0.6f, 1e-6f);
  EXPECT_EQ(sp.range, 0.0f);

  const PunctualLight& d = s.lights[2];
  EXPECT_EQ(d.type, LightType::directional);
  expect_vec3_near(d.direction, {-1, 0, 0});
  expect_vec3_near(d.position, {0, 10, 0});
  EXPECT_EQ(d.intensity, 3.0f);
}

TEST(LoadGltf, MaterialsAndEmissiveStrength) {
  Gltf g;
  g.push("materials", {{"name", "glow"},
                       {"emissiveFactor", {1, 0.5, 0}},
                       {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 5}}}}},
                       {"doubleSided", true},
                       {"pbrMetallicRoughness", {{"baseColorFactor", {0.1, 0.2, 0.3, 1}}, {"metallicFactor", 0.25}, {"roughnessFactor", 0.75}}}});
  g.push("materials", json::object());  // all defaults
  const int a = g.push("nodes", {{"mesh", g.triangle_mesh(0)}});
  const int b = g.push("nodes", {{"mesh", g.triangle_mesh(1)}});
  const int c = g.push("nodes", {{"mesh", g.triangle_mesh()}});  // no material: the default
  g.scene_with({a, b, c});
  const Scene s = load_scene(g.write("materials"));
  ASSERT_EQ(s.materials.size(), 3u);
  const Material& glow = s.materials[0];
  EXPECT_EQ(glow.name, "glow");
  EXPECT_EQ(glow.model, MaterialModel::metallic_roughness);
  expect_vec3_near(glow.emissive_factor, {1, 0.5f, 0});
  EXPECT_EQ(glow.emissive_strength, 5.0f);
  expect_vec3_near(glow.base_color, {0.1f, 0.2f, 0.3f});
  EXPECT_EQ(glow.metallic, 0.25f);
  EXPECT_EQ(glow.roughness, 0.75f);
  EXPECT_TRUE(glow.double_sided);
  EXPECT_TRUE(material_is_emissive(s, glow));
  // glTF defaults: base colour 1, metallic 1, roughness 1, not double sided.
  const Material& plain = s.materials[1];
  expect_vec3_near(plain.base_color, {1, 1, 1});
  EXPECT_EQ(plain.metallic, 1.0f);
  EXPECT_EQ(plain.roughness, 1.0f);
  EXPECT_FALSE(plain.double_sided);
  EXPECT_FALSE(material_is_emissive(s, plain));
  EXPECT_EQ(s.materials[2].name, "default");
  ASSERT_EQ(s.meshes.size(), 3u);
  EXPECT_EQ(s.meshes[2].material, 2);
  EXPECT_FALSE(s.default_environment);  // the glow material emits
}

// Writes a 2 x 1 RGB PNG: pixel 0 = (128, 64, 255), pixel 1 = (0, 200, 10).
std::string write_png(const std::string& name) {
  const std::string path = temp_path(name);
  const uint8_t px[] = {128, 64, 255, 0, 200, 10};
  EXPECT_NE(stbi_write_png(path.c_str(), 2, 1, 3, px, 6), 0);
  return path;
}

TEST(LoadGltf, SameImageSrgbAndLinearAreTwoTextures) {
  WarningCapture capture;
  write_png("pixels.png");
  Gltf g;
  g.push("images", {{"uri", "fdof_gltf_test_pixels.png"}});
  g.push("samplers", {{"wrapS", 33071}, {"wrapT", 33648}, {"magFilter", 9728}, {"minFilter", 9984}});
  g.push("textures", {{"source", 0}, {"sampler", 0}});
  g.push("textures", {{"source", 0}});  // same image, default sampler
  g.push("materials", {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicRoughnessTexture", {{"index", 0}}}}},
                       {"emissiveTexture", {{"index", 0}}},
                       {"normalTexture", {{"index", 1}, {"scale", 0.5}}}});
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh(0)}})});
  const Scene s = load_scene(g.write("srgb_linear"));
  EXPECT_TRUE(fdof::testing::captured_warnings().empty()) << capture.all();
  const Material& m = s.materials[0];
  ASSERT_GE(m.base_color_texture, 0);
  ASSERT_GE(m.metallic_roughness_texture, 0);
  EXPECT_NE(m.base_color_texture, m.metallic_roughness_texture);
  EXPECT_EQ(m.emissive_texture, m.base_color_texture);  // same image, colour space and sampler: shared
  EXPECT_NE(m.normal_texture, m.metallic_roughness_texture);  // other sampler
  EXPECT_EQ(m.normal_scale, 0.5f);
  EXPECT_EQ(s.textures.size(), 3u);

  const Texture& srgb = s.textures[size_t(m.base_color_texture)];
  const Texture& lin = s.textures[size_t(m.metallic_roughness_texture)];
  ASSERT_EQ(srgb.width, 2);
  ASSERT_EQ(srgb.height, 1);
  EXPECT_NEAR(texture_texel_at(srgb, 0).x, srgb_to_linear(128 / 255.0f), 1e-6f);
  EXPECT_NEAR(texture_texel_at(srgb, 0).y, srgb_to_linear(64 / 255.0f), 1e-6f);
  EXPECT_NEAR(texture_texel_at(srgb, 1).y, srgb_to_linear(200 / 255.0f), 1e-6f);
  EXPECT_EQ(texture_texel_at(srgb, 0).w, 1.0f);
  EXPECT_NEAR(texture_texel_at(lin, 0).x, 128 / 255.0f, 1e-6f);
  EXPECT_NEAR(texture_texel_at(lin, 1).z, 10 / 255.0f, 1e-6f);
  EXPECT_EQ(srgb.wrap_s, TextureWrap::clamp_to_edge);
  EXPECT_EQ(srgb.wrap_t, TextureWrap::mirrored_repeat);
  EXPECT_EQ(srgb.mag_filter, TextureFilter::nearest);
  EXPECT_EQ(srgb.min_filter, TextureFilter::nearest);
  const Texture& normal = s.textures[size_t(m.normal_texture)];
  EXPECT_EQ(normal.wrap_s, TextureWrap::repeat);
  EXPECT_EQ(normal.mag_filter, TextureFilter::linear);
}


TEST(LoadGltf, SixteenBitGreyImage) {
  write_file(temp_path("grey16.png"), fdof::test::encode_png16(2, 1, 1, {0xFFFF, 0x8000}));
  Gltf g;
  g.push("images", {{"uri", "fdof_gltf_test_grey16.png"}});
  g.push("textures", {{"source", 0}});
  g.push("materials", {{"pbrMetallicRoughness", {{"metallicRoughnessTexture", {{"index", 0}}}}}});
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh(0)}})});
  const Scene s = load_scene(g.write("grey16"));
  const Texture& t = s.textures.at(size_t(s.materials[0].metallic_roughness_texture));
  ASSERT_EQ(texture_texel_count(t), 2u);
  EXPECT_NEAR(texture_texel_at(t, 0).x, 1.0f, 1e-6f);
  EXPECT_NEAR(texture_texel_at(t, 1).x, 32768 / 65535.0f, 1e-6f);
  EXPECT_EQ(texture_texel_at(t, 1).x, texture_texel_at(t, 1).z);  // grey replicated
}

TEST(LoadGltf, MissingTextureWarnsAndFallsBack) {
  WarningCapture capture;
  Gltf g;
  g.push("images", {{"uri", "no_such_image.png"}});
  g.push("textures", {{"source", 0}});
  g.push("materials", {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}});
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh(0)}})});
  const std::string path = g.write("missing_texture");
  const Scene s = load_scene(path);
  ASSERT_GE(s.materials[0].base_color_texture, 0);
  const Texture& t = s.textures[size_t(s.materials[0].base_color_texture)];
  EXPECT_EQ(t.width, 8);
  EXPECT_EQ(texture_texel_at(t, 0), glm::vec4(1, 0, 1, 1));
  // One of our warnings names both the glTF file and the image.
  bool named = false;
  for (const std::string& w : fdof::testing::captured_warnings()) named |= w.find(path) != std::string::npos && w.find("no_such_image.png") != std::string::npos && w.find("fallback") != std::string::npos;
  EXPECT_TRUE(named) << capture.all();
}

TEST(LoadGltf, CorruptImageWarnsAndFallsBack) {
  WarningCapture capture;
  write_file(temp_path("corrupt.png"), "\x89PNG\r\n\x1a\nthis is not a png");
  Gltf g;
  g.push("images", {{"uri", "fdof_gltf_test_corrupt.png"}});
  g.push("textures", {{"source", 0}});
  g.push("materials", {{"emissiveFactor", {1, 1, 1}}, {"emissiveTexture", {{"index", 0}}}});
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh(0)}})});
  const Scene s = load_scene(g.write("corrupt_texture"));
  const Texture& t = s.textures.at(size_t(s.materials[0].emissive_texture));
  EXPECT_EQ(t.width, 8);
  EXPECT_EQ(capture.count_containing("fdof_gltf_test_corrupt.png"), 1u) << capture.all();
}

TEST(LoadGltf, ImagesInBufferViews) {
  WarningCapture capture;
  const std::string png_path = write_png("embedded.png");
  std::ifstream in(png_path, std::ios::binary);
  const std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Gltf g;
  const int good = g.view(png.data(), png.size());
  const int bad = g.view(png.data(), 8);
  g.doc["bufferViews"][size_t(bad)]["byteLength"] = 1 << 20;  // far past the end of the buffer
  g.push("images", {{"bufferView", good}, {"mimeType", "image/png"}});
  g.push("images", {{"bufferView", bad}, {"mimeType", "image/png"}});
  g.push("textures", {{"source", 0}});
  g.push("textures", {{"source", 1}});
  g.push("materials", {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicRoughnessTexture", {{"index", 1}}}}}});
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh(0)}})});
  const Scene s = load_scene(g.write("buffer_view_images"));
  const Texture& a = s.textures.at(size_t(s.materials[0].base_color_texture));
  const Texture& b = s.textures.at(size_t(s.materials[0].metallic_roughness_texture));
  ASSERT_EQ(a.width, 2);
  EXPECT_NEAR(texture_texel_at(a, 1).y, srgb_to_linear(200 / 255.0f), 1e-6f);
  EXPECT_EQ(b.width, 8);  // fallback
  EXPECT_GE(capture.count_containing("images[1]"), 1u) << capture.all();
}

TEST(LoadGltf, EmptyImageFileWarnsAndFallsBack) {
  WarningCapture capture;
  write_file(temp_path("empty.png"), "");
  Gltf g;
  g.push("images", {{"uri", "fdof_gltf_test_empty.png"}});
  g.push("textures", {{"source", 0}});
  g.push("materials", {{"normalTexture", {{"index", 0}}}});
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh(0)}})});
  const Scene s = load_scene(g.write("empty_texture"));
  const Texture& t = s.textures.at(size_t(s.materials[0].normal_texture));
  EXPECT_EQ(t.width, 8);
  EXPECT_GE(capture.count_containing("fallback"), 1u) << capture.all();
}

TEST(LoadGltf, BillionElementAccessorIsRefused) {
  Gltf g;
  const int mesh = g.triangle_mesh();
  g.doc["accessors"][0]["count"] = 1000000000;  // POSITION claims a billion vec3s in 36 bytes
  g.scene_with({g.push("nodes", {{"mesh", mesh}})});
  const std::string path = g.write("billion");
  const std::string err = error_of(path);
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("accessors[0]"), std::string::npos) << err;
}

TEST(LoadGltf, AccessorPastItsBufferViewIsRefused) {
  Gltf g;
  const int mesh = g.triangle_mesh();
  g.doc["accessors"][0]["byteOffset"] = 4;  // 3 vec3s from offset 4 need 40 of 36 bytes
  g.scene_with({g.push("nodes", {{"mesh", mesh}})});
  EXPECT_NE(error_of(g.write("past_view")).find("accessors[0]"), std::string::npos);

  Gltf h;
  const int mesh2 = h.triangle_mesh();
  h.doc["bufferViews"][0]["byteLength"] = 4000;  // view larger than the buffer
  h.scene_with({h.push("nodes", {{"mesh", mesh2}})});
  EXPECT_NE(error_of(h.write("view_past_buffer")).find("bufferViews[0]"), std::string::npos);

  Gltf k;
  const int mesh3 = k.triangle_mesh();
  k.doc["accessors"][0]["componentType"] = 5130;  // DOUBLE is not a glTF type
  k.scene_with({k.push("nodes", {{"mesh", mesh3}})});
  EXPECT_NE(error_of(k.write("bad_component")).find("accessors[0]"), std::string::npos);

  Gltf sp;
  const int mesh4 = sp.triangle_mesh();
  sp.doc["accessors"][0]["sparse"] = {{"count", 1},
                                      {"indices", {{"bufferView", 1}, {"componentType", kShort}}},
                                      {"values", {{"bufferView", 0}}}};
  sp.scene_with({sp.push("nodes", {{"mesh", mesh4}})});
  EXPECT_NE(error_of(sp.write("sparse")).find("sparse"), std::string::npos);
}

TEST(LoadGltf, IndexPastVertexCountIsDropped) {
  WarningCapture capture;
  Gltf g;
  const int pos = g.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  const int mesh = g.mesh({{"POSITION", pos}}, g.indices(std::vector<uint32_t>{0, 1, 2, 0, 1, 7, 4000000000u, 1, 2}));
  g.scene_with({g.push("nodes", {{"mesh", mesh}})});
  const Scene s = load_scene(g.write("index_past_end"));
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.meshes[0].triangles.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(capture.count_containing("2 with vertex indices out of range"), 1u) << capture.all();
}

TEST(LoadGltf, NanPositionsDropTrianglesWithWarning) {
  WarningCapture capture;
  Gltf g;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int pos = g.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {nan, 0, 0}});
  const int mesh = g.mesh({{"POSITION", pos}}, g.indices(std::vector<uint16_t>{0, 1, 2, 0, 3, 2, 3, 1, 2}));
  g.scene_with({g.push("nodes", {{"mesh", mesh}})});
  const Scene s = load_scene(g.write("nan_positions"));
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 1u);
  EXPECT_EQ(s.meshes[0].positions.size(), 3u);
  EXPECT_EQ(capture.count_containing("2 with non-finite positions"), 1u) << capture.all();
  const Bounds b = scene_bounds(s);
  EXPECT_EQ(b.min, glm::vec3(0, 0, 0));
  EXPECT_EQ(b.max, glm::vec3(1, 1, 0));
}

TEST(LoadGltf, TruncatedFilesAreInputErrors) {
  Gltf g;
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh()}})});
  Gltf copy = g;
  const std::string full = temp_path("full.gltf");
  g.write("full");
  std::ifstream in(full, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = temp_path("truncated.gltf");
  write_file(cut, text.substr(0, text.size() / 2));
  EXPECT_NE(error_of(cut).find(cut), std::string::npos);

  const std::string glb = copy.glb_bytes();
  for (size_t keep : {size_t(0), size_t(7), size_t(12), size_t(20), glb.size() / 2, glb.size() - 4}) {
    const std::string path = temp_path("truncated_" + std::to_string(keep) + ".glb");
    write_file(path, glb.substr(0, keep));
    EXPECT_NE(error_of(path).find(path), std::string::npos) << "kept " << keep << " of " << glb.size();
  }
  const std::string junk = temp_path("junk.glb");
  write_file(junk, std::string(200, 'x'));
  EXPECT_FALSE(error_of(junk).empty());
}

TEST(LoadGltf, HostileHierarchyDoesNotHang) {
  WarningCapture capture;
  Gltf g;
  const int mesh = g.triangle_mesh();
  g.push("nodes", {{"mesh", mesh}, {"children", {1}}});
  g.push("nodes", {{"children", {0, 99}}});  // cycle and a missing child
  g.scene_with({0});
  const Scene s = load_scene(g.write("cycle"));
  EXPECT_EQ(s.meshes.size(), 1u);
  EXPECT_GE(fdof::testing::captured_warnings().size(), 2u);
}

// --- hostile input (tests/bad_input_test.cpp runs more of it through the command line) -----

std::string bytes_error(const std::string& text, bool binary, const std::string& folder = "") {
  try {
    load_gltf_bytes("mem.gltf", reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), binary, folder);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LoadGltf, BytesInMemoryLoadLikeTheFile) {
  Gltf g;
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh()}})});
  Gltf copy = g;
  const std::string path = g.write("in_memory");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Scene a = load_gltf_bytes("a.gltf", reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), false, "");
  const std::string glb = copy.glb_bytes();
  Scene b = load_gltf_bytes("b.glb", reinterpret_cast<const std::uint8_t*>(glb.data()), glb.size(), true, "");
  for (Scene* s : {&a, &b}) {
    finalize_scene(*s);
    ASSERT_EQ(s->meshes.size(), 1u);
    EXPECT_EQ(s->meshes[0].triangles.size(), 1u);
    EXPECT_EQ(s->meshes[0].positions[1], glm::vec3(1, 0, 0));
  }
}

TEST(LoadGltf, DeepJsonIsRefusedBeforeTinygltfRecursesIntoIt) {
  // Regression (fuzz_gltf and bad_input_test): 200000 nested arrays in extras overflowed the stack.
  const std::string deep = "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(200000, '[') + std::string(200000, ']') + "}";
  EXPECT_NE(bytes_error(deep, false).find("nested deeper than 256 levels"), std::string::npos);
  // Brackets inside strings do not count, escaped quotes do not end them.
  const std::string quoted = "{\"asset\":{\"version\":\"2.0\"},\"extras\":{\"a\":\"\\\"" + std::string(1000, '[') + "\"}}";
  EXPECT_EQ(bytes_error(quoted, false), "");
  const std::string ok = "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(200, '[') + std::string(200, ']') + "}";
  EXPECT_EQ(bytes_error(ok, false), "");
}

TEST(LoadGltf, WrongJsonTypesNameTheirPath) {
  Gltf g;
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh()}})});
  g.doc["nodes"][0]["mesh"] = "0";  // tinygltf alone loads this as a node without a mesh
  const std::string err = error_of(g.write("mesh_string"));
  EXPECT_NE(err.find("nodes[0].mesh: must be an integer, not a string"), std::string::npos) << err;
  EXPECT_NE(bytes_error("[1]", false).find("the JSON document is an array"), std::string::npos);
  EXPECT_NE(bytes_error("{\"asset\":{\"version\":\"2.0\"},\"accessors\":[{\"count\":1.5}]}", false)
                .find("accessors[0].count: must be an integer, not a number 1.5"),
            std::string::npos);
  EXPECT_NE(bytes_error("{\"asset\":", false).find("malformed JSON"), std::string::npos);
}

TEST(LoadGltf, GlbContainerErrorsNameThePart) {
  Gltf g;
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh()}})});
  const std::string glb = g.glb_bytes();
  EXPECT_NE(bytes_error(glb.substr(0, 19), true).find("GLB header: file of 19 bytes"), std::string::npos);
  EXPECT_NE(bytes_error("GLTF" + glb.substr(4), true).find("wrong magic"), std::string::npos);
  std::string long_json = glb;
  const uint32_t huge = 0xfffffff0u;
  std::memcpy(&long_json[12], &huge, 4);
  EXPECT_NE(bytes_error(long_json, true).find("GLB JSON chunk: length 4294967280 runs past the end"), std::string::npos);
  uint32_t json_length;
  std::memcpy(&json_length, &glb[12], 4);
  std::string long_bin = glb;
  std::memcpy(&long_bin[20 + json_length], &huge, 4);
  EXPECT_NE(bytes_error(long_bin, true).find("GLB BIN chunk: length 4294967280 runs past the end"), std::string::npos);
}

TEST(LoadGltf, ExternalFilesComeOnlyFromTheSceneFolder) {
  // The same document with its buffer beside it: found in its folder, not from anywhere else.
  Gltf g;
  g.scene_with({g.push("nodes", {{"mesh", g.triangle_mesh()}})});
  const std::string path = g.write("external_only", /*external_bin=*/true);
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes_error(text, false, ::testing::TempDir()), "");
  EXPECT_NE(bytes_error(text, false, ""), "");  // no folder: nothing external is read
  EXPECT_NE(bytes_error(text, false, "/nonexistent"), "");
  Gltf dev;
  dev.scene_with({dev.push("nodes", {{"mesh", dev.triangle_mesh()}})});
  dev.write("dev_zero", true);
  dev.doc["buffers"][0]["uri"] = "/dev/zero";
  const std::string dev_text = dev.doc.dump();
  EXPECT_NE(bytes_error(dev_text, false, "/"), "");  // a device is not a file, even inside the folder
}

TEST(LoadGltf, PositionsAndNormalsOfIntegerTypesAreRefused) {
  Gltf g;
  const uint32_t ints[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int pos = g.accessor(g.view(ints, sizeof ints), kUint, 3, "VEC3");
  g.scene_with({g.push("nodes", {{"mesh", g.mesh({{"POSITION", pos}})}})});
  EXPECT_NE(error_of(g.write("uint_positions")).find("POSITION componentType 5125 (UNSIGNED_INT) is not allowed"),
            std::string::npos);
  Gltf h;
  const int p2 = h.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  const uint16_t n16[9] = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  const int n = h.accessor(h.view(n16, sizeof n16), kShort, 3, "VEC3");  // not normalized
  h.scene_with({h.push("nodes", {{"mesh", h.mesh({{"POSITION", p2}, {"NORMAL", n}})}})});
  EXPECT_NE(error_of(h.write("short_normals")).find("NORMAL componentType 5123 must be FLOAT or normalized"),
            std::string::npos);
}

// --- the shared real scenes -----------------------------------------------------------------

const std::string kScenes = std::string(FDOF_SHARED_DIR) + "/scenes";

void expect_finite_and_unit(const Scene& s) {
  for (const Mesh& m : s.meshes) {
    ASSERT_EQ(m.normals.size(), m.positions.size());
    ASSERT_TRUE(m.uvs.empty() || m.uvs.size() == m.positions.size());
    for (const glm::vec3& p : m.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    for (const glm::vec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f);
    for (const glm::vec2& uv : m.uvs) ASSERT_TRUE(std::isfinite(uv.x) && std::isfinite(uv.y));
    for (const glm::uvec3& t : m.triangles) ASSERT_TRUE(t.x < m.positions.size() && t.y < m.positions.size() && t.z < m.positions.size());
    ASSERT_GE(m.material, 0);
    ASSERT_LT(size_t(m.material), s.materials.size());
  }
}

size_t triangle_count(const Scene& s) {
  size_t n = 0;
  for (const Mesh& m : s.meshes) n += m.triangles.size();
  return n;
}

TEST(RealScenes, DamagedHelmet) {
  WarningCapture capture;
  const auto t0 = std::chrono::steady_clock::now();
  const Scene s = load_scene(kScenes + "/damaged-helmet/DamagedHelmet.gltf");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("DamagedHelmet.gltf loaded in %.3f s\n", seconds);
  EXPECT_LT(seconds, 3.0);  // loose: shared 2-core machine; typically about 0.5 s
  EXPECT_TRUE(fdof::testing::captured_warnings().empty()) << capture.all();
  expect_finite_and_unit(s);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(triangle_count(s), 46356u / 3);  // indices accessor count / 3
  EXPECT_EQ(s.meshes[0].uvs.size(), s.meshes[0].positions.size());
  ASSERT_EQ(s.materials.size(), 1u);
  const Material& m = s.materials[0];
  // Albedo, metal-roughness, normal, emissive (the AO map is not used by the renderer).
  EXPECT_EQ(s.textures.size(), 4u);
  for (int t : {m.base_color_texture, m.metallic_roughness_texture, m.normal_texture, m.emissive_texture}) {
    ASSERT_GE(t, 0);
    EXPECT_EQ(s.textures[size_t(t)].width, 2048);
    EXPECT_EQ(s.textures[size_t(t)].height, 2048);
  }
  EXPECT_TRUE(material_is_emissive(s, m));
  EXPECT_TRUE(s.default_environment);  // only a textured glow: not a light
}

TEST(RealScenes, HelmetRowGetsDefaultEnvironmentAndCamera) {
  const auto t0 = std::chrono::steady_clock::now();
  const Scene s = load_scene(kScenes + "/damaged-helmet/HelmetRow.gltf");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("HelmetRow.gltf loaded in %.3f s\n", seconds);
  EXPECT_LT(seconds, 3.0);
  expect_finite_and_unit(s);
  EXPECT_TRUE(s.lights.empty());
  EXPECT_TRUE(s.default_environment);
  EXPECT_EQ(s.environment, glm::vec3(kDefaultEnvironmentRadiance));
  EXPECT_EQ(s.meshes.size(), 6u);
  EXPECT_EQ(triangle_count(s), 5u * 15452u + 2u);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_NEAR(s.cameras[0].yfov, 0.5f, 1e-6f);
  EXPECT_NEAR(s.cameras[0].aspect_ratio, 4.0f / 3.0f, 1e-6f);
  expect_vec3_near(glm::vec3(s.cameras[0].camera_to_world[3]), {0, 0.6f, 4});
  // Helmet 4 sits at translation (4.5, 0, -24): its mesh's bounds centre is near there.
  Bounds b;
  for (const glm::vec3& p : s.meshes[4].positions) b.extend(p);
  EXPECT_NEAR(0.5f * (b.min.z + b.max.z), -24.0f, 1.5f);
  EXPECT_NEAR(0.5f * (b.min.x + b.max.x), 4.5f, 1.5f);
}

TEST(RealScenes, CornellGlb) {
  const Scene s = load_scene(kScenes + "/cornell-glb/cornell-box.glb");
  expect_finite_and_unit(s);
  EXPECT_EQ(triangle_count(s), 1040u);  // sum of index counts / 3 over the node tree
  bool emitter_used = false;
  for (const Mesh& m : s.meshes) emitter_used |= material_is_emissive(s, s.materials[size_t(m.material)]);
  EXPECT_TRUE(emitter_used);
  EXPECT_FALSE(s.default_environment);
  // The file has no "cameras" array at all (checked in its JSON chunk).
  EXPECT_TRUE(s.cameras.empty());
  // Nested transforms: Light is a child of Ceiling, a child of Floor; the light's mesh sits
  // just under the ceiling at y = 1 (Floor y -0.96 + Ceiling 1.86 + its own offset).
  const Bounds b = scene_bounds(s);
  EXPECT_NEAR(b.max.y, 1.0f, 0.05f);
  EXPECT_NEAR(b.min.y, -1.0f, 0.05f);
}

}  // namespace
}  // namespace fdof
