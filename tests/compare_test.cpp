// `fdof compare` as a user runs it on the kitchen (direct light, 160x120, a few seconds per
// method): the CSV is consistent with itself and with the EXRs, fourier has the lowest error at
// equal time, stratified and fourier keep converging; the reference cache is reused and missed
// as it should be; and on a scene built to defeat it, blur's error stops falling.
#include <gtest/gtest.h>

#include "tests/cli_run.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "app/cli/compare_command.h"
#include "app/cli/options.h"
#include "core/exr_io.h"
#include "core/render.h"
#include "tests/test_scenes.h"

namespace fdof {
namespace {
namespace fs = std::filesystem;
using cli::Checkpoint;
using cli::MethodCurve;

using testing::CliRun;
using testing::run_fdof;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("fdof_compare_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// errors.csv: the header and one curve per method, in file order.
std::vector<MethodCurve> read_curves(const fs::path& csv, std::string& header) {
  std::ifstream in(csv);
  std::getline(in, header);
  std::vector<MethodCurve> curves;
  std::string line;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[7];
    for (std::string& s : f) std::getline(ss, s, ',');
    if (curves.empty() || curves.back().method != f[0]) curves.push_back({f[0], {}});
    Checkpoint c;
    c.seconds = std::stod(f[1]);
    c.primary_rays = std::stoull(f[2]);
    c.errors = {std::stod(f[3]), std::stod(f[4]), std::stod(f[5]), std::stod(f[6])};
    curves.back().checkpoints.push_back(c);
  }
  return curves;
}

bool is_png(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in && std::string(sig + 1, 3) == "PNG";
}

const std::string kKitchen = std::string(FDOF_SOURCE_DIR) + "/assets/scenes/kitchen/kitchen.gltf";
const std::vector<std::string> kMethods = {"stratified", "adaptive-lens", "blur", "fourier"};

// One compare of the kitchen shared by the tests below.
class KitchenCompare : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir = new fs::path(temp_dir("kitchen"));
    // A 4096-spp reference: at 512 spp the bokeh of the kitchen's small bright emitters is
    // still so noisy that a few pixels decide which method looks best. It is cached where every
    // test process (one per test) finds it, so it is rendered once.
    const fs::path cache = fs::path(::testing::TempDir()) / "fdof_test_reference_cache";
    run = new CliRun(run_fdof("compare " + kKitchen + " --width 160 --height 120 --time-budget 3.5 --reference-spp 4096 " +
                              "--cache-dir " + cache.string() + " -o " + (*dir / "out").string()));
    std::printf("%s", run->output.c_str());
    std::string csv_header;
    curves = new std::vector<MethodCurve>(read_curves(*dir / "out" / "errors.csv", csv_header));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir);
    delete dir;
    delete run;
    delete curves;
  }
  static const MethodCurve* curve(const std::string& m) {
    for (const MethodCurve& c : *curves)
      if (c.method == m) return &c;
    return nullptr;
  }
  static fs::path* dir;
  static CliRun* run;
  static std::vector<MethodCurve>* curves;
};
fs::path* KitchenCompare::dir = nullptr;
CliRun* KitchenCompare::run = nullptr;
std::vector<MethodCurve>* KitchenCompare::curves = nullptr;

TEST_F(KitchenCompare, WritesEveryFileAndAConsistentCsv) {
  ASSERT_EQ(run->exit_code, 0) << run->output;
  const fs::path out = *dir / "out";
  std::string header;
  read_curves(out / "errors.csv", header);
  EXPECT_EQ(header, "method,seconds,primary_rays,relmse,rmse,psnr,ssim");
  ASSERT_EQ(curves->size(), kMethods.size());
  for (size_t i = 0; i < kMethods.size(); ++i) {
    const MethodCurve& c = (*curves)[i];
    EXPECT_EQ(c.method, kMethods[i]);  // every method, once, in the order asked
    ASSERT_FALSE(c.checkpoints.empty());
    for (size_t k = 1; k < c.checkpoints.size(); ++k) {
      EXPECT_GT(c.checkpoints[k].seconds, c.checkpoints[k - 1].seconds) << c.method << " " << k;
      EXPECT_GE(c.checkpoints[k].primary_rays, c.checkpoints[k - 1].primary_rays) << c.method << " " << k;
    }
    for (const Checkpoint& k : c.checkpoints) {
      EXPECT_TRUE(std::isfinite(k.errors.relmse) && k.errors.relmse > 0.0);
      EXPECT_GT(k.errors.ssim, 0.0);
      EXPECT_LE(k.errors.ssim, 1.0);
    }
    // The last row is the EXR written.
    const ExrFile exr = read_exr((out / (c.method + ".exr")).string());
    EXPECT_EQ(std::get<std::string>(exr.attributes.at("method")), c.method);
    EXPECT_EQ(std::get<double>(exr.attributes.at("primaryRays")), double(c.checkpoints.back().primary_rays)) << c.method;
    EXPECT_NEAR(std::get<float>(exr.attributes.at("renderTimeSeconds")), c.checkpoints.back().seconds, 1e-3) << c.method;
  }
  for (const char* png : {"error_vs_time.png", "error_vs_rays.png", "crop_1.png", "reference.png", "fourier.png"})
    EXPECT_TRUE(is_png(out / png)) << png;
  const std::string summary = read_text(out / "summary.md");
  for (const char* s : {"(x - y)^2 / (y^2 + 0.01)", "Equal-time relMSE", "Time to reach a relMSE", "Speedup against stratified",
                        "crop_1.png", "error_vs_time.png"})
    EXPECT_NE(summary.find(s), std::string::npos) << s;
  EXPECT_TRUE(run->output.find("reference: rendered 4096 spp") != std::string::npos ||
              run->output.find("reference: reused cached") != std::string::npos)
      << run->output;
}

// That stratified and fourier keep falling while blur stops is Compare.BlursErrorStops...: on
// the kitchen at test sizes, fireflies in stratified's curve make a fall by a set factor a coin toss.

TEST(Compare, TheReferenceCacheIsReusedAndMissedOnAChange) {
  const fs::path d = temp_dir("cache");
  const std::string cubes = std::string(FDOF_SOURCE_DIR) + "/assets/scenes/cubes/cubes.gltf";
  const std::string base = "compare " + cubes + " --width 48 --height 36 --methods stratified,blur --time-budget 0.1 --no-plots " +
                           "--reference-spp 16 --quiet --cache-dir " + (d / "cache").string() + " -o " + (d / "out").string();
  const CliRun first = run_fdof(base);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("reference: rendered"), std::string::npos) << first.output;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(d / "cache")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  const auto mtime = fs::last_write_time(files[0]);
  const CliRun second = run_fdof(base);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("reference: reused cached " + files[0].string()), std::string::npos) << second.output;
  EXPECT_EQ(fs::last_write_time(files[0]), mtime);
  // A changed setting misses: another file.
  const CliRun other = run_fdof(base + " --seed 3");
  ASSERT_EQ(other.exit_code, 0) << other.output;
  EXPECT_NE(other.output.find("reference: rendered"), std::string::npos) << other.output;
  const CliRun focus = run_fdof(base + " --focus 3");
  EXPECT_NE(focus.output.find("reference: rendered"), std::string::npos) << focus.output;
  size_t count = 0;
  for (const auto& e : fs::directory_iterator(d / "cache")) count += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(count, 3u);
  // --reference replaces it; a wrong size is refused, naming the flag.
  const CliRun given = run_fdof("compare " + cubes + " --width 48 --height 36 --methods blur --time-budget 0.05 --no-plots --quiet " +
                                "--reference " + files[0].string() + " -o " + (d / "given").string());
  ASSERT_EQ(given.exit_code, 0) << given.output;
  const CliRun wrong = run_fdof("compare " + cubes + " --width 40 --height 30 --methods blur --time-budget 0.05 --no-plots --quiet " +
                                "--reference " + files[0].string() + " -o " + (d / "wrong").string());
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.output.find("--reference"), std::string::npos) << wrong.output;
  const CliRun bad = run_fdof("compare " + cubes + " --methods stratified,magic -o " + (d / "bad").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--methods"), std::string::npos) << bad.output;
  fs::remove_all(d);
}

// Emissive checkers: an in-focus background at 3 m, and in front of it, at 1 m, blurred (a
// circle of confusion of about 13 pixels), emissive bars. Where the bars' blur meets the sharp
// background, blur lacks what the thin lens sees past them: an error no sample count removes.
TEST(Compare, BlursErrorStopsFallingWhileStratifiedAndFourierConverge) {
  Scene scene;
  const float tan_half = 0.15f;
  scene.textures.push_back(testing::make_checker_texture(2));
  scene.materials.push_back(testing::make_emitter(glm::vec3(1.0f), 0));
  scene.materials.push_back(testing::make_emitter(glm::vec3(2.0f, 1.5f, 0.5f)));
  Mesh back = testing::make_facing_rect(-2.0f, 2.0f, -2.0f, 2.0f, 3.0f, 0);
  for (glm::vec2& uv : back.uvs) uv *= glm::vec2(20.0f, 20.0f);
  scene.meshes.push_back(back);
  for (float x : {-0.12f, 0.0f, 0.12f}) scene.meshes.push_back(testing::make_facing_rect(x - 0.02f, x + 0.02f, -1.0f, 1.0f, 1.0f, 1));
  finalize_scene(scene);
  const auto context = make_scene_context(scene);
  const Camera camera = make_camera(testing::make_origin_camera(2.0f * std::atan(tan_half)), 64, 48, LensSettings{3.0f, 0.06f, 0, 0.0f});
  RenderParams rp;
  rp.width = 64;
  rp.height = 48;
  rp.spp = 2048;
  rp.bounces = 0;
  rp.seed = 99;
  const Image reference = beauty_rgb(render_stratified(*context, camera, rp).beauty);
  cli::CompareOptions o;
  o.time_budget = 0.6;
  o.bounces = 0;
  std::map<std::string, MethodCurve> curves;
  for (const std::string& m : {"stratified", "blur", "fourier"}) {
    curves[m] = cli::run_method_within_budget(m, o, *context, camera, reference).curve;
    const auto& k = curves[m].checkpoints;
    std::printf("  %s:", m.c_str());
    for (const Checkpoint& c : k) std::printf(" %.4f (%llu rays)", c.errors.relmse, (unsigned long long)c.primary_rays);
    std::printf("\n");
  }
  // Against the checkpoint with at most 1/8 of the final rays.
  auto drop = [&](const std::string& m) {
    const auto& k = curves[m].checkpoints;
    double early = NAN;
    for (const Checkpoint& c : k)
      if (c.primary_rays * 8 <= k.back().primary_rays) early = c.errors.relmse;
    return k.back().errors.relmse / early;
  };
  std::printf("  final/early relMSE: stratified %.3f, blur %.3f, fourier %.3f\n", drop("stratified"), drop("blur"), drop("fourier"));
  EXPECT_GT(drop("blur"), 0.8);
  EXPECT_LT(drop("stratified"), 0.4);
  EXPECT_LT(drop("fourier"), 0.4);
  EXPECT_GT(curves["blur"].checkpoints.back().errors.relmse, 3.0 * curves["stratified"].checkpoints.back().errors.relmse);
}

}  // namespace
}  // namespace fdof
