// Command-line parsing for `fdof`: a table of flags per command drives both the parser and
// --help, so every flag is documented with its unit and default where it is declared.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/analysis.h"
#include "core/render.h"
#include "core/setup.h"

namespace fdof::cli {

struct FlagSpec {
  const char* name;        // "--spp"
  const char* value_name;  // "N", or nullptr for a switch
  const char* help;        // what it does, with its unit and default
};

struct ParsedArgs {
  std::string command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // flag -> value (last one wins)
  std::vector<std::string> switches;
  bool has(const std::string& flag) const;
  const std::string* value(const std::string& flag) const;
};

// The one of `names` a mistyped `word` most likely meant (one or two letters wrong, missing,
// extra or swapped, and fewer than a third of its letters), or "" where none is that close or
// two are equally close.
std::string closest_name(const std::string& word, const std::vector<std::string>& names);

// Throws InputError naming the flag: unknown flags (with the flag most likely meant), a missing
// value, a repeated positional.
ParsedArgs parse_flags(const std::string& command, const std::vector<std::string>& args,
                       const std::vector<FlagSpec>& flags);

// Typed getters: InputError(flag, value, why) when the value does not parse or is out of range.
std::optional<int> get_int(const ParsedArgs& a, const std::string& flag, long min, long max);
std::optional<double> get_double(const ParsedArgs& a, const std::string& flag);
std::optional<glm::vec2> get_pair(const ParsedArgs& a, const std::string& flag);
std::optional<uint64_t> get_u64(const ParsedArgs& a, const std::string& flag);

// The options of `fdof render`.
struct RenderOptions {
  std::string scene;
  std::string output;           // -o / --outfile
  CameraSettings camera;
  RenderParams params;
  std::string method = "stratified";
  bool png = false;
  bool quiet = false;
  std::string stats_path;       // --stats FILE.json
  std::string reference_path;   // --reference REF.exr
  std::string report_path;      // --report FILE.csv
  AnalysisParams analysis;      // fourier: grid, N_s, N_l, target error
  bool target_error_given = false;
  double time_budget = 0.0;     // fourier, adaptive-lens: seconds, 0 = none
  uint64_t ray_budget = 0;      // fourier, adaptive-lens: primary rays, 0 = none
  bool refinement = true;       // fourier: density floors where the samples disagree with the analysis
  bool neyman = true;           // fourier: the noise term's lens samples by Neyman's allocation
  int pilot_spp = 8;            // adaptive-lens: pilot samples per pixel
  int max_spp = 4096;           // adaptive-lens: samples per pixel at most
  int max_blur_radius = 64;     // blur: circle-of-confusion radius at most, pixels
};

// The options of `fdof compare`.
struct CompareOptions {
  std::string scene;
  std::string output_dir;        // -o DIR
  CameraSettings camera;
  std::vector<std::string> methods = {"stratified", "adaptive-lens", "blur", "fourier"};
  double time_budget = 5.0;      // seconds per method
  int bounces = 0;
  uint64_t seed = 0;
  int threads = 0;
  std::string reference_path;    // --reference REF.exr: no reference render
  int reference_spp = 4096;
  std::string cache_dir;         // empty: default_reference_cache_dir()
  bool no_cache = false;
  AnalysisParams analysis;       // fourier's analysis flags
  int pilot_spp = 8;             // adaptive-lens
  int max_blur_radius = 64;      // blur
  bool quiet = false;
  bool plots = true;
};

// The options of `fdof analyze`.
struct AnalyzeOptions {
  std::string scene;
  std::string output;
  CameraSettings camera;
  AnalysisParams params;
  bool png = false;
  bool quiet = false;
  std::string stats_path;
};

// The analysis flags shared by analyze, render --method fourier and validate.
const std::vector<FlagSpec>& analysis_flags();
AnalysisParams parse_analysis_params(const ParsedArgs& a);
const std::vector<FlagSpec>& analyze_flags();
AnalyzeOptions parse_analyze_options(const ParsedArgs& a);

const std::vector<FlagSpec>& camera_flags();
const std::vector<FlagSpec>& render_flags();
const std::vector<FlagSpec>& info_flags();
const std::vector<FlagSpec>& compare_flags();
CompareOptions parse_compare_options(const ParsedArgs& a);

CameraSettings parse_camera_settings(const ParsedArgs& a);
RenderOptions parse_render_options(const ParsedArgs& a);

std::string usage();  // the top-level help
std::string version_text();  // fdof --version: the release, its instruction set and the libraries' versions
std::string command_help(const std::string& command, const std::string& synopsis, const std::vector<FlagSpec>& flags);

}  // namespace fdof::cli
