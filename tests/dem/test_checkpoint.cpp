// Checkpoint/resume identity (issue 3): a run interrupted and resumed, twice, gives exactly the
// result of an uninterrupted run of the same binary.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "compare/case/case_file.hpp"
#include "dem/discharge_run.hpp"
#include "dem_test_support.hpp"

namespace silo::dem {
namespace {

using silo::dem::testing::expect_identical_runs;
using silo::dem::testing::small_discharge_case;

TEST(Checkpoint, InterruptedAndResumedRunIsIdenticalToAnUninterruptedOne) {
  const Case c = small_discharge_case();
  const auto dir = std::filesystem::temp_directory_path() / "siloflow_checkpoint_test";
  std::filesystem::remove_all(dir);
  const auto file = dir / "run.ckpt";

  const RunResult reference = run_discharge(c, 0, nullptr);

  // Stop while settling, again in the transient, and again in the steady window.
  const double stop_times[] = {3.0, reference.window_start - 2.0, reference.window_start + 3.0};
  RunControl control{file, false, 0, nullptr};
  bool interrupted = false;
  int interruptions = 0;
  RunResult resumed;
  for (double stop_time : stop_times) {
    control.stop_at_time = stop_time;
    try {
      resumed = run_discharge(c, 0, nullptr, control);
      interrupted = false;
      break;
    } catch (const Interrupted&) {
      interrupted = true;
      ++interruptions;
      ASSERT_TRUE(std::filesystem::exists(file));
    }
    control.resume = true;
  }
  if (interrupted) {
    control.stop_at_time = std::numeric_limits<double>::infinity();
    resumed = run_discharge(c, 0, nullptr, control);
  }
  EXPECT_EQ(interruptions, 3);
  expect_identical_runs(resumed, reference);
  std::filesystem::remove_all(dir);
}

TEST(Checkpoint, ACheckpointOfAnotherCaseIsRefused) {
  Case c = small_discharge_case();
  const auto dir = std::filesystem::temp_directory_path() / "siloflow_checkpoint_mismatch";
  std::filesystem::remove_all(dir);
  RunControl control{dir / "run.ckpt", false, 0, nullptr, 1.0};
  EXPECT_THROW(run_discharge(c, 0, nullptr, control), Interrupted);
  c.silo.orifice = 9;
  control.resume = true;
  EXPECT_THROW(run_discharge(c, 0, nullptr, control), CaseError);
  std::filesystem::remove_all(dir);
}

// Reads a whole file, and writes one, as bytes.
std::string file_bytes(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}
void write_bytes(const std::filesystem::path& f, const std::string& bytes) {
  std::ofstream(f, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(Checkpoint, AnotherVersionsOrADamagedCheckpointIsRefusedNamingTheFile) {
  // A checkpoint written by another format version (the run records changed size: format 3 added
  // the wall mobilisation sums) is named as such; a truncated one is named as damaged. Neither
  // is read into a run.
  const Case c = small_discharge_case();
  const auto dir = std::filesystem::temp_directory_path() / "siloflow_checkpoint_version";
  std::filesystem::remove_all(dir);
  const auto file = dir / "run.ckpt";
  RunControl control{file, false, 0, nullptr, 1.0};
  EXPECT_THROW(run_discharge(c, 0, nullptr, control), Interrupted);
  const std::string good = file_bytes(file);
  const std::string magic = "SILOFLOW-DEM-CHECKPOINT-3";
  const auto at = good.find(magic);
  ASSERT_NE(at, std::string::npos);
  std::string older = good;
  older[at + magic.size() - 1] = '2';
  write_bytes(file, older);
  control.resume = true;
  try {
    run_discharge(c, 0, nullptr, control);
    ADD_FAILURE() << "a checkpoint of format 2 was read";
  } catch (const CaseError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.string()), std::string::npos) << what;
    EXPECT_NE(what.find("another siloflow version (format 2, this build reads 3)"), std::string::npos) << what;
  }
  write_bytes(file, good.substr(0, good.size() / 2));
  try {
    run_discharge(c, 0, nullptr, control);
    ADD_FAILURE() << "a truncated checkpoint was read";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace silo::dem
