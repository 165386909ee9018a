// Runs the `fdof` command line built beside the tests (FDOF_CLI_PATH), for tests of what a user
// meets: the exit code and everything printed.
#pragma once
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace fdof::testing {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// `env`: arguments of env(1) put before the command ("NAME=value", "-u NAME"), none by default.
inline CliRun run_fdof(const std::string& args, const std::string& env = "") {
  const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(FDOF_CLI_PATH) + " " + args + " 2>&1";
  CliRun r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace fdof::testing
