#pragma once
#include <string>
#include <vector>

namespace fdof {
struct AnalysisMaps;
}

namespace fdof::cli {

class OutputFiles;

// One false-colour PNG per map beside the EXR (maps.exr -> maps.bandwidth.png, ...).
// Written through `outputs`, with the command's other files.
void write_analysis_pngs(const std::string& exr_path, const AnalysisMaps& maps, OutputFiles& outputs);
// The paths write_analysis_pngs writes.
std::vector<std::string> analysis_png_paths(const std::string& exr_path);

// Each returns the process exit code; InputError propagates to main (exit code 2).
int run_render(const std::vector<std::string>& args);
int run_info(const std::vector<std::string>& args);
int run_analyze(const std::vector<std::string>& args);

// Runs a command by name with its arguments, mapping errors to exit codes and messages on stderr.
int run_command_line(const std::vector<std::string>& argv);

}  // namespace fdof::cli
