#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "core/made_files.h"
#include "core/memory.h"

int main(int argc, char** argv) {
  fdof::use_transparent_huge_pages(argv);
  fdof::keep_freed_memory_for_reuse();
  fdof::remove_made_files_on_signals();
  const std::vector<std::string> args(argv, argv + argc);
  return fdof::cli::run_command_line(args);
}
