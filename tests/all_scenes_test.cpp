// Every built-in scene and every real scene in ../shared/scenes loads, renders with no NaN or
// Inf in any layer, and its EXR round-trips with every layer and attribute.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/render_output.h"
#include "core/setup.h"

namespace fs = std::filesystem;

namespace fdof {
namespace {

std::vector<std::string> scene_files() {
  std::vector<std::string> files;
  for (const fs::path root : {fs::path(FDOF_SOURCE_DIR) / "assets/scenes", fs::path(FDOF_SHARED_DIR) / "scenes"}) {
    if (!fs::exists(root)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      const std::string ext = e.path().extension().string();
      if (ext == ".gltf" || ext == ".glb" || ext == ".obj") files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

bool all_finite(const Image& img) {
  for (float v : img.pixels)
    if (!std::isfinite(v)) return false;
  return true;
}

TEST(AllScenes, TheBuiltInScenesExist) {
  for (const char* name : {"cubes", "snooker", "kitchen", "default"})
    EXPECT_TRUE(fs::exists(fs::path(FDOF_SOURCE_DIR) / "assets/scenes" / name / (std::string(name) + ".gltf"))) << name;
}

TEST(AllScenes, EachLoadsRendersFiniteAndRoundTripsThroughExr) {
  ASSERT_TRUE(fs::is_directory(fs::path(FDOF_SHARED_DIR) / "scenes"))
      << "the shared scenes are missing: " << (fs::path(FDOF_SHARED_DIR) / "scenes")
      << " (the folder beside the checkout that CI provides; README, \"Set up\")";
  const std::vector<std::string> files = scene_files();
  ASSERT_GE(files.size(), 10u);  // 4 built-in + the shared set
  const fs::path dir = fs::path(::testing::TempDir()) / ("fdof_all_scenes_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    const Scene scene = load_scene(path);
    ASSERT_FALSE(scene.meshes.empty());
    const auto context = make_scene_context(scene);
    CameraSettings settings;
    settings.width = 32;
    settings.height = 24;
    const ResolvedCamera cam = resolve_camera(scene, *context, settings);
    RenderParams params;
    params.width = 32;
    params.height = 24;
    params.spp = 2;
    const RenderResult r = render_stratified(*context, cam.camera, params);
    EXPECT_TRUE(all_finite(r.beauty));
    EXPECT_TRUE(all_finite(r.depth));
    EXPECT_TRUE(all_finite(r.normal));
    EXPECT_TRUE(all_finite(r.albedo));
    double energy = 0.0;
    for (size_t p = 0; p < r.beauty.pixel_count(); ++p) energy += r.beauty.pixels[p * 4] + r.beauty.pixels[p * 4 + 1];
    EXPECT_GT(energy, 0.0) << "a black image";

    RenderMetadata meta;
    meta.scene = path;
    meta.method = "stratified";
    meta.focus_distance = cam.lens.focus_distance;
    meta.aperture_diameter = cam.lens.aperture_diameter;
    meta.fstop = cam.fstop;
    meta.seed = 3;
    const ExrFile written = make_render_exr(r, meta);
    const std::string out = (dir / "scene.exr").string();
    write_exr(out, written);
    const ExrFile read = read_exr(out);
    ASSERT_EQ(read.channels.size(), written.channels.size());
    for (const ExrChannel& c : written.channels) {
      const ExrChannel* back = read.find(c.name);
      ASSERT_NE(back, nullptr) << c.name;
      EXPECT_EQ(back->values, c.values) << c.name;
    }
    EXPECT_EQ(read.attributes, written.attributes);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace fdof
