#pragma once
// Runs the `slung` program (SLUNG_CLI) with arguments through the shell, standard error merged
// into the captured output. Shared by the CLI and contract tests.
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace slung::test {

struct CliRun {
  int code;  // exit status; -1 when killed by a signal
  std::string output;
  double seconds;  // wall time
};

inline CliRun run_cli(const std::string& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string cmd = std::string(SLUNG_CLI) + " " + args + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, s};
}

}  // namespace slung::test
