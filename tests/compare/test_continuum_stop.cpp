// SIGTERM to a running continuum command (compare/app/main.cpp's request_stop, the solvers'
// SolverConfig::stop): `siloflow continuum` on a tiny silo whose steady solve cannot converge
// (picard_tolerance 1e-300: it would iterate to the solver's limit of 600 iterations) is stopped
// once its progress shows it iterating, exits with 130 and one "interrupted:" line, and writes no
// output; `siloflow calibrate --target discharge` stopped after its first cached solve exits with
// 130 (not 1: the stop is no failed solve), writes no discharge.json, and the same command resumes
// from the cached solves.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/compare/run_program.hpp"
#include "tests/compare/synthetic_discharge.hpp"

namespace fs = std::filesystem;
using silo::testing::read;
using silo::testing::siloflow;

namespace {

const fs::path kRoot = fs::temp_directory_path() / ("siloflow_continuum_stop_test_" + std::to_string(::getpid()));

// build/<preset>/bin/siloflow ARGS in a child process, stdout and stderr into LOG.
pid_t start_siloflow(const std::vector<std::string>& args, const fs::path& log) {
  const std::string program = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow";
  std::vector<std::string> argv_s{program};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) ::_exit(127);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(program.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until `ready` holds (polled every 10 ms) or the child ended or `limit` passed.
template <class Ready>
bool wait_for(pid_t pid, Ready ready, std::chrono::seconds limit = std::chrono::seconds(60)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;  // (reaped: the caller sees -1 below)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The child's exit code; -1 if it was killed by a signal; -2 if it had to be killed after `limit`.
int exit_code(pid_t pid, std::chrono::seconds limit = std::chrono::seconds(60)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (r < 0) return -3;  // already reaped by wait_for: it ended before the signal
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -2;
}

void write_tiny_case(const fs::path& file, const std::string& extra) {
  std::ofstream(file) << "[silo]\nwidth = 16.0\norifice = 6.0\nfill_height = 10.0\n"
                      << "[continuum]\ncell_size = 0.5\n" << extra;
}

class ContinuumStop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { fs::create_directories(kRoot); }
  static void TearDownTestSuite() { fs::remove_all(kRoot); }
};

TEST_F(ContinuumStop, SigtermStopsTheSolveWithExit130AndWritesNothing) {
  const fs::path dir = kRoot / "continuum";
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_tiny_case(dir / "case.toml", "grid_error = false\npicard_tolerance = 1e-300\n");
  const fs::path log = dir / "run.log";
  const pid_t pid = start_siloflow({"continuum", (dir / "case.toml").string(), "--out", (dir / "out").string()}, log);
  ASSERT_GT(pid, 0);
  // Iterating: its first progress line ("continuum steady iteration    1 ...") is out.
  const bool iterating = wait_for(pid, [&] { return read(log).find("continuum steady iteration") != std::string::npos; });
  ASSERT_TRUE(iterating) << read(log);
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const int code = exit_code(pid);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string out = read(log);
  EXPECT_EQ(code, 130) << out;
  // Stopped at its next iteration, not at the 600th (each takes milliseconds here).
  EXPECT_LT(seconds, 20.0) << out;
  EXPECT_NE(out.find("interrupted: the continuum solve (32 x 20 cells of size 0.5) was stopped at steady iteration "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("; nothing was written to " + (dir / "out" / "continuum").string() +
                     " (a solve writes its outputs once it is finished); the same command solves it again"),
            std::string::npos)
      << out;
  // One line: the message and nothing after it.
  EXPECT_EQ(out.find('\n', out.find("interrupted: ")), out.size() - 1) << out;
  EXPECT_EQ(("\n" + out).find("\nerror: "), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "out" / "continuum" / "summary.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "continuum" / "fields.h5"));
  EXPECT_FALSE(fs::exists(dir / "out" / "case.toml"));
  EXPECT_FALSE(fs::exists(dir / "out" / ".siloflow.lock"));  // the lock is released on the way out
}

std::size_t cached_solves(const fs::path& solves) {
  std::size_t n = 0;
  if (fs::is_directory(solves))
    for (const auto& e : fs::directory_iterator(solves)) n += e.path().extension() == ".json";
  return n;
}

TEST_F(ContinuumStop, AStoppedDischargeCalibrationExitsWith130AndTheSameCommandResumes) {
  const fs::path dir =
      silo::testing::make_synthetic_discharge(kRoot / "calibrate", "mu_of_I", "rheology.mu_2", 0.75, {4, 6});
  std::ofstream(dir / "start.toml") << "[rheology]\nmu_2 = 0.6\n";
  const std::vector<std::string> args{"calibrate", dir.string(), "--target", "discharge", "--model", "mu_of_I",
                                      "--free", "rheology.mu_2", "--start", (dir / "start.toml").string()};
  const fs::path solves = dir / "calibration" / "mu_of_I" / "solves";
  const pid_t pid = start_siloflow(args, dir / "stopped.log");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for(pid, [&] { return cached_solves(solves) > 0; })) << read(dir / "stopped.log");
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  const int code = exit_code(pid);
  const std::string out = read(dir / "stopped.log");
  EXPECT_EQ(code, 130) << out;
  EXPECT_NE(out.find("interrupted: "), std::string::npos) << out;
  EXPECT_NE(out.find("; the finished solves are cached in " + solves.string() + "; the same command resumes"),
            std::string::npos)
      << out;
  EXPECT_EQ(out.find("cannot fit"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "calibration" / "mu_of_I" / "discharge.json"));
  const std::size_t kept = cached_solves(solves);
  ASSERT_GT(kept, 0u);

  const auto again = siloflow("calibrate '" + dir.string() + "' --target discharge --model mu_of_I --free rheology.mu_2 "
                              "--start '" + (dir / "start.toml").string() + "'",
                              dir / "resumed.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find(std::to_string(kept) + " cached solve(s) in " + solves.string()), std::string::npos)
      << again.output;
  EXPECT_TRUE(fs::exists(dir / "calibration" / "mu_of_I" / "discharge.json"));
}

}  // namespace
