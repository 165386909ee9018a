// The `fdof` command line as a user meets it: exit codes, messages, files written or not.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "tests/cli_run.h"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>

#include "app/cli/cli_util.h"
#include "core/error.h"
#include "core/exr_io.h"
#include "core/memory.h"
#include "core/render_output.h"

namespace fs = std::filesystem;

namespace {

using fdof::testing::CliRun;
using fdof::testing::run_fdof;

class CommandLine : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::path(::testing::TempDir()) / ("fdof_cli_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir);
    scene = (dir / "quad.obj").string();
    std::ofstream(scene) << "# a lit quad\n"
                            "v -1 -1 -3\nv 1 -1 -3\nv 1 1 -3\nv -1 1 -3\n"
                            "f 1 2 3 4\n";
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
  std::string scene;
  std::string out(const std::string& name) const { return (dir / name).string(); }
  bool dir_holds_only(std::initializer_list<std::string> names) const {
    size_t count = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      ++count;
      bool expected = false;
      for (const std::string& n : names) expected |= e.path().filename() == n;
      if (!expected) return false;
    }
    return count == names.size();
  }
};

TEST_F(CommandLine, RenderWritesEveryLayerAndAttribute) {
  const CliRun r = run_fdof("render " + scene + " --width 16 --height 12 --spp 4 --focus 3 --fstop 2 --png --quiet --stats " +
                         out("s.json") + " -o " + out("r.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fdof::ExrFile exr = fdof::read_exr(out("r.exr"));
  EXPECT_EQ(exr.width, 16);
  EXPECT_EQ(exr.height, 12);
  for (const char* c : {"R", "G", "B", "A", "Z", "N.X", "N.Y", "N.Z", "albedo.R", "albedo.G", "albedo.B"})
    EXPECT_NE(exr.find(c), nullptr) << c;
  for (const char* a : {"renderTimeSeconds", "method", "spp", "primaryRays", "focusDistance", "apertureDiameter", "seed", "scene"})
    EXPECT_EQ(exr.attributes.count(a), 1u) << a;
  EXPECT_EQ(std::get<int>(exr.attributes.at("spp")), 4);
  EXPECT_EQ(std::get<std::string>(exr.attributes.at("method")), "stratified");
  EXPECT_FLOAT_EQ(std::get<float>(exr.attributes.at("focusDistance")), 3.0f);
  // The OBJ has no camera: the default one frames the bounding sphere (radius sqrt(2)) in a
  // 40 degree field of view from 1.05 r / sin(20 deg) in front of its centre, so the quad at
  // the centre of the image is 4.3416 m away.
  EXPECT_NEAR(exr.find("Z")->values[6 * 16 + 8], 1.05 * std::sqrt(2.0) / std::sin(20.0 * M_PI / 180.0), 1e-3);
  EXPECT_TRUE(fs::exists(out("r.png")));
  std::ifstream stats(out("s.json"));
  std::stringstream ss;
  ss << stats.rdbuf();
  EXPECT_NE(ss.str().find("\"primary_rays\""), std::string::npos);
  EXPECT_NE(ss.str().find("\"stages\""), std::string::npos);
  EXPECT_NE(ss.str().find("\"trace\""), std::string::npos);
}

TEST_F(CommandLine, SameSeedSameImageAnyThreadCount) {
  ASSERT_EQ(run_fdof("render " + scene + " --width 16 --height 12 --spp 8 --threads 1 --quiet -o " + out("a.exr")).exit_code, 0);
  ASSERT_EQ(run_fdof("render " + scene + " --width 16 --height 12 --spp 8 --threads 2 --quiet -o " + out("b.exr")).exit_code, 0);
  ASSERT_EQ(run_fdof("render " + scene + " --width 16 --height 12 --spp 8 --seed 5 --quiet -o " + out("c.exr")).exit_code, 0);
  const auto a = fdof::read_exr(out("a.exr")), b = fdof::read_exr(out("b.exr")), c = fdof::read_exr(out("c.exr"));
  EXPECT_EQ(a.find("R")->values, b.find("R")->values);
  EXPECT_NE(a.find("R")->values, c.find("R")->values);
}

TEST_F(CommandLine, BadValuesAreRefusedWithExitCode2AndNoOutput) {
  struct Case {
    std::string args;
    std::string must_mention;
  };
  const std::vector<Case> cases = {
      {"--focus 0", "--focus"},
      {"--focus -1", "--focus"},
      {"--focus nan", "--focus"},
      {"--aperture -0.1", "--aperture"},
      {"--fstop 0", "--fstop"},
      {"--width 0", "--width: 0: must be between 1 and"},
      {"--spp 0", "--spp"},
      {"--spp many", "--spp"},
      {"--blades 2", "--blades: 2: must be 0 (a disk) or 3 to 64"},
      {"--blades 65", "--blades: 65: must be 0 (a disk) or 3 to 64"},
      {"--bounces -1", "--bounces"},
      {"--no-such-flag", "--no-such-flag"},
      {"--focus-at 999,999", "--focus-at"},
      {"--focus-at 3", "--focus-at"},
      {"--camera 7", "--camera"},
      {"--method magic", "--method"},
      {"--method fourier --target-error 0", "--target-error"},
      {"--method fourier --time-budget -1", "--time-budget"},
      {"--method fourier --ray-budget 0", "--ray-budget"},
      {"--method fourier --spp 8", "--spp"},
      {"--target-error 0.1", "--target-error"},
      {"--spp", "--spp"},
      {"--method adaptive-lens --spp 8", "--spp"},
      {"--method adaptive-lens --pilot-spp 1", "--pilot-spp"},
      {"--method blur --target-error 0.1", "--target-error"},
      {"--method blur --pilot-spp 4", "--pilot-spp"},
      {"--method stratified --max-blur-radius 4", "--max-blur-radius"},
      {"--method fourier --max-spp 64", "--max-spp"},
      {"--method adaptive-lens --no-refinement", "--no-refinement: applies to --method fourier only"},
      {"--method stratified --equal-noise-error", "--equal-noise-error: applies to --method fourier only"},
      // Beyond the target errors the renders take, where the header would record another E.
      {"--method fourier --target-error 1e300", "--target-error: 1e300: must be a relative error from 1e-06 to 1e+09"},
      {"--method adaptive-lens --target-error 1e-30", "--target-error"},
      // A pilot larger than every pixel's samples, which the render capped without a word.
      {"--method adaptive-lens --pilot-spp 64 --max-spp 4", "--pilot-spp: 64: the pilot's 64 samples per pixel must fit"},
      {"--method adaptive-lens --max-spp 1", "--max-spp: 1: must be between 2 and"},  // the pilot's variance needs two
      // A flag given twice: one was dropped without a word.
      {"--spp 1 --spp 2", "--spp: 2: is given twice (first 1)"},
      // Hexadecimal, empty, and too small for a double (it read as 0: a pinhole).
      {"--focus 0x10", "--focus: 0x10: is not a decimal number"},
      {"--spp=", "--spp: is empty"},
      {"--aperture 1e-400", "--aperture: 1e-400: is too small"},
  };
  for (const Case& c : cases) {
    // The small size, but for a dimension under test (a flag may be given once).
    std::string size;
    if (c.args.find("--width") == std::string::npos) size += " --width 16";
    if (c.args.find("--height") == std::string::npos) size += " --height 12";
    const CliRun r = run_fdof("render " + scene + size + " --quiet " + c.args + " -o " + out("x.exr"));
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.must_mention), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out("x.exr"))) << c.args;
  }
  EXPECT_TRUE(dir_holds_only({"quad.obj"}));
}

// An output that cannot be written is found before the render, and none of the command's other
// outputs (the EXR, its PNGs) is left behind. Before, the render ran, wrote its EXR and PNG, and
// only then failed on the --stats path.
TEST_F(CommandLine, AnOutputThatCannotBeWrittenLeavesNoneOfTheOthers) {
  fs::create_directories(dir / "s.json");  // a folder where a file is asked for
  struct Case {
    std::string args, must_mention;
  };
  const std::vector<Case> cases = {
      {"render " + scene + " --png --stats " + out("missing/s.json") + " -o " + out("x.exr"), "missing"},
      {"render " + scene + " --png --stats " + out("s.json") + " -o " + out("x.exr"), "is a folder"},
      {"render " + scene + " --png --report " + out("missing/r.csv") + " --reference " + out("x.exr") + " -o " + out("y.exr"),
       "--report"},
      {"render " + scene + " --png -o " + out("missing/x.exr"), "--outfile"},
      {"analyze " + scene + " --png --stats " + out("missing/s.json") + " -o " + out("x.exr"), "missing"},
      {"analyze " + scene + " --png --stats " + out("s.json") + " -o " + out("x.exr"), "is a folder"},
  };
  for (const Case& c : cases) {
    const CliRun r = run_fdof(c.args + " --width 16 --height 12 --quiet");
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.must_mention), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_TRUE(dir_holds_only({"quad.obj", "s.json"})) << c.args;
  }
}

TEST(OutputFiles, WritesAllOrNone) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("fdof_outputs_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto write_text = [](const std::string& text) {
    return [text](const std::string& to) { std::ofstream(to) << text; };
  };
  const auto entries = [&] {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
    return n;
  };
  {
    // The second file fails after the first was written: neither is left, nor a temporary.
    fdof::cli::OutputFiles outputs;
    outputs.write((dir / "a.txt").string(), write_text("a"));
    try {
      outputs.write((dir / "b.txt").string(), [](const std::string&) { throw fdof::InputError("b", "", "disk full"); });
      ADD_FAILURE() << "the failing write did not throw";
    } catch (const fdof::InputError& e) {
      // Named by the path asked for, not by its temporary.
      EXPECT_EQ(std::string(e.what()), (dir / "b.txt").string() + ": b: disk full");
    }
  }
  EXPECT_EQ(entries(), 0u);
  {
    fdof::cli::OutputFiles outputs;
    outputs.write((dir / "a.txt").string(), write_text("a"));
    outputs.write((dir / "b.txt").string(), write_text("b"));
    EXPECT_EQ(entries(), 2u);  // the temporaries
    EXPECT_FALSE(fs::exists(dir / "a.txt"));
    outputs.commit();
  }
  EXPECT_EQ(entries(), 2u);
  std::string a, b;
  std::ifstream(dir / "a.txt") >> a;
  std::ifstream(dir / "b.txt") >> b;
  EXPECT_EQ(a + b, "ab");
  fs::remove_all(dir);
}

// A commit that cannot finish leaves the folders as they were: a folder where a file goes fails
// it before any file is replaced, and a rename that fails after others succeeded puts back the
// files they had replaced.
TEST(OutputFiles, ACommitThatFailsPutsBackWhatWasThere) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("fdof_commit_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "one");
  fs::create_directories(dir / "two");
  const auto write_text = [](const std::string& text) {
    return [text](const std::string& to) { std::ofstream(to) << text; };
  };
  const auto read = [](const fs::path& p) {
    std::string s;
    std::ifstream(p) >> s;
    return s;
  };
  const auto entries = [](const fs::path& d) {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
    return n;
  };
  std::ofstream(dir / "one" / "a.txt") << "old";
  {
    fdof::cli::OutputFiles outputs;
    outputs.write((dir / "one" / "a.txt").string(), write_text("new"));
    outputs.write((dir / "one" / "b.txt").string(), write_text("b"));
    fs::create_directory(dir / "one" / "b.txt");  // a folder where the second file goes
    EXPECT_THROW(outputs.commit(), fdof::InputError);
  }
  EXPECT_EQ(read(dir / "one" / "a.txt"), "old");
  EXPECT_EQ(entries(dir / "one"), 2u) << "a.txt and the folder, no temporary";
  fs::remove(dir / "one" / "b.txt");
  {
    fdof::cli::OutputFiles outputs;
    outputs.write((dir / "one" / "a.txt").string(), write_text("new"));
    outputs.write((dir / "two" / "c.txt").string(), write_text("c"));
    fs::remove_all(dir / "two");  // the second rename fails, after the first replaced a.txt
    EXPECT_THROW(outputs.commit(), fdof::InputError);
  }
  EXPECT_EQ(read(dir / "one" / "a.txt"), "old") << "the replaced file is put back";
  EXPECT_EQ(entries(dir / "one"), 1u) << "no temporary or kept copy left";
  fs::create_directories(dir / "two");
  {
    fdof::cli::OutputFiles outputs;
    outputs.write((dir / "one" / "a.txt").string(), write_text("new"));
    outputs.write((dir / "two" / "c.txt").string(), write_text("c"));
    outputs.commit();
  }
  EXPECT_EQ(read(dir / "one" / "a.txt") + read(dir / "two" / "c.txt"), "newc");
  EXPECT_EQ(entries(dir / "one") + entries(dir / "two"), 2u);
  fs::remove_all(dir);
}

// What a user is told of a failed write names the file asked for, never a temporary, nor the
// temporary of a temporary (a writer that makes its own beside the one it was given).
TEST(OutputFiles, AWriteErrorNamesThePathAskedFor) {
  const std::string path = "out/x.exr";
  const std::string temporary = fdof::temporary_path_for(path);
  const std::string inner = fdof::temporary_path_for(temporary);
  EXPECT_EQ(fdof::replace_temporary_names("cannot create " + inner + ": No space", temporary, path),
            "cannot create out/x.exr: No space");
  EXPECT_EQ(fdof::replace_temporary_names("Failed to write \"" + temporary + "\"; " + inner, temporary, path),
            "Failed to write \"out/x.exr\"; out/x.exr");
  EXPECT_EQ(fdof::replace_temporary_names("nothing to replace", temporary, path), "nothing to replace");
  fdof::cli::OutputFiles outputs;
  try {
    outputs.write("/proc/fdof_no_such_folder/x.exr", [](const std::string& to) { fdof::write_text_file(to, "x"); });
    ADD_FAILURE() << "the write into /proc did not fail";
  } catch (const fdof::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find(".tmp-"), std::string::npos) << what;
    EXPECT_EQ(what.rfind("/proc/fdof_no_such_folder/x.exr: cannot open for writing: ", 0), 0u) << what;
  }
}

// Plots are extras: a plot script that draws only one of its two plots (or fails) is a warning,
// and every other file is written, with no folder of the plots' left behind.
TEST_F(CommandLine, CompareWritesItsFilesWhenThePlotsFail) {
  const std::string script = out("plot_one.sh");
  std::ofstream(script) << "#!/bin/sh\nprintf 'x' > \"$1/error_vs_time.png\"\n";
  const CliRun r = run_fdof("compare " + scene + " --width 16 --height 12 --methods blur --time-budget 0.05 --no-cache " +
                                "--reference-spp 4 --quiet -o " + out("c"),
                            "FDOF_PLOT_SCRIPT=" + script);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no plots"), std::string::npos) << r.output;
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir / "c")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::string listing;
  for (const std::string& n : names) listing += n + " ";
  EXPECT_EQ(listing, "blur.exr blur.png crop_1.png errors.csv reference.png summary.md ") << "no plot, no hidden folder";
  // Its EXRs carry the method's settings and the budget, as render's do.
  const fdof::ExrFile blur = fdof::read_exr(out("c/blur.exr"));
  EXPECT_EQ(std::get<int>(blur.attributes.at("maxBlurRadius")), 64);
  EXPECT_EQ(std::get<double>(blur.attributes.at("timeBudgetSeconds")), 0.05);
}

TEST_F(CommandLine, AnInterruptedCommandLeavesNothingBehind) {
  // validate stages its first reference in a hidden temporary, then renders the second: a Ctrl-C
  // then ends it with a temporary to remove and a folder (two deep) it made.
  const fs::path folder = dir / "v" / "deeper";
  const pid_t pid = ::fork();
  if (pid == 0) {
    // As a shell starts it in the foreground: SIGINT's default action (a test run in the
    // background without job control would pass it on ignored) and no signal blocked.
    std::signal(SIGINT, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::freopen("/dev/null", "w", stdout);
    ::freopen("/dev/null", "w", stderr);
    ::execl(FDOF_CLI_PATH, FDOF_CLI_PATH, "validate", scene.c_str(), "--width", "48", "--height", "36", "--reference-spp",
            "8192", "--quiet", "-o", folder.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ASSERT_GT(pid, 0);
  bool seen = false;
  int status = 0;
  for (int i = 0; i < 60000 && !seen; ++i) {  // 2 ms apart: up to 2 minutes
    std::error_code error;
    for (const auto& e : fs::directory_iterator(folder, error))
      if (e.path().filename().string().rfind(".reference.exr.tmp-", 0) == 0) seen = true;
    if (seen) {
      ::kill(pid, SIGINT);
      break;
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) break;  // ended before: the test cannot tell
    ::usleep(2000);
  }
  if (seen) ::waitpid(pid, &status, 0);
  ASSERT_TRUE(seen) << "validate ended (status " << status << ") before its first reference was staged";
  ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(fs::exists(dir / "v")) << "the folders it made, emptied, are gone";
}

TEST_F(CommandLine, CompareRefusesAnEmptyNameInItsMethodList) {
  for (const char* list : {"fourier,", ",fourier", "fourier,,blur"}) {
    const CliRun r = run_fdof("compare " + scene + " --width 16 --height 12 --methods " + list + " --quiet -o " + out("c"));
    EXPECT_EQ(r.exit_code, 2) << list << "\n" << r.output;
    EXPECT_NE(r.output.find("has an empty name in the list"), std::string::npos) << list << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(out("c")));
}

TEST_F(CommandLine, ValidateAndCompareWriteTheirFilesAllOrNone) {
  // A folder where a file goes is found before the work; a reference that cannot be read leaves
  // no output folder made for it.
  fs::create_directories(dir / "v" / "maps.exr");
  CliRun r = run_fdof("validate " + scene + " --width 16 --height 12 --reference-spp 4 --quiet -o " + out("v"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/v/maps.exr: is a folder"), std::string::npos) << r.output;
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "v")) ++n;
  EXPECT_EQ(n, 1u) << "only the folder that was there";
  fs::create_directories(dir / "c" / "summary.md");
  r = run_fdof("compare " + scene + " --width 16 --height 12 --time-budget 0.1 --no-cache --no-plots --quiet -o " + out("c"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "c")) ++n;
  EXPECT_EQ(n, 1u);
  r = run_fdof("compare " + scene + " --width 16 --height 12 --reference " + out("missing.exr") + " --quiet -o " + out("fresh"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir / "fresh"));
  // The output folder and the folders made above it go again if left empty; one that holds a
  // file stays, and so do the folders above it.
  {
    const fdof::cli::OutputFolder folder("--outfile", out("deep/er/v"));
    EXPECT_TRUE(fs::is_directory(dir / "deep" / "er" / "v"));
  }
  EXPECT_FALSE(fs::exists(dir / "deep")) << "the folders made for the output";
  {
    const fdof::cli::OutputFolder folder("--outfile", out("deep/er/v"));
    std::ofstream(dir / "deep" / "er" / "v" / "kept.txt") << "x";
  }
  EXPECT_TRUE(fs::exists(dir / "deep" / "er" / "v" / "kept.txt"));
}

TEST_F(CommandLine, BadScenesAreRefusedNamingTheFile) {
  const std::string missing = out("missing.gltf");
  CliRun r = run_fdof("render " + missing + " --quiet -o " + out("x.exr"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
  const std::string broken = out("broken.gltf");
  std::ofstream(broken) << "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [";
  r = run_fdof("render " + broken + " --quiet -o " + out("x.exr"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(broken), std::string::npos) << r.output;
  const std::string text = out("scene.txt");
  std::ofstream(text) << "hello";
  r = run_fdof("render " + text + " --quiet -o " + out("x.exr"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(text), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out("x.exr")));
  // An output into a folder that does not exist.
  r = run_fdof("render " + scene + " --width 8 --height 6 --spp 1 --quiet -o " + out("nowhere/x.exr"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;
  // An output that is a FIFO (or a device: -o /dev/null run as root replaced the device with a
  // file): refused before the work, and left as it was. validate's folder, the same.
  ASSERT_EQ(::mkfifo(out("pipe.exr").c_str(), 0600), 0);
  r = run_fdof("render " + scene + " --width 8 --height 6 --spp 1 --quiet -o " + out("pipe.exr"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("pipe.exr: is a FIFO, not a file"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_fifo(out("pipe.exr")));
  fs::create_directories(out("v"));
  ASSERT_EQ(::mkfifo(out("v/validation.json").c_str(), 0600), 0);
  r = run_fdof("validate " + scene + " --width 8 --height 6 --quiet -o " + out("v"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("validation.json: is a FIFO"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_fifo(out("v/validation.json")));
}

TEST_F(CommandLine, HelpDocumentsEveryFlagWithItsUnit) {
  const CliRun r = run_fdof("render --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--camera", "--width", "--height", "--focus", "--focus-at", "--fstop", "--aperture", "--blades",
                           "--blade-rotation", "--method", "--spp", "--bounces", "--seed", "--threads", "--png", "--quiet",
                           "--stats", "--outfile", "--no-refinement", "--equal-noise-error"})
    EXPECT_NE(r.output.find(flag), std::string::npos) << flag;
  EXPECT_NE(r.output.find("metres"), std::string::npos);
  EXPECT_NE(r.output.find("degrees"), std::string::npos);
  EXPECT_EQ(run_fdof("").exit_code, 2);
  EXPECT_EQ(run_fdof("frobnicate").exit_code, 2);
  const CliRun version = run_fdof("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.output.rfind("fdof 0.", 0), 0u) << version.output;
  for (const char* library : {"Embree 3.", "OpenEXR 3.", "oneTBB 20"})
    EXPECT_NE(version.output.find(library), std::string::npos) << version.output;
  // `fdof help render` is `fdof render --help` (it printed the top-level usage).
  const CliRun help = run_fdof("help render");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_EQ(help.output, r.output);
}

TEST_F(CommandLine, InfoPrintsCountsAndTheDepthRange) {
  const CliRun r = run_fdof("info " + scene);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("triangles  2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("depth"), std::string::npos) << r.output;
  // A bladed aperture is named with its blades (it read as a disk's f-number alone).
  const CliRun bladed = run_fdof("info " + scene + " --fstop 2 --blades 6 --blade-rotation 15");
  ASSERT_EQ(bladed.exit_code, 0) << bladed.output;
  EXPECT_NE(bladed.output.find("(f/2, 6 blades at 15 deg)"), std::string::npos) << bladed.output;
}

// info resolves the camera as render does: at 640x480 by default (it used 320x240, so that
// --focus-at 330,250 was refused by info and taken by render), and refuses a bad flag before it
// prints anything.
TEST_F(CommandLine, InfoResolvesTheCameraAsRenderDoes) {
  const CliRun r = run_fdof("info " + scene + " --focus-at 330,250");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("on the surface at pixel 330,250 of 640x480"), std::string::npos) << r.output;
  const CliRun bad = run_fdof("info " + scene + " --focus-at 0,0");  // the quad does not reach the corner
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(bad.output.find("triangles"), std::string::npos) << bad.output;
}

// A pinhole's f-number is infinite: said so in words, and left out of the header (it read f/0,
// an infinitely wide lens).
TEST_F(CommandLine, APinholeIsNamedAndHasNoFNumber) {
  for (const std::string command : {"render", "analyze", "info"}) {
    const std::string output = command == "info" ? "" : " -o " + out(command + ".exr");
    const CliRun r = run_fdof(command + " " + scene + " --width 16 --height 12 --aperture 0" + output);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("pinhole (aperture 0 m)"), std::string::npos) << command << "\n" << r.output;
    EXPECT_EQ(r.output.find("f/0"), std::string::npos) << command << "\n" << r.output;
    if (!output.empty()) EXPECT_EQ(fdof::read_exr(out(command + ".exr")).attributes.count("fstop"), 0u) << command;
  }
  const CliRun lens = run_fdof("render " + scene + " --width 16 --height 12 --fstop 2 --quiet -o " + out("lens.exr"));
  ASSERT_EQ(lens.exit_code, 0) << lens.output;
  EXPECT_EQ(std::get<float>(fdof::read_exr(out("lens.exr")).attributes.at("fstop")), 2.0f);
}

// One size given, the other follows the camera's aspect ratio (4:3 for the OBJ's default camera):
// --height alone kept the default width of 640.
TEST_F(CommandLine, OneSizeGivenTheOtherFollowsTheAspectRatio) {
  ASSERT_EQ(run_fdof("render " + scene + " --height 30 --spp 1 --quiet -o " + out("h.exr")).exit_code, 0);
  const fdof::ExrFile h = fdof::read_exr(out("h.exr"));
  EXPECT_EQ(h.width, 40);
  EXPECT_EQ(h.height, 30);
  ASSERT_EQ(run_fdof("render " + scene + " --width 40 --spp 1 --quiet -o " + out("w.exr")).exit_code, 0);
  EXPECT_EQ(fdof::read_exr(out("w.exr")).height, 30);
}

// fdof validate writes its JSON and side-by-side PNGs; where the image has no interior pixel for
// the 64x64 windows the bandwidth figures read n/a, as the JSON's null (they printed nan%).
TEST_F(CommandLine, ValidateSaysNotApplicableWhereNothingIsMeasured) {
  const CliRun r = run_fdof("validate " + scene + " --width 48 --height 36 --reference-spp 4 -o " + out("v"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("at n/a of 0 interior pixels"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("nan"), std::string::npos) << r.output;
  std::ifstream in(out("v/validation.json"));
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"bandwidth_median_ratio\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"lens_variance_spearman\""), std::string::npos) << json;
  // Its list of files is the folder's.
  std::vector<std::string> listed;
  for (const auto& e : fs::directory_iterator(dir / "v")) listed.push_back(e.path().filename().string());
  std::sort(listed.begin(), listed.end());
  std::string expected = "\"files\": [";
  for (const std::string& name : {"reference.exr", "reference2.exr", "reference.png", "bandwidth.png", "lens_variance.png",
                                  "occlusion.png", "maps.exr", "validation.json"})
    expected += std::string(expected.back() == '[' ? "" : ",") + "\n    \"" + name + "\"";
  EXPECT_NE(json.find(expected), std::string::npos) << json;
  EXPECT_EQ(listed, std::vector<std::string>({"bandwidth.png", "lens_variance.png", "maps.exr", "occlusion.png", "reference.exr",
                                              "reference.png", "reference2.exr", "validation.json"}));
}

// A budget smaller than the first pass is overrun (the first pass always runs), and the render
// says so rather than exiting as if it had kept to it; one it keeps to is not mentioned.
TEST_F(CommandLine, ABudgetTheRenderWentPastIsReported) {
  for (const std::string method : {"fourier", "adaptive-lens"}) {
    const CliRun over = run_fdof("render " + scene + " --width 16 --height 12 --quiet --method " + method +
                                 " --ray-budget 10 -o " + out(method + ".exr"));
    ASSERT_EQ(over.exit_code, 0) << over.output;
    EXPECT_NE(over.output.find("warning: --ray-budget 10: the render took"), std::string::npos) << method << "\n" << over.output;
    const CliRun within = run_fdof("render " + scene + " --width 16 --height 12 --quiet --method " + method +
                                   " --ray-budget 100000000 -o " + out(method + ".exr"));
    ASSERT_EQ(within.exit_code, 0) << within.output;
    EXPECT_EQ(within.output.find("--ray-budget"), std::string::npos) << method << "\n" << within.output;
  }
}

TEST_F(CommandLine, ReportLogsErrorAgainstTimeAtEachPass) {
  ASSERT_EQ(run_fdof("render " + scene + " --width 16 --height 12 --spp 64 --seed 1 --quiet -o " + out("ref.exr")).exit_code, 0);
  const CliRun r = run_fdof("render " + scene + " --width 16 --height 12 --spp 8 --quiet --reference " + out("ref.exr") +
                         " --report " + out("rep.csv") + " -o " + out("r.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("relMSE"), std::string::npos);
  std::ifstream csv(out("rep.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "method,seconds,primary_rays,relmse,rmse,psnr,ssim");
  int rows = 0;
  double last_seconds = -1.0;
  while (std::getline(csv, line)) {
    ++rows;
    std::stringstream ss(line);
    std::string method, seconds;
    std::getline(ss, method, ',');
    std::getline(ss, seconds, ',');
    EXPECT_EQ(method, "stratified");
    EXPECT_GT(std::stod(seconds), last_seconds);
    last_seconds = std::stod(seconds);
  }
  EXPECT_EQ(rows, 4);  // 1, 2, 4, 8 spp
  // A reference of the wrong size is refused.
  ASSERT_EQ(run_fdof("render " + scene + " --width 8 --height 6 --spp 1 --quiet -o " + out("small.exr")).exit_code, 0);
  const CliRun bad = run_fdof("render " + scene + " --width 16 --height 12 --spp 1 --quiet --reference " + out("small.exr") +
                           " -o " + out("r2.exr"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--reference"), std::string::npos);
  EXPECT_FALSE(fs::exists(out("r2.exr")));
}

TEST_F(CommandLine, AnalyzeWritesEveryMapAndTheStagesThatRan) {
  const CliRun r = run_fdof("analyze " + scene + " --width 32 --height 24 --fstop 2 --focus 1 --png --stats " + out("a.json") +
                            " -o " + out("maps.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("image samples"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("primary rays"), std::string::npos) << r.output;
  const fdof::ExrFile exr = fdof::read_exr(out("maps.exr"));
  for (const char* c : {"Z", "coc.Y", "bandwidth.Y", "density.Y", "lens_variance.Y", "lens_spp.Y", "occlusion.Y"}) {
    ASSERT_NE(exr.find(c), nullptr) << c;
    for (float v : exr.find(c)->values) ASSERT_TRUE(std::isfinite(v)) << c;
  }
  for (const char* png : {"maps.Z.png", "maps.coc.png", "maps.bandwidth.png", "maps.density.png", "maps.lens_variance.png",
                          "maps.lens_spp.png", "maps.occlusion.png"})
    EXPECT_TRUE(fs::exists(out(png))) << png;
  std::ifstream stats(out("a.json"));
  std::stringstream ss;
  ss << stats.rdbuf();
  for (const char* key : {"\"stages\"", "\"seconds\"", "\"analysis\"", "\"depth\"", "\"occlusion\"", "\"image_samples\""})
    EXPECT_NE(ss.str().find(key), std::string::npos) << key << "\n" << ss.str();
  // The quad has no texture: the texture stage did not run.
  EXPECT_EQ(ss.str().find("\"texture\""), std::string::npos) << ss.str();
  const CliRun bad = run_fdof("analyze " + scene + " --grid 0 -o " + out("bad.exr"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--grid"), std::string::npos);
  EXPECT_FALSE(fs::exists(out("bad.exr")));
  const CliRun bad2 = run_fdof("analyze " + scene + " --target-error 0 -o " + out("bad.exr"));
  EXPECT_EQ(bad2.exit_code, 2);
  EXPECT_NE(bad2.output.find("--target-error"), std::string::npos);
}

TEST_F(CommandLine, FourierRenderWritesTheMapsTheSamplesAndTheStageTimes) {
  ASSERT_EQ(run_fdof("render " + scene + " --width 32 --height 24 --spp 64 --focus 2 --fstop 1 --quiet -o " + out("ref.exr")).exit_code, 0);
  const CliRun r = run_fdof("render " + scene + " --width 32 --height 24 --method fourier --target-error 0.1 --focus 2 --fstop 1 " +
                            "--stats " + out("f.json") + " --reference " + out("ref.exr") + " --report " + out("f.csv") +
                            " -o " + out("f.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("relMSE"), std::string::npos) << r.output;
  const fdof::ExrFile exr = fdof::read_exr(out("f.exr"));
  for (const char* c : {"R", "G", "B", "A", "Z", "N.X", "albedo.R", "coc.Y", "bandwidth.Y", "density.Y", "lens_variance.Y",
                        "lens_spp.Y", "occlusion.Y", "samples.Y", "rays.Y"}) {
    ASSERT_NE(exr.find(c), nullptr) << c;
    for (float v : exr.find(c)->values) ASSERT_TRUE(std::isfinite(v)) << c;
  }
  EXPECT_EQ(std::get<std::string>(exr.attributes.at("method")), "fourier");
  for (const char* a : {"imageSamples", "primaryRays", "analysisSeconds", "traceSeconds", "reconstructionSeconds", "targetError"})
    EXPECT_EQ(exr.attributes.count(a), 1u) << a;
  EXPECT_EQ(exr.attributes.count("spp"), 0u) << "fourier has no one count per pixel";
  // The settings that made it, defaults included, to render it again from the header.
  EXPECT_EQ(std::get<int>(exr.attributes.at("grid")), 4);
  EXPECT_EQ(std::get<float>(exr.attributes.at("maxImageSpp")), 4.0f);
  EXPECT_EQ(std::get<int>(exr.attributes.at("maxLensSpp")), 256);
  EXPECT_EQ(exr.attributes.count("timeBudgetSeconds") + exr.attributes.count("rayBudget"), 0u) << "no budget given";
  EXPECT_EQ(std::get<int>(exr.attributes.at("refinement")), 1);
  EXPECT_EQ(std::get<int>(exr.attributes.at("neymanAllocation")), 1);
  for (const auto& [method, flags, attributes] : std::vector<std::tuple<std::string, std::string, std::vector<std::string>>>{
           {"fourier", "--grid 8 --max-lens-spp 64 --max-image-spp 2 --ray-budget 50000 --no-refinement --equal-noise-error",
            {"grid", "maxLensSpp", "maxImageSpp", "rayBudget", "refinement", "neymanAllocation"}},
           {"adaptive-lens", "--pilot-spp 4 --max-spp 16 --time-budget 30", {"pilotSpp", "maxSpp", "timeBudgetSeconds"}},
           {"blur", "--spp 2 --max-blur-radius 9", {"maxBlurRadius"}}}) {
    const CliRun m = run_fdof("render " + scene + " --width 16 --height 12 --quiet --method " + method + " " + flags + " -o " + out("m.exr"));
    ASSERT_EQ(m.exit_code, 0) << m.output;
    const fdof::ExrFile h = fdof::read_exr(out("m.exr"));
    for (const std::string& a : attributes) EXPECT_EQ(h.attributes.count(a), 1u) << method << " " << a;
    if (method == "fourier") {
      EXPECT_EQ(std::get<int>(h.attributes.at("grid")), 8);
      EXPECT_EQ(std::get<double>(h.attributes.at("rayBudget")), 50000.0);
      EXPECT_EQ(std::get<int>(h.attributes.at("refinement")), 0);
      EXPECT_EQ(std::get<int>(h.attributes.at("neymanAllocation")), 0);
      EXPECT_EQ(h.attributes.count("refinementSeconds"), 0u);
      // The flag reaches the render: the same budget spent on other lens samples.
      const CliRun n = run_fdof("render " + scene + " --width 16 --height 12 --quiet --method fourier --grid 8 --max-lens-spp 64 "
                                "--max-image-spp 2 --ray-budget 50000 --no-refinement -o " + out("n.exr"));
      ASSERT_EQ(n.exit_code, 0) << n.output;
      EXPECT_NE(fdof::read_exr(out("n.exr")).find("R")->values, h.find("R")->values);
    }
    if (method == "adaptive-lens") EXPECT_EQ(std::get<int>(h.attributes.at("pilotSpp")), 4);
    if (method == "blur") EXPECT_EQ(std::get<int>(h.attributes.at("maxBlurRadius")), 9);
  }
  // samples.Y counts the image samples of the header.
  double counted = 0.0;
  for (float v : exr.find("samples.Y")->values) counted += v;
  EXPECT_EQ(counted, std::get<double>(exr.attributes.at("imageSamples")));
  // One report row per pass (E = 1.6, 1.13, 0.8, ... 0.1), time and rays increasing.
  std::ifstream csv(out("f.csv"));
  std::string line;
  std::getline(csv, line);
  int rows = 0;
  double last_seconds = -1.0, last_rays = -1.0;
  while (std::getline(csv, line)) {
    ++rows;
    std::stringstream ss(line);
    std::string method, seconds, rays;
    std::getline(ss, method, ',');
    std::getline(ss, seconds, ',');
    std::getline(ss, rays, ',');
    EXPECT_EQ(method, "fourier");
    EXPECT_GT(std::stod(seconds), last_seconds);
    EXPECT_GT(std::stod(rays), last_rays);
    last_seconds = std::stod(seconds);
    last_rays = std::stod(rays);
  }
  EXPECT_EQ(rows, 9);
  EXPECT_EQ(last_rays, std::get<double>(exr.attributes.at("primaryRays")));
  std::ifstream stats(out("f.json"));
  std::stringstream ss;
  ss << stats.rdbuf();
  for (const char* key : {"\"analysis\"", "\"placement\"", "\"trace\"", "\"reconstruction\"", "\"image_samples\""})
    EXPECT_NE(ss.str().find(key), std::string::npos) << key << "\n" << ss.str();
  // The analysis's stages that ran, as analyze lists them: the quad has no texture to analyse.
  const size_t analysis_stages = ss.str().find("\"analysis_stages\"");
  ASSERT_NE(analysis_stages, std::string::npos) << ss.str();
  for (const char* key : {"\"depth\"", "\"occlusion\"", "\"splat\""})
    EXPECT_NE(ss.str().find(key, analysis_stages), std::string::npos) << key << "\n" << ss.str();
  EXPECT_EQ(ss.str().find("\"texture\""), std::string::npos) << ss.str();
  // A ray budget stops early.
  const CliRun b = run_fdof("render " + scene + " --width 32 --height 24 --method fourier --ray-budget 3000 --focus 2 --fstop 1 " +
                            "--quiet -o " + out("b.exr"));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_LE(std::get<double>(fdof::read_exr(out("b.exr")).attributes.at("primaryRays")), 3000.0);
}

// The heap in transparent huge pages (core/memory.h): the start-up sets glibc's tunable and starts
// again; a user's other tunables are kept, and a hugetlb tunable the user set is left as it is.
TEST_F(CommandLine, RendersInHugePagesUnlessTheUserSaysOtherwise) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizers' allocators do not use glibc's heap";
#endif
  if (!fdof::heap_huge_pages_available()) GTEST_SKIP() << "no transparent huge pages for glibc's heap here";
  const auto heap_huge_bytes = [&](const std::string& tunables, const std::string& name) {
    // As a user's shell would start it, whatever the test runner's own environment holds.
    const std::string env = "-u FDOF_HUGE_PAGES_STARTED -u GLIBC_TUNABLES" + (tunables.empty() ? "" : " GLIBC_TUNABLES=" + tunables);
    const CliRun r = run_fdof("render " + scene + " --width 320 --height 240 --method fourier --target-error 0.2 --quiet --stats " +
                              out(name) + " -o " + out(name + ".exr"), env);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::ifstream stats(out(name));
    std::stringstream ss;
    ss << stats.rdbuf();
    const std::string key = "\"heap_huge_page_bytes\": ";
    const size_t at = ss.str().find(key);
    EXPECT_NE(at, std::string::npos) << ss.str();
    return at == std::string::npos ? -1.0 : std::stod(ss.str().substr(at + key.size()));
  };
  EXPECT_GE(heap_huge_bytes("", "default.json"), double(2 << 20));
  EXPECT_GE(heap_huge_bytes("glibc.malloc.tcache_count=0", "other.json"), double(2 << 20));
  EXPECT_EQ(heap_huge_bytes("glibc.malloc.hugetlb=0", "user.json"), 0.0);
}

TEST_F(CommandLine, BaselineMethodsRenderAndReportEveryPass) {
  ASSERT_EQ(run_fdof("render " + scene + " --width 32 --height 24 --spp 64 --focus 2 --fstop 1 --quiet -o " + out("ref.exr")).exit_code, 0);
  struct Case {
    std::string method_args;
    std::string layer;  // an extra layer the method writes
    int rows;           // blur: 1, 2, 4, 8 spp; adaptive-lens: the pilot and at least one pass of 0.4, 0.2, 0.1
  };
  for (const Case& c : {Case{"--method blur --spp 8", "coc.Y", 4}, Case{"--method adaptive-lens --target-error 0.1", "samples.Y", 2}}) {
    const CliRun r = run_fdof("render " + scene + " --width 32 --height 24 --focus 2 --fstop 1 " + c.method_args +
                              " --reference " + out("ref.exr") + " --report " + out("m.csv") + " -o " + out("m.exr"));
    ASSERT_EQ(r.exit_code, 0) << c.method_args << "\n" << r.output;
    EXPECT_NE(r.output.find("SSIM"), std::string::npos) << r.output;
    const fdof::ExrFile exr = fdof::read_exr(out("m.exr"));
    ASSERT_NE(exr.find(c.layer), nullptr) << c.method_args;
    std::ifstream csv(out("m.csv"));
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "method,seconds,primary_rays,relmse,rmse,psnr,ssim");
    int rows = 0;
    std::string last;
    while (std::getline(csv, line)) {
      ++rows;
      last = line;
      EXPECT_EQ(std::count(line.begin(), line.end(), ','), 6) << line;
    }
    EXPECT_GE(rows, c.rows) << c.method_args;
    std::stringstream ss(last);
    std::string method, seconds, rays;
    std::getline(ss, method, ',');
    std::getline(ss, seconds, ',');
    std::getline(ss, rays, ',');
    EXPECT_EQ(method, std::get<std::string>(exr.attributes.at("method")));
    EXPECT_EQ(std::stod(rays), std::get<double>(exr.attributes.at("primaryRays")));
  }
}

TEST_F(CommandLine, CompareDocumentsItsFlagsAndRefusesBadOnes) {
  const CliRun help = run_fdof("compare --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* flag : {"--methods", "--time-budget", "--reference", "--reference-spp", "--cache-dir", "--seed", "--bounces",
                           "--outfile", "--focus", "--width"})
    EXPECT_NE(help.output.find(flag), std::string::npos) << flag;
  const CliRun usage = run_fdof("--help");
  for (const char* m : {"compare", "adaptive-lens", "blur", "fourier", "stratified"})
    EXPECT_NE(usage.output.find(m), std::string::npos) << m;
  for (const std::string& bad : {std::string("--methods blur,blur"), std::string("--methods ''"), std::string("--time-budget 0"),
                                 std::string("--reference-spp 0")}) {
    const CliRun r = run_fdof("compare " + scene + " --width 16 --height 12 " + bad + " -o " + out("cmp"));
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_NE(r.output.find(bad.substr(0, bad.find(' '))), std::string::npos) << bad << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(out("cmp")));
  EXPECT_EQ(run_fdof("compare " + scene + " --width 16 --height 12").exit_code, 2);  // no -o
}

}  // namespace

#include "app/cli/options.h"

// A mistyped flag or command is answered with the one most likely meant: one or two letters
// wrong, missing, extra or swapped; nothing where none is that close or two are.
TEST(Options, AMistypedNameGetsTheNearestOne) {
  using fdof::cli::closest_name;
  const std::vector<std::string> flags = {"--fstop", "--focus", "--width", "--height", "--spp", "--seed", "--grid"};
  EXPECT_EQ(closest_name("--fstpo", flags), "--fstop");   // a swap
  EXPECT_EQ(closest_name("--widht", flags), "--width");
  EXPECT_EQ(closest_name("--focs", flags), "--focus");    // a letter missing
  EXPECT_EQ(closest_name("--heigth", flags), "--height");
  EXPECT_EQ(closest_name("--bogus", flags), "");          // nothing near
  EXPECT_EQ(closest_name("--sed", flags), "--seed");
  EXPECT_EQ(closest_name("--spd", flags), "--spp");
  EXPECT_EQ(closest_name("--bat", {"--bar", "--baz"}), "");  // two alike near: no guess
  EXPECT_EQ(closest_name("rendr", {"render", "info", "analyze", "validate", "compare"}), "render");
  EXPECT_EQ(closest_name("", flags), "");
  EXPECT_EQ(closest_name(std::string(1000, 'x'), flags), "");
  // Through the real binary.
  const fdof::testing::CliRun r = fdof::testing::run_fdof("render scene.gltf --fstpo 2 -o x.exr");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--fstpo: unknown flag for 'fdof render' (did you mean --fstop?"), std::string::npos) << r.output;
  const fdof::testing::CliRun c = fdof::testing::run_fdof("rendr scene.gltf");
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.output.find("did you mean render?"), std::string::npos) << c.output;
}
