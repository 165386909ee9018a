// Hostile scene files and command lines, through the real `fdof` binary: each one either is
// refused (exit code 2, a message naming the file, the item and the reason) or, where a
// fallback is the better answer, warns (naming the file and the item) and renders the rest
// with every pixel finite. Never a crash, and never an output file (or its temporary) left
// behind on failure. The broken files are made here from the shipped cubes scene.
#include <gtest/gtest.h>

#include "tests/png16.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/exr_io.h"
#include "tests/cli_run.h"

namespace fs = std::filesystem;

namespace fdof {
namespace {

using nlohmann::json;
using testing::CliRun;
using testing::run_fdof;

const fs::path kCubes = fs::path(FDOF_SOURCE_DIR) / "assets/scenes/cubes";
constexpr const char* kSmall = " --width 16 --height 12 --spp 1 --quiet";
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_text(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

// The process's folder of cases, removed when the process ends: every run of the suite left
// its last case's copy of the scene behind (792 folders, 1.7-36 MB each, in /tmp).
struct CaseRoot {
  fs::path path = fs::path(::testing::TempDir()) / ("fdof_bad_input_" + std::to_string(::getpid()));
  ~CaseRoot() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

// A fresh folder per case, with an empty out/ for the render's -o.
fs::path case_dir(const std::string& name) {
  static const CaseRoot root;
  const fs::path dir = root.path / name;
  fs::remove_all(dir);
  fs::create_directories(dir / "out");
  return dir;
}

// The cubes scene copied into a case folder: its JSON to edit, its buffer, its textures.
struct CubesCopy {
  fs::path dir;
  json doc;
  std::string bin;

  explicit CubesCopy(const std::string& name) : dir(case_dir(name)) {
    for (const auto& e : fs::directory_iterator(kCubes)) {
      if (e.path().extension() == ".png") fs::copy_file(e.path(), dir / e.path().filename());
    }
    doc = json::parse(read_text(kCubes / "cubes.gltf"));
    bin = read_text(kCubes / "cubes.bin");
  }

  // Offset in the .bin of component `k` of element `i` of accessor `a` (tightly packed views,
  // as the generator writes them).
  size_t offset_of(int a, size_t i, int k) const {
    const json& acc = doc["accessors"][size_t(a)];
    const json& view = doc["bufferViews"][acc["bufferView"].get<size_t>()];
    const size_t components = acc["type"] == "VEC3" ? 3 : acc["type"] == "VEC2" ? 2 : 1;
    return view.value("byteOffset", size_t(0)) + acc.value("byteOffset", size_t(0)) + (i * components + size_t(k)) * 4;
  }
  void set_float(int a, size_t i, int k, float v) { std::memcpy(&bin[offset_of(a, i, k)], &v, 4); }
  void set_u32(int a, size_t i, uint32_t v) { std::memcpy(&bin[offset_of(a, i, 0)], &v, 4); }

  fs::path write(const std::string& text) const {
    write_text(dir / "cubes.bin", bin);
    write_text(dir / "cubes.gltf", text);
    return dir / "cubes.gltf";
  }
  fs::path write() const { return write(doc.dump(1)); }

  // The same scene as one .glb: the buffer in the BIN chunk, the images still beside it.
  std::string glb_bytes() const {
    json d = doc;
    d["buffers"] = json::array({{{"byteLength", bin.size()}}});
    std::string js = d.dump();
    while (js.size() % 4) js += ' ';
    std::string b = bin;
    while (b.size() % 4) b += '\0';
    auto u32 = [](std::string& s, uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); };
    std::string out = "glTF";
    u32(out, 2);
    u32(out, uint32_t(12 + 8 + js.size() + 8 + b.size()));
    u32(out, uint32_t(js.size()));
    u32(out, 0x4E4F534Au);
    out += js;
    u32(out, uint32_t(b.size()));
    u32(out, 0x004E4942u);
    out += b;
    return out;
  }
  fs::path write_glb(const std::string& bytes) const {
    write_text(dir / "cubes.glb", bytes);
    return dir / "cubes.glb";
  }
};

// The accessors of the cubes scene's first mesh ("floor"): 4 vertices, 2 triangles.
constexpr int kFloorPositions = 0, kFloorNormals = 1, kFloorUvs = 2, kFloorIndices = 3;

// kSmall without the flags `extra` gives (a flag may be given once), and without --spp where
// extra names a method that takes none.
std::string small_flags_for(const std::string& extra) {
  std::string out;
  for (const char* flag : {" --width 16", " --height 12", " --spp 1", " --quiet"}) {
    const std::string name = std::string(flag).substr(1, std::string(flag).find(' ', 1) - 1);
    const bool spp_refused = name == "--spp" && (extra.find("--method fourier") != std::string::npos ||
                                                 extra.find("--method adaptive-lens") != std::string::npos);
    if (extra.find(name) == std::string::npos && !spp_refused) out += flag;
  }
  return out;
}

CliRun render(const fs::path& scene, const fs::path& dir, const std::string& extra = "") {
  return run_fdof("render " + quoted(scene.string()) + small_flags_for(extra) + " -o " + quoted((dir / "out/o.exr").string()) +
                  extra);
}

std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  return names;
}

std::string listing(const fs::path& dir) {
  std::string s;
  for (const std::string& n : files_in(dir)) s += n + " ";
  return s;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Exit code 2, no crash, the message names every `parts` (the file, the item, the reason),
// and nothing at all was written into out/.
void expect_refused(const CliRun& r, const fs::path& dir, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "fdof: error: ")) << r.output;
  for (const std::string& p : parts) EXPECT_TRUE(contains(r.output, p)) << "missing '" << p << "' in:\n" << r.output;
  EXPECT_TRUE(files_in(dir / "out").empty()) << "left behind: " << listing(dir / "out");
}

// Exit code 0, each of `warnings` appears on a "fdof: warning:" line, and the EXR holds
// finite values only, in every channel (beauty, depth, normals, albedo).
void expect_rendered(const CliRun& r, const fs::path& dir, const std::vector<std::string>& warnings) {
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const std::string& w : warnings) {
    bool found = false;
    size_t start = 0;
    while (start < r.output.size()) {
      size_t end = r.output.find('\n', start);
      if (end == std::string::npos) end = r.output.size();
      const std::string line = r.output.substr(start, end - start);
      if (contains(line, "fdof: warning: ") && contains(line, w)) found = true;
      start = end + 1;
    }
    EXPECT_TRUE(found) << "no warning with '" << w << "' in:\n" << r.output;
  }
  EXPECT_EQ(files_in(dir / "out"), std::vector<std::string>{"o.exr"}) << listing(dir / "out");
  const ExrFile exr = read_exr((dir / "out/o.exr").string());
  ASSERT_EQ(exr.width, 16);
  ASSERT_EQ(exr.height, 12);
  ASSERT_NE(exr.find("R"), nullptr);
  for (const ExrChannel& c : exr.channels) {
    ASSERT_EQ(c.values.size(), size_t(16 * 12)) << c.name;
    size_t bad = 0;
    for (float v : c.values) bad += std::isfinite(v) ? 0 : 1;
    EXPECT_EQ(bad, 0u) << "channel " << c.name << " has non-finite pixels";
  }
}

// --- glTF ----------------------------------------------------------------------------------

TEST(BadInputGltf, TheUnbrokenCopyRendersCleanly) {
  CubesCopy c("clean");
  const fs::path scene = c.write();
  const CliRun r = render(scene, c.dir);
  expect_rendered(r, c.dir, {});
  EXPECT_FALSE(contains(r.output, "warning")) << r.output;
}

TEST(BadInputGltf, JsonSyntaxErrorAndTruncationAreRefused) {
  CubesCopy c("json");
  std::string text = c.doc.dump(1);
  std::string broken = text;
  broken.erase(broken.find(':'), 1);  // "asset" "version": a missing colon
  fs::path scene = c.write(broken);
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "line 2", "parse error"});

  for (size_t keep : {size_t(1), size_t(100), text.size() / 2, text.size() - 2}) {
    SCOPED_TRACE(keep);
    scene = c.write(text.substr(0, keep));
    expect_refused(render(scene, c.dir), c.dir, {scene.string(), "parse error"});
  }
  scene = c.write("");
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "empty"});
  scene = c.write(std::string("\0\xff\xfe garbage", 12));
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "parse error"});
}

TEST(BadInputGltf, DeepNestingIsRefusedNotAStackOverflow) {
  CubesCopy c("deep");
  // Regression: tinygltf converts extras recursively, and 200000 levels overflowed the stack (SIGSEGV).
  std::string text = c.doc.dump();
  text.insert(text.rfind('}'), ",\"extras\":" + std::string(200000, '[') + std::string(200000, ']'));
  const fs::path scene = c.write(text);
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "nested deeper than 256"});
}

TEST(BadInputGltf, MissingOrShortBufferIsRefused) {
  CubesCopy c("buffer");
  fs::path scene = c.write();
  fs::remove(c.dir / "cubes.bin");
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "the file 'cubes.bin' it refers to is missing, or is not a regular file inside the scene's folder", c.dir.string()});

  c.bin.resize(100);
  scene = c.write();
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "cubes.bin", "size mismatch"});

  c.doc["buffers"][0]["uri"] = "/dev/zero";  // never read as a stream without end
  scene = c.write();
  expect_refused(render(scene, c.dir), c.dir, {scene.string(), "/dev/zero", "not a regular file inside the scene's folder"});
}

TEST(BadInputGltf, WrongTypesAreRefused) {
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"count as a string", [](json& d) { d["accessors"][0]["count"] = "four"; }, {"accessors[0].count", "must be an integer, not a string"}},
      {"POSITION as UNSIGNED_INT", [](json& d) { d["accessors"][kFloorPositions]["componentType"] = 5125; },
       {"accessors[0]", "POSITION", "UNSIGNED_INT"}},
      {"POSITION as SCALAR", [](json& d) { d["accessors"][kFloorPositions]["type"] = "SCALAR"; },
       {"accessors[0]", "POSITION must be VEC3"}},
      {"NORMAL as VEC2", [](json& d) { d["accessors"][kFloorNormals]["type"] = "VEC2"; }, {"accessors[1]", "NORMAL must be VEC3"}},
      {"indices as FLOAT", [](json& d) { d["accessors"][kFloorIndices]["componentType"] = 5126; },
       {"accessors[3]", "index componentType 5126"}},
      {"indices as VEC3", [](json& d) { d["accessors"][kFloorIndices]["type"] = "VEC3"; }, {"accessors[3]", "bufferViews[3]"}},
      {"componentType DOUBLE", [](json& d) { d["accessors"][kFloorPositions]["componentType"] = 5130; },
       {"accessors[0]", "invalid componentType 5130"}},
      {"mesh as a string", [](json& d) { d["nodes"][0]["mesh"] = "floor"; }, {"nodes[0].mesh", "must be an integer, not a string"}},
      {"indices as an array", [](json& d) { d["meshes"][0]["primitives"][0]["indices"] = {3}; },
       {"meshes[0].primitives[0].indices", "must be an integer, not an array"}},
      {"attribute as a float", [](json& d) { d["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 1.5; },
       {"meshes[0].primitives[0].attributes.NORMAL", "must be an integer, not a number 1.5"}},
      {"factor as a string", [](json& d) { d["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = "0.5"; },
       {"materials[0].pbrMetallicRoughness.roughnessFactor", "must be a number, not a string"}},
      {"colour with a null", [](json& d) { d["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = {1, nullptr, 1, 1}; },
       {"baseColorFactor", "must be an array of numbers"}},
      {"light intensity as a bool", [](json& d) { d["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"] = true; },
       {"KHR_lights_punctual.lights[0].intensity", "must be a number, not a boolean"}},
      {"nodes as an object", [](json& d) { d["nodes"] = json::object(); }, {"nodes", "must be an array of objects, not an object"}},
      {"document as an array", [](json& d) { d = json::array({1, 2}); }, {"the JSON document is an array"}},
      {"buffer without byteLength", [](json& d) { d["buffers"][0].erase("byteLength"); }, {"byteLength"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    CubesCopy c("types");
    k.edit(c.doc);
    const fs::path scene = c.write();
    std::vector<std::string> parts = k.parts;
    parts.push_back(scene.string());
    expect_refused(render(scene, c.dir), c.dir, parts);
  }
}

TEST(BadInputGltf, AbsurdSizesAreRefused) {
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"a billion positions", [](json& d) { d["accessors"][kFloorPositions]["count"] = 1000000000; },
       {"accessors[0]", "count 1000000000", "bufferViews[0] has 48"}},
      {"2^40 positions", [](json& d) { d["accessors"][kFloorPositions]["count"] = uint64_t(1) << 40; },
       {"accessors[0]", "exceeds the limit"}},
      {"bufferView past its buffer", [](json& d) { d["bufferViews"][0]["byteLength"] = 100000; },
       {"accessors[0]", "bufferViews[0]", "outside buffers[0] of 1368 bytes"}},
      {"bufferView offset near 2^64", [](json& d) { d["bufferViews"][0]["byteOffset"] = ~uint64_t(7); },
       {"bufferViews[0]", "outside buffers[0]"}},
      {"accessor offset past its view", [](json& d) { d["accessors"][kFloorPositions]["byteOffset"] = 40; },
       {"accessors[0]", "needs"}},
      {"stride shorter than an element", [](json& d) { d["bufferViews"][0]["byteStride"] = 4; },
       {"accessors[0]", "byteStride 4"}},
      {"buffer of a terabyte", [](json& d) { d["buffers"][0]["byteLength"] = uint64_t(1) << 40; },
       {"cubes.bin", "size mismatch"}},
      {"accessor index past the end", [](json& d) { d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 9999; },
       {"accessors[9999]", "does not exist"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    CubesCopy c("sizes");
    k.edit(c.doc);
    const fs::path scene = c.write();
    std::vector<std::string> parts = k.parts;
    parts.push_back(scene.string());
    expect_refused(render(scene, c.dir), c.dir, parts);
  }
}

TEST(BadInputGlb, TheUnbrokenGlbRenders) {
  CubesCopy c("glb_clean");
  const fs::path scene = c.write_glb(c.glb_bytes());
  expect_rendered(render(scene, c.dir), c.dir, {});
}

TEST(BadInputGlb, BrokenContainersAreRefused) {
  CubesCopy c("glb");
  const std::string glb = c.glb_bytes();
  uint32_t json_length;
  std::memcpy(&json_length, &glb[12], 4);
  auto with_u32 = [&](size_t at, uint32_t v) {
    std::string b = glb;
    std::memcpy(&b[at], &v, 4);
    return b;
  };
  struct Case {
    const char* what;
    std::string bytes;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"truncated header", glb.substr(0, 10), {"GLB header", "shorter than the 20-byte header"}},
      {"wrong magic", "glTf" + glb.substr(4), {"GLB header", "wrong magic"}},
      {"version 1", with_u32(4, 1), {"GLB header", "version 1"}},
      {"truncated file", glb.substr(0, glb.size() / 2), {"GLB header", "exceeds the file's"}},
      {"JSON chunk past the end", with_u32(12, 0x7ffffff0u), {"GLB JSON chunk", "past the end"}},
      {"BIN chunk past the end", with_u32(20 + json_length, 0x7ffffff0u), {"GLB BIN chunk", "past the end"}},
      {"JSON chunk of another type", with_u32(16, 0x12345678u), {"GLB chunk 0", "not a JSON chunk"}},
      {"buffer longer than the BIN chunk",
       [&] {
         std::string b = glb;
         const std::string from = "\"byteLength\":" + std::to_string(c.bin.size()) + "}";
         const std::string to = "\"byteLength\":" + std::to_string(c.bin.size() + 4) + "}";
         const size_t at = b.find(from);
         if (at != std::string::npos && to.size() == from.size()) b.replace(at, from.size(), to);
         return b;
       }(),
       {"byteLength"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    const fs::path scene = c.write_glb(k.bytes);
    std::vector<std::string> parts = k.parts;
    parts.push_back(scene.string());
    expect_refused(render(scene, c.dir), c.dir, parts);
  }
}

TEST(BadInputGltf, MissingAndCorruptTexturesWarnAndFallBack) {
  CubesCopy c("textures");
  // images[0] is the floor's tiles: gone; images[1] is replaced by bytes that are no image.
  fs::remove(c.dir / c.doc["images"][0]["uri"].get<std::string>());
  write_text(c.dir / c.doc["images"][1]["uri"].get<std::string>(), std::string("\x89PNG\r\n\x1a\n broken", 16));
  c.doc["images"][2]["uri"] = "/dev/zero";
  const fs::path scene = c.write();
  const std::string missing = c.doc["images"][0]["uri"];
  expect_rendered(render(scene, c.dir), c.dir,
                  {scene.string() + ": images[0] '" + missing + "': image data could not be loaded",
                   scene.string() + ": images[1]", "cannot decode image", scene.string() + ": images[2] '/dev/zero'"});
}


TEST(BadInputGltf, SixteenBitAndHdrTexturesRenderFinite) {
  CubesCopy c("texels");
  // Extreme texels: 16-bit full scale and zero; an RGBE texel with the largest exponent.
  write_text(c.dir / c.doc["images"][0]["uri"].get<std::string>(), fdof::test::encode_png16(2, 2, 3, {65535, 0, 65535, 0, 65535, 0, 1, 2, 3, 65535, 65535, 65535}));
  std::string hdr = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 2\n";
  hdr += std::string("\xff\xff\xff\xff\x80\x80\x80\x81", 8);
  write_text(c.dir / "huge.hdr", hdr);
  c.doc["images"][1]["uri"] = "huge.hdr";
  c.doc["images"][1].erase("mimeType");
  const fs::path scene = c.write();
  const CliRun r = render(scene, c.dir);
  expect_rendered(r, c.dir, {});
  EXPECT_FALSE(contains(r.output, "fallback")) << r.output;  // both decode
}

TEST(BadInputGltf, NonFiniteAttributesWarnAndRenderTheRest) {
  {
    CubesCopy c("nan_position");
    c.set_float(kFloorPositions, 1, 0, kNan);  // the floor's vertex 1: both triangles use it
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir, {scene.string() + ": mesh 0 'floor'", "with non-finite positions"});
  }
  {
    CubesCopy c("inf_position");
    c.set_float(kFloorPositions, 1, 2, -kInf);
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir, {scene.string() + ": mesh 0 'floor'", "with non-finite positions"});
  }
  {
    CubesCopy c("huge_position");
    c.set_float(kFloorPositions, 1, 0, 3e38f);  // finite, but no ray could be traced that far
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir, {scene.string() + ": mesh 0 'floor'", "with positions beyond 1e15 m"});
  }
  {
    CubesCopy c("nan_normal");
    c.set_float(kFloorNormals, 0, 1, kNan);
    c.set_float(kFloorNormals, 2, 0, kInf);
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir,
                    {scene.string() + ": mesh 0 'floor'", "2 non-finite or zero normals replaced"});
  }
  {
    CubesCopy c("nan_uv");
    c.set_float(kFloorUvs, 3, 0, kNan);
    c.set_float(kFloorUvs, 2, 1, -kInf);
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir,
                    {scene.string() + ": mesh 0 'floor'", "2 non-finite texture coordinates replaced"});
  }
}

TEST(BadInputGltf, BadTrianglesAreDroppedWithAWarning) {
  {
    CubesCopy c("index_past_end");
    c.set_u32(kFloorIndices, 4, 99);  // the floor has 4 vertices
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir,
                    {scene.string() + ": mesh 0 'floor'", "dropped 1 of 2 triangles (1 with vertex indices out of range)"});
  }
  {
    CubesCopy c("index_huge");
    c.set_u32(kFloorIndices, 0, 0xffffffffu);
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir, {scene.string() + ": mesh 0 'floor'", "with vertex indices out of range"});
  }
  {
    CubesCopy c("degenerate");
    c.set_u32(kFloorIndices, 1, 0);
    c.set_u32(kFloorIndices, 2, 0);  // triangle (0, 0, 0)
    const fs::path scene = c.write();
    expect_rendered(render(scene, c.dir), c.dir, {scene.string() + ": mesh 0 'floor'", "1 with zero area"});
  }
}

TEST(BadInputGltf, NonFiniteFactorsWarnAndRenderFinite) {
  // 1e39 is a valid JSON number but +inf as a float.
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    std::vector<std::string> warnings;
  };
  const std::vector<Case> cases = {
      {"base colour", [](json& d) { d["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = {1e39, 0.5, 0.5, 1.0}; },
       {"material 0 'floor': base colour (inf, 0.5, 0.5) is not finite"}},
      {"metallic and roughness",
       [](json& d) {
         d["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] = -1e39;
         d["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = 7;
       },
       {"material 0 'floor': metallic -inf is not finite", "roughness 7 is outside [0, 1]"}},
      {"emission", [](json& d) { d["materials"][0]["emissiveFactor"] = {1e39, 1e39, 0}; },
       {"material 0 'floor': emissive factor (inf, inf, 0) is not finite"}},
      {"emissive strength",
       [](json& d) {
         d["materials"][0]["emissiveFactor"] = {1, 1, 1};
         d["materials"][0]["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] = 1e39;
       },
       {"material 0 'floor': emissive strength inf is not finite"}},
      {"normal scale", [](json& d) { d["materials"][0]["normalTexture"] = {{"index", 0}, {"scale", 1e39}}; },
       {"material 0 'floor': normal scale inf is not finite"}},
      {"light intensity", [](json& d) { d["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"] = 1e39; },
       {"light 0 'point_light': intensity inf", "the light is ignored"}},
      {"light colour", [](json& d) { d["extensions"]["KHR_lights_punctual"]["lights"][0]["color"] = {1e39, 1, -1}; },
       {"light 0 'point_light': colour (inf, 1, -1) is not finite"}},
      {"node translation", [](json& d) { d["nodes"][0]["translation"] = {1e39, 0, 0}; },
       {"mesh 0 'floor'", "with non-finite positions", "the mesh is empty and removed"}},
      {"node scale NaN-making", [](json& d) { d["nodes"][0]["scale"] = {1e39, 0, 1e39}; }, {"mesh 0 'floor'", "dropped 2 of 2"}},
      {"camera position",
       [](json& d) {
         for (json& n : d["nodes"])
           if (n.contains("camera")) n["translation"] = {1e39, 0, 0};
       },
       {"camera 0 'camera': its transform is not finite", "the camera is ignored"}},
      {"camera position far away",
       [](json& d) {
         for (json& n : d["nodes"])
           if (n.contains("camera")) n["translation"] = {1e30, 0, 0};
       },
       {"camera 0 'camera'", "beyond 1e15 m"}},
      {"camera lens extras",
       [](json& d) { d["cameras"][0]["extras"] = {{"fdof", {{"focus_distance", 1e39}, {"fstop", -2}}}}; },
       {"camera 0 'camera': focus distance inf is invalid", "extras.fdof.fstop -2.000000 must be positive; ignored"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    CubesCopy c("factors");
    k.edit(c.doc);
    const fs::path scene = c.write();
    std::vector<std::string> warnings = k.warnings;
    warnings.push_back(scene.string());
    expect_rendered(render(scene, c.dir), c.dir, warnings);
  }
}

// --- OBJ and MTL ---------------------------------------------------------------------------

// A unit quad, facing +Z, in front of the default camera, with uvs, one normal, and a material.
const std::string kQuad =
    "mtllib s.mtl\nusemtl a\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n";
const std::string kMtl = "newmtl a\nKd 0.5 0.5 0.5\n";

fs::path write_obj(const fs::path& dir, const std::string& obj, const std::string* mtl = &kMtl) {
  write_text(dir / "s.obj", obj);
  if (mtl) write_text(dir / "s.mtl", *mtl);
  return dir / "s.obj";
}

TEST(BadInputObj, TheUnbrokenQuadRendersCleanly) {
  const fs::path dir = case_dir("obj_clean");
  const fs::path scene = write_obj(dir, kQuad + "f 1/1/1 2/2/1 3/3/1 4/4/1\n");
  const CliRun r = render(scene, dir);
  expect_rendered(r, dir, {});
  EXPECT_FALSE(contains(r.output, "warning")) << r.output;
}

TEST(BadInputObj, MalformedFilesAreRefused) {
  const fs::path dir = case_dir("obj_refused");
  struct Case {
    const char* what;
    std::string obj;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"zero index", kQuad + "f 0 1 2\n", {"zero value for face index", "line 12"}},
      {"truncated face line", kQuad + "f 1/1/1 2/", {"Failed parse `f' line", "line 12"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    const fs::path scene = write_obj(dir, k.obj);
    std::vector<std::string> parts = k.parts;
    parts.push_back(scene.string());
    expect_refused(render(scene, dir), dir, parts);
  }
  expect_refused(render(dir / "missing.obj", dir), dir, {(dir / "missing.obj").string(), "no such file"});
  fs::create_directories(dir / "folder.obj");
  expect_refused(render(dir / "folder.obj", dir), dir, {(dir / "folder.obj").string(), "not a regular file"});
  expect_refused(render(dir / "s.stl", dir), dir, {(dir / "s.stl").string(), "unknown scene format '.stl'"});
  // A scene's folder given for the scene: the files in it that could be meant.
  fs::create_directories(dir / "scene_folder");
  write_text(dir / "scene_folder" / "b.obj", "");
  write_text(dir / "scene_folder" / "a.gltf", "");
  write_text(dir / "scene_folder" / "notes.txt", "");
  expect_refused(render(dir / "scene_folder", dir), dir,
                 {(dir / "scene_folder").string(), "is a folder, not a scene file", "it holds a.gltf, b.obj"});
  expect_refused(render(dir / "scene_folder" / "notes", dir), dir, {"notes", "has no file extension"});
}

TEST(BadInputObj, BadFacesAndNumbersWarnAndRenderTheRest) {
  const fs::path dir = case_dir("obj_warn");
  struct Case {
    const char* what;
    std::string obj;
    std::vector<std::string> warnings;
  };
  const std::string good = "f 1 2 3\n";
  const std::vector<Case> cases = {
      {"index past the end", kQuad + "f 1 2 99\n" + good, {"Vertex indices out of bounds", "skipped 1 faces"}},
      {"huge negative index", kQuad + "f -99999999999 1 2\n" + good, {"skipped 1 faces"}},
      {"INT_MIN index", kQuad + "f -2147483648 1 2\n" + good, {"skipped 1 faces"}},
      // 2^32 + 1 wraps to vertex 1 in a 32-bit parse: the face must be skipped, not drawn.
      {"index wrapping past 2^32", kQuad + "f 4294967297 2 3\n" + good, {"skipped 1 faces", "32-bit integer", "line 12"}},
      {"20-digit index", kQuad + "f 1/99999999999999999999 2 3\n" + good, {"skipped 1 faces", "32-bit integer"}},
      {"texcoord index past the end", kQuad + "f 1/99 2/1 3/1\n" + good, {"texcoord indices out of bounds", "skipped 1 faces"}},
      {"normal index past the end", kQuad + "f 1//7 2//1 3//1\n" + good, {"skipped 1 faces"}},
      {"truncated vertex lines", "v 0 0\nv 1\nv\n" + kQuad + "f 4 5 6\n", {}},
      // tinyobjloader read "x" and "nan" as 0 without a word: they are taken as infinite, as 1e999 is.
      {"garbage and overflowing numbers", "v 0 x 0\nv 1e999 0 0\nv 0 1 nan\n" + kQuad + "f 1 2 3\nf 4 5 6\n",
       {"2 coordinates that are not numbers ('x' on line 1)", "mesh 0 'a'", "with non-finite positions"}},
      {"a number with letters after it", "v 12abc 0 0\n" + kQuad + "f 1 2 3\nf 2 3 4\n",
       {"a coordinate that is not a number ('12abc' on line 1)", "1 with non-finite positions"}},
      {"NaN and Inf normals", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn nan nan nan\nvn 1e999 0 0\nf 1//1 2//2 3//1\n",
       {"3 non-finite or zero normals replaced"}},
      {"Inf texcoords", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 1e999 0\nvt 0 -1e999\nf 1/1 2/2 3/1\n",
       {"non-finite texture coordinates replaced"}},
      {"degenerate triangle", kQuad + "f 1 2 2\n" + good, {"1 with zero area"}},
      {"far away vertex", kQuad + "v 1e30 0 0\nf 1 2 5\n" + good, {"with positions beyond 1e15 m"}},
      {"a 300-gon", [] {
         std::string s = "v 0 0 0\n";
         for (int i = 1; i < 300; ++i) s += "v " + std::to_string(std::cos(i * 0.021)) + " " + std::to_string(std::sin(i * 0.021)) + " 0\n";
         s += "f";
         for (int i = 1; i <= 300; ++i) s += " " + std::to_string(i);
         return s + "\n";
       }(), {}},
      {"binary garbage", std::string(200, '\xff') + "\n\0\0\n", {"the scene has no renderable triangles"}},
      {"empty file", "", {"the scene has no renderable triangles"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    const fs::path scene = write_obj(dir, k.obj);
    std::vector<std::string> warnings = k.warnings;
    if (!warnings.empty()) warnings.push_back(scene.string());
    expect_rendered(render(scene, dir), dir, warnings);
  }
}

TEST(BadInputObj, BadMaterialsWarnAndRenderFinite) {
  const fs::path dir = case_dir("mtl_warn");
  const std::string obj = kQuad + "f 1/1/1 2/2/1 3/3/1\n";
  struct Case {
    const char* what;
    std::string mtl;
    std::vector<std::string> warnings;
  };
  const std::vector<Case> cases = {
      {"Inf colours and exponent", "newmtl a\nKd 1e999 1 1\nKs -1 0 0\nKe 1e400 0 0\nNs 1e999\n",
       {"material 0 'a': base colour (inf, 1, 1) is not finite", "specular colour (-1, 0, 0) is outside [0, 1e+20]; clamped to (0, 0, 0)",
        "emissive factor (inf, 0, 0) is not finite"}},
      {"negative exponent", "newmtl a\nNs -5\n", {"material 0 'a': specular exponent -5 is outside"}},
      {"truncated", "newmtl a\nKd 0.5 0.", {}},
      {"garbage", "newmtl\nKd x y z\nmap_Kd\nNs nan\n\xff\xfe\n", {}},
      {"missing map_Kd", "newmtl a\nmap_Kd nope.png\n", {"material 'a': map_Kd", "nope.png': no such file; using a fallback texture"}},
      // Regression: /dev/zero was read as a stream without end (the process grew until killed).
      {"map_Kd /dev/zero", "newmtl a\nmap_Kd /dev/zero\n", {"map_Kd '/dev/zero': not a regular file"}},
      // Regression: a directory threw from the ifstream (exit code 1, "internal error").
      {"map_Kd a directory", "newmtl a\nmap_Kd .\n", {"not a regular file; using a fallback texture"}},
      {"map_Kd not an image", "newmtl a\nmap_Kd s.obj\n", {"cannot decode image"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    const fs::path scene = write_obj(dir, obj, &k.mtl);
    std::vector<std::string> warnings = k.warnings;
    warnings.push_back(scene.string());
    if (k.warnings.empty()) warnings.clear();
    expect_rendered(render(scene, dir), dir, warnings);
  }
  // mtllib naming nothing readable: a warning, the default material.
  for (const std::string lib : {"missing.mtl", "../../../../../../../../../dev/zero", "."}) {
    SCOPED_TRACE(lib);
    const fs::path scene = write_obj(dir, "mtllib " + lib + "\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", nullptr);
    expect_rendered(render(scene, dir), dir, {scene.string() + ": mtllib '", "Use default material"});
  }
}

// --- the command line ----------------------------------------------------------------------

TEST(BadInputCli, UnknownFlagsAndBadValuesAreRefused) {
  CubesCopy c("cli");
  const fs::path scene = c.write();
  struct Case {
    std::string args;
    std::vector<std::string> parts;  // the flag, the value, the reason
  };
  const std::vector<Case> cases = {
      {"--bogus", {"--bogus", "unknown flag"}},
      {"--spp 0", {"--spp: 0", "between 1 and"}},
      {"--spp -3", {"--spp: -3", "between 1 and"}},
      {"--spp 1e99", {"--spp: 1e99", "not an integer"}},
      {"--spp 99999999999999999999", {"--spp", "not an integer"}},
      {"--spp abc", {"--spp: abc", "not an integer"}},
      {"--spp", {"--spp", "needs a value"}},
      {"--width 0", {"--width: 0", "between 1 and 65536"}},
      {"--width 70000", {"--width: 70000", "between 1 and 65536"}},
      {"--height -1", {"--height: -1", "between 1 and 65536"}},
      {"--width 65536 --height 65536", {"--height", "65536x65536", "too many pixels"}},
      {"--focus 0", {"--focus: 0", "> 0 metres"}},
      {"--focus -2", {"--focus: -2", "> 0 metres"}},
      {"--focus nan", {"--focus: nan", "finite"}},
      {"--focus inf", {"--focus: inf", "finite"}},
      {"--focus 1e39", {"--focus", "> 0 metres"}},
      {"--fstop 0", {"--fstop: 0", "positive f-number"}},
      {"--fstop 1e-300", {"--fstop", "positive f-number"}},
      {"--fstop 1e300", {"--fstop: 1e300", "below 3.4e38"}},  // as typed, not as the float's inf
      {"--blade-rotation 1e300", {"--blade-rotation: 1e300", "finite degrees"}},
      {"--aperture -1", {"--aperture: -1", ">= 0 metres"}},
      {"--blades 2", {"--blades: 2", "0 (a disk) or 3 to 64"}},
      {"--blades 65", {"--blades: 65", "must be 0 (a disk) or 3 to 64"}},
      {"--blade-rotation 1e39", {"--blade-rotation", "finite"}},
      {"--focus-at 5", {"--focus-at: 5", "two numbers X,Y"}},
      {"--focus-at 1e39,0", {"--focus-at", "inside the 16x12 image"}},
      {"--focus-at 16,0", {"--focus-at", "inside the 16x12 image"}},
      {"--focus-at nan,1", {"--focus-at", "finite"}},
      {"--focus 2 --focus-at 1,1", {"--focus-at", "not both"}},
      {"--seed -1", {"--seed: -1", "non-negative integer"}},
      {"--threads 5000", {"--threads: 5000", "between 0 and 1024"}},
      {"--bounces 100", {"--bounces: 100", "between 0 and 64"}},
      {"--method nope", {"--method: nope", "unknown method"}},
      {"--method fourier --spp 1", {"--spp", "applies to --method stratified and blur"}},
      {"--camera 7", {"--camera: 7", "no such camera"}},
      {"--png=1", {"--png", "takes no value"}},
      {"--report r.csv", {"--report", "needs --reference"}},
      {"--reference missing.exr", {"missing.exr"}},
      {"--stats s.txt", {"--stats", "must end in .json"}},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.args);
    expect_refused(render(scene, c.dir, " " + k.args), c.dir, k.parts);
  }
  // The output path itself.
  const CliRun wrong_ext = run_fdof("render " + quoted(scene.string()) + kSmall + " -o " + quoted((c.dir / "out/o.png").string()));
  expect_refused(wrong_ext, c.dir, {"--outfile", "must end in .exr"});
  const CliRun no_dir = run_fdof("render " + quoted(scene.string()) + kSmall + " -o " + quoted((c.dir / "out/none/o.exr").string()));
  EXPECT_EQ(no_dir.exit_code, 2) << no_dir.output;
  EXPECT_TRUE(files_in(c.dir / "out").empty()) << listing(c.dir / "out");
  const CliRun no_command = run_fdof("");
  EXPECT_EQ(no_command.exit_code, 2) << no_command.output;
  const CliRun bad_command = run_fdof("rendr " + quoted(scene.string()));
  EXPECT_EQ(bad_command.exit_code, 2) << bad_command.output;
  EXPECT_TRUE(contains(bad_command.output, "fdof: error: rendr: unknown command")) << bad_command.output;
  // A folder that is a file; one the permissions allow but where no file can be made (root in
  // /sys): both named with the flag before any rendering (before, /sys failed after it, without
  // naming --outfile).
  std::ofstream(c.dir / "plain") << "a file";
  const CliRun file_folder = run_fdof("render " + quoted(scene.string()) + kSmall + " -o " + quoted((c.dir / "plain/o.exr").string()));
  expect_refused(file_folder, c.dir, {"--outfile", "plain is not a folder"});
  const CliRun unwritable = run_fdof("render " + quoted(scene.string()) + kSmall + " -o /sys/fdof_test.exr");
  expect_refused(unwritable, c.dir, {"--outfile: /sys/fdof_test.exr", "cannot write into its folder /sys"});
  const CliRun info_bad = run_fdof("info " + quoted((c.dir / "nothing.gltf").string()));
  EXPECT_EQ(info_bad.exit_code, 2) << info_bad.output;
  EXPECT_TRUE(contains(info_bad.output, "nothing.gltf")) << info_bad.output;
}

// Regression: a lens so large that the camera's rays start beyond what Embree accepts
// (|origin| > 1.8e18) made Embree assert and abort (exit code 134). core/setup.cpp and
// app/cli/options.cpp now bound --aperture and --fstop (by their owner, not this suite).
TEST(BadInputCli, AbsurdApertureIsRefusedNotAnAbort) {
  CubesCopy c("cli_aperture");
  const fs::path scene = c.write();
  expect_refused(render(scene, c.dir, " --fstop 1e-30"), c.dir, {"--fstop", "f-number"});
  expect_refused(render(scene, c.dir, " --aperture 1e30"), c.dir, {"--aperture", "at most 1e15"});
}

}  // namespace
}  // namespace fdof
