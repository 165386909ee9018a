// The analysis against measurement on small renders of the built-in scenes and HelmetRow
// (`fdof validate`, the paper's Figs. 6 and 7 plus occlusion), with the issue's thresholds on
// every scene: bandwidth conservative at 90% of interior pixels with a median ratio of at most
// 3, lens-variance Spearman at least 0.7, occlusion recall at least 0.95.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

nlohmann::json validate(const std::string& scene, const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("fdof_validate_" + std::to_string(::getpid()) + "_" + name);
  const std::string cmd = std::string(FDOF_CLI_PATH) + " validate " + scene +
                          " --width 160 --height 120 --reference-spp 512 --quiet -o " + dir.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream in(dir / "validation.json");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  for (const char* png : {"bandwidth.png", "lens_variance.png", "occlusion.png"}) EXPECT_TRUE(fs::exists(dir / png)) << png;
  fs::remove_all(dir);
  return j;
}

struct Expect {
  const char* name;
  std::string path;
};

class ValidationTargets : public ::testing::TestWithParam<Expect> {};

TEST_P(ValidationTargets, MeetTheIssueThresholds) {
  const Expect& e = GetParam();
  const nlohmann::json j = validate(e.path, e.name);
  ASSERT_FALSE(j.is_discarded());
  const double conservative = j["bandwidth_conservative_fraction"], ratio = j["bandwidth_median_ratio"];
  const double recall = j["occlusion_recall"];
  const double spearman = j["lens_variance_spearman"].is_number() ? double(j["lens_variance_spearman"]) : 0.0;
  std::printf("%s: bandwidth conservative %.3f, median ratio %.3f; lens Spearman %.3f; occlusion recall %.3f\n", e.name,
              conservative, ratio, spearman, recall);
  EXPECT_GE(conservative, 0.9);  // conservative
  EXPECT_LE(ratio, 3.0);         // but not wasteful
  EXPECT_GE(ratio, 1.0);
  EXPECT_GE(recall, 0.95);
  EXPECT_GE(spearman, 0.7);
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, ValidationTargets,
    ::testing::Values(Expect{"cubes", std::string(FDOF_SOURCE_DIR) + "/assets/scenes/cubes/cubes.gltf"},
                      Expect{"snooker", std::string(FDOF_SOURCE_DIR) + "/assets/scenes/snooker/snooker.gltf"},
                      Expect{"kitchen", std::string(FDOF_SOURCE_DIR) + "/assets/scenes/kitchen/kitchen.gltf"},
                      Expect{"helmet_row", std::string(FDOF_SHARED_DIR) + "/scenes/damaged-helmet/HelmetRow.gltf"}),
    [](const ::testing::TestParamInfo<Expect>& i) { return std::string(i.param.name); });

}  // namespace
