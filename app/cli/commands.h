#pragma once
#include <string>
#include <vector>

namespace fdof::cli {

// Each returns the process exit code; InputError propagates to main (exit code 2).
int run_render(const std::vector<std::string>& args);
int run_info(const std::vector<std::string>& args);

// Runs a command by name with its arguments, mapping errors to exit codes and messages on stderr.
int run_command_line(const std::vector<std::string>& argv);

}  // namespace fdof::cli
