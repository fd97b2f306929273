// Helpers shared by the test files.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <functional>
#include <string>

#include "dexpbd/core/error.hpp"

namespace dexpbd::test {

/// The InputError message of f(), or "" when it does not throw.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct CommandRun {
  int exit_code = -1;
  std::string output;  // stdout + stderr
};

/// Runs `command` through the shell (stderr merged into stdout).
inline CommandRun run_command(const std::string& command) {
  CommandRun r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) r.output += buffer.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

#ifdef DEXPBD_BINARY
/// Runs the dexpbd command with `args`.
inline CommandRun run_dexpbd(const std::string& args) {
  return run_command(std::string(DEXPBD_BINARY) + " " + args);
}
#endif

}  // namespace dexpbd::test
