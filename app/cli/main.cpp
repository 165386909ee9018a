#include <string>
#include <vector>

#include "app/cli/commands.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  return fdof::cli::run_command_line(args);
}
