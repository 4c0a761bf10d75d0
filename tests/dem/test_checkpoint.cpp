// Checkpoint/resume identity (issue 3): a run interrupted and resumed, twice, gives exactly the
// result of an uninterrupted run of the same binary.
#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace silo::dem
