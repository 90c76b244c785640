// Running a command line from a test: what it printed on stdout (append 2>&1 to the command to have stderr
// too) and its exit code (-1 when it did not exit normally). For tests that drive the `graspflow` program.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace gf::test {

struct ShellResult {
  int code;
  std::string out;
};

inline ShellResult run_shell(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed: " + cmd};
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace gf::test
