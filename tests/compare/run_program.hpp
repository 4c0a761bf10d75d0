// Running the siloflow program from a test: its exit status and everything it printed.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

namespace silo::testing {

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Invocation {
  int status = -1;     // the exit code, -1 when it did not exit normally
  std::string output;  // stdout and stderr together
};

// COMMAND (shell syntax), its output collected in LOG.
inline Invocation run_command(const std::string& command, const std::filesystem::path& log) {
  const std::string cmd = command + " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(log)};
}

// build/<preset>/bin/siloflow ARGS (shell syntax), its output collected in LOG.
inline Invocation siloflow(const std::string& args, const std::filesystem::path& log) {
  return run_command(std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow " + args, log);
}

}  // namespace silo::testing
