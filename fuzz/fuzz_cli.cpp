// libFuzzer target: the command line's option parsing only (app/cli/options.h), never a
// render or a file. The input is split at NUL and newline bytes into words: the first word
// picks the command (render, analyze, compare, info; anything else is tried as render), the
// rest are its arguments. Only InputError may escape the parser.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "app/cli/options.h"
#include "core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> words(1);
  for (size_t i = 0; i < size; ++i) {
    const char c = char(data[i]);
    if (c == '\0' || c == '\n') {
      words.emplace_back();
    } else {
      words.back() += c;
    }
  }
  const std::string command = words.front();
  const std::vector<std::string> args(words.begin() + 1, words.end());
  using namespace fdof::cli;
  try {
    if (command == "analyze") {
      (void)parse_analyze_options(parse_flags(command, args, analyze_flags()));
    } else if (command == "compare") {
      (void)parse_compare_options(parse_flags(command, args, compare_flags()));
    } else if (command == "info") {
      (void)parse_camera_settings(parse_flags(command, args, info_flags()));
    } else {
      (void)parse_render_options(parse_flags("render", args, render_flags()));
    }
  } catch (const fdof::InputError&) {
  }
  return 0;
}
