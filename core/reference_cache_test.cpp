// The reference cache: its key sees every setting and the bytes of every file the scene names,
// a second request reuses the file without touching it, and a changed setting misses.
#include "core/reference_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/setup.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("fdof_refcache_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(ReferenceCache, TheKeySeesEverySetting) {
  Camera c;
  c.width = 64;
  c.height = 48;
  c.focus_distance = 2.0f;
  c.aperture_radius = 0.01f;
  ReferenceSettings s;
  const std::string base = reference_key(reference_key_text("abc", c, s));
  EXPECT_EQ(base, reference_key(reference_key_text("abc", c, s)));
  EXPECT_EQ(base.size(), 16u);
  auto differs = [&](auto change) {
    Camera c2 = c;
    ReferenceSettings s2 = s;
    std::string scene = "abc";
    change(c2, s2, scene);
    return reference_key(reference_key_text(scene, c2, s2)) != base;
  };
  EXPECT_TRUE(differs([](Camera&, ReferenceSettings&, std::string& h) { h = "abd"; }));
  EXPECT_TRUE(differs([](Camera& k, ReferenceSettings&, std::string&) { k.width = 65; }));
  EXPECT_TRUE(differs([](Camera& k, ReferenceSettings&, std::string&) { k.height = 47; }));
  EXPECT_TRUE(differs([](Camera& k, ReferenceSettings&, std::string&) { k.focus_distance = std::nextafter(2.0f, 3.0f); }));
  EXPECT_TRUE(differs([](Camera& k, ReferenceSettings&, std::string&) { k.aperture_radius = 0.02f; }));
  EXPECT_TRUE(differs([](Camera& k, ReferenceSettings&, std::string&) { k.origin.y = 1e-3f; }));
  EXPECT_TRUE(differs([](Camera& k, ReferenceSettings&, std::string&) { k.blades = 6; }));
  EXPECT_TRUE(differs([](Camera&, ReferenceSettings& r, std::string&) { r.spp = 4095; }));
  EXPECT_TRUE(differs([](Camera&, ReferenceSettings& r, std::string&) { r.bounces = 1; }));
  EXPECT_TRUE(differs([](Camera&, ReferenceSettings& r, std::string&) { r.seed = 1; }));
  // The thread count does not change the image, so it does not change the key.
  EXPECT_FALSE(differs([](Camera&, ReferenceSettings& r, std::string&) { r.threads = 3; }));
  EXPECT_NE(reference_render_seed(0), 0u);
  EXPECT_NE(reference_render_seed(0), reference_render_seed(1));
}

TEST(ReferenceCache, TheSceneHashSeesTheFilesTheSceneNames) {
  const fs::path d = temp_dir("hash");
  std::ofstream(d / "s.gltf") << "{\"buffers\":[{\"uri\":\"s.bin\"}],\"images\":[{\"uri\":\"tex/a.png\"}]}";
  std::ofstream(d / "s.bin") << "1234";
  fs::create_directories(d / "tex");
  std::ofstream(d / "tex" / "a.png") << "png";
  std::ofstream(d / "unrelated.txt") << "x";
  const std::string h0 = scene_content_hash((d / "s.gltf").string());
  std::ofstream(d / "unrelated.txt") << "y";
  EXPECT_EQ(scene_content_hash((d / "s.gltf").string()), h0);
  std::ofstream(d / "s.bin") << "1235";
  const std::string h1 = scene_content_hash((d / "s.gltf").string());
  EXPECT_NE(h1, h0);
  std::ofstream(d / "tex" / "a.png") << "png2";
  EXPECT_NE(scene_content_hash((d / "s.gltf").string()), h1);
  // OBJ: the material library and the textures it names.
  std::ofstream(d / "q.obj") << "mtllib q.mtl\nv 0 0 0\n";
  std::ofstream(d / "q.mtl") << "newmtl m\nmap_Kd tex/a.png\n";
  const std::string o0 = scene_content_hash((d / "q.obj").string());
  std::ofstream(d / "tex" / "a.png") << "png3";
  EXPECT_NE(scene_content_hash((d / "q.obj").string()), o0);
  EXPECT_THROW(scene_content_hash((d / "missing.gltf").string()), InputError);
  fs::remove_all(d);
}

TEST(ReferenceCache, ReusesTheFileAndMissesOnAChange) {
  const fs::path d = temp_dir("reuse");
  const std::string scene_path = (d / "quad.obj").string();
  std::ofstream(scene_path) << "v -1 -1 -3\nv 1 -1 -3\nv 1 1 -3\nv -1 1 -3\nf 1 2 3 4\n";
  const testing::SceneView view = testing::load_scene_view(scene_path, 16, 12);
  const auto& context = view.context;
  const Camera& camera = view.camera;
  ReferenceSettings s;
  s.spp = 8;
  const std::string cache = (d / "cache").string();
  const Reference a = cached_reference(*context, scene_path, camera, s, cache);
  EXPECT_FALSE(a.reused);
  ASSERT_TRUE(fs::exists(a.path));
  EXPECT_EQ(a.primary_rays, uint64_t(16 * 12 * 9));  // 8 spp and the depth map
  const auto mtime = fs::last_write_time(a.path);
  const Reference b = cached_reference(*context, scene_path, camera, s, cache);
  EXPECT_TRUE(b.reused);
  EXPECT_EQ(b.path, a.path);
  EXPECT_EQ(b.rgb.pixels, a.rgb.pixels);
  EXPECT_EQ(b.primary_rays, a.primary_rays);
  EXPECT_EQ(fs::last_write_time(a.path), mtime);
  // The image is the stratified render with the reference's own seed.
  RenderParams p;
  p.width = 16;
  p.height = 12;
  p.spp = 8;
  p.bounces = 0;
  p.seed = reference_render_seed(0);
  const RenderResult r = render_stratified(*context, camera, p);
  for (size_t i = 0; i < a.rgb.pixel_count(); ++i) ASSERT_EQ(a.rgb.pixels[i * 3], r.beauty.pixels[i * 4]);
  // Another seed misses and writes a second file.
  s.seed = 5;
  const Reference c = cached_reference(*context, scene_path, camera, s, cache);
  EXPECT_FALSE(c.reused);
  EXPECT_NE(c.path, a.path);
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(cache)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 2u);
  // A cache file of another setting under this key's name is rendered again, not trusted.
  fs::copy_file(a.path, c.path, fs::copy_options::overwrite_existing);
  const Reference d2 = cached_reference(*context, scene_path, camera, s, cache);
  EXPECT_FALSE(d2.reused);
  // No cache directory: rendered, nothing written.
  const Reference e = cached_reference(*context, scene_path, camera, s, "");
  EXPECT_FALSE(e.reused);
  EXPECT_TRUE(e.path.empty());
  // A cache folder that cannot be made (a file is in its way): rendered uncached with a warning,
  // not thrown away after the render.
  std::ofstream(d / "a_file") << "x";
  static std::vector<std::string> warnings;
  warnings.clear();
  set_warning_sink([](const std::string& m) { warnings.push_back(m); });
  const Reference f = cached_reference(*context, scene_path, camera, s, (d / "a_file" / "cache").string());
  set_warning_sink(nullptr);
  EXPECT_TRUE(f.path.empty());
  EXPECT_EQ(f.rgb.pixels, c.rgb.pixels);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("cannot be made"), std::string::npos) << warnings[0];
  fs::remove_all(d);
}

}  // namespace
}  // namespace fdof
