// One run over several threads (issue 11 item 3; SiloSystem::set_threads, RunControl::threads):
// the threaded step computes every per-pair and per-grain value with the serial code in the serial
// order and reduces the drift over fixed chunks, so T threads give the serial trajectory, outflow
// and fields bit for bit. Tested for T = 2 and 3 (uneven ranges) on a discharging silo that
// rebuilds its list, parks and reinserts grains, and on whole runs (settling, discharge, fields).
// Also the fused steps of advance (each step does the next one's first half kick, drift and grain
// records while the chunk is in cache): the same trajectory as single steps, bit for bit, also on
// more threads than chunks.
#include <gtest/gtest.h>

#include <cmath>

#include "dem/discharge_run.hpp"
#include "dem/fill.hpp"
#include "dem_test_support.hpp"

namespace silo::dem {
namespace {

using silo::dem::testing::expect_identical_runs;
using silo::dem::testing::small_discharge_case;

void expect_same_state(const SiloSystem& a, const SiloSystem& b, const char* what) {
  const Particles &p = a.particles(), &q = b.particles();
  EXPECT_EQ(p.id, q.id) << what;
  EXPECT_EQ(p.x, q.x) << what;
  EXPECT_EQ(p.y, q.y) << what;
  EXPECT_EQ(p.vx, q.vx) << what;
  EXPECT_EQ(p.vy, q.vy) << what;
  EXPECT_EQ(p.omega, q.omega) << what;
  EXPECT_EQ(p.fx, q.fx) << what;
  EXPECT_EQ(p.fy, q.fy) << what;
  EXPECT_EQ(p.torque, q.torque) << what;
  EXPECT_EQ(a.steps(), b.steps()) << what;
  EXPECT_EQ(a.reinserted(), b.reinserted()) << what;
  EXPECT_EQ(a.neighbors().builds, b.neighbors().builds) << what;
  EXPECT_EQ(a.wall_loads().base_fy, b.wall_loads().base_fy) << what;
  EXPECT_EQ(a.wall_loads().side_fy, b.wall_loads().side_fy) << what;
}

TEST(ThreadsPerRun, ADischargingSiloFollowsTheSerialTrajectoryBitForBit) {
  Case c = small_discharge_case();
  c.silo.fill_height = 30;  // ~650 grains: three drift chunks
  const std::uint64_t seed = run_seed(c.dem.seed, 0);
  SiloSystem start(c, loose_fill(c, seed), seed);
  bool settled = false;
  settle(start, c, settled, nullptr, "settle");
  start.open_orifice();
  ASSERT_GT(start.particles().size(), 2 * SiloSystem::kDriftChunk)
      << "the silo must span more than two drift chunks, so that every thread gets one";
  SiloSystem serial = start, two = start, three = start;
  two.set_threads(2);
  three.set_threads(3);
  ASSERT_EQ(three.threads(), 3);
  // The settling's outflow (none: the orifice was shut) is left out of the comparison below.
  for (SiloSystem* sys : {&serial, &two, &three}) (void)sys->take_outflow_mass();
  // 3 sqrt(d/g) of discharge: grains leave, are parked and reinserted; the list is rebuilt.
  serial.advance(3.0);
  two.advance(3.0);
  three.advance(3.0);
  EXPECT_GT(serial.reinserted(), start.reinserted()) << "no grain left the silo: the test does not exercise parking";
  EXPECT_GT(serial.neighbors().builds, start.neighbors().builds + 5);
  const double out1 = serial.take_outflow_mass(), out2 = two.take_outflow_mass(), out3 = three.take_outflow_mass();
  EXPECT_GT(out1, 0);
  EXPECT_EQ(out2, out1);
  EXPECT_EQ(out3, out1);
  expect_same_state(serial, two, "2 threads");
  expect_same_state(serial, three, "3 threads");
  // A recorded step (the coarse graining's contact records) too.
  serial.advance_and_record(0.01);
  three.advance_and_record(0.01);
  ASSERT_EQ(serial.pair_contacts().size(), three.pair_contacts().size());
  for (std::size_t k = 0; k < serial.pair_contacts().size(); ++k) {
    EXPECT_EQ(serial.pair_contacts()[k].fx, three.pair_contacts()[k].fx) << k;
    EXPECT_EQ(serial.pair_contacts()[k].fy, three.pair_contacts()[k].fy) << k;
  }
  EXPECT_EQ(serial.wall_contacts().size(), three.wall_contacts().size());
}

TEST(FusedSteps, AdvanceFollowsTheTrajectoryOfSingleStepsBitForBit) {
  Case c = small_discharge_case();
  c.silo.fill_height = 30;  // ~650 grains: three chunks, the last one partial
  const std::uint64_t seed = run_seed(c.dem.seed, 1);
  SiloSystem start(c, loose_fill(c, seed), seed);
  bool settled = false;
  settle(start, c, settled, nullptr, "settle");
  start.open_orifice();
  (void)start.take_outflow_mass();
  ASSERT_LT(start.particles().size(), 4 * SiloSystem::kDriftChunk) << "4 threads must outnumber the chunks";
  SiloSystem single = start, fused = start, fused_threads = start;
  fused_threads.set_threads(4);  // more threads than chunks: one thread has no grains
  // 3 sqrt(d/g) of discharge (rebuilds, parking and reinsertion on fused steps), then a recorded
  // step that the previous step has opened.
  const auto steps = static_cast<std::int64_t>(std::llround(3.0 / single.dt()));
  for (std::int64_t k = 0; k < steps; ++k) single.step();
  fused.advance(3.0);
  fused_threads.advance(3.0);
  EXPECT_GT(single.reinserted(), start.reinserted()) << "no grain left the silo: parking is not exercised";
  EXPECT_GT(single.neighbors().builds, start.neighbors().builds + 5);
  const double out = single.take_outflow_mass();
  EXPECT_GT(out, 0);
  EXPECT_EQ(fused.take_outflow_mass(), out);
  EXPECT_EQ(fused_threads.take_outflow_mass(), out);
  expect_same_state(single, fused, "fused steps");
  expect_same_state(single, fused_threads, "fused steps on 4 threads");
  const auto record_steps = static_cast<std::int64_t>(std::llround(0.01 / single.dt()));
  for (std::int64_t k = 0; k + 1 < record_steps; ++k) single.step();
  single.advance_and_record(single.dt());  // one step, recorded, not opened by a fused one
  fused.advance_and_record(0.01);
  fused_threads.advance_and_record(0.01);
  expect_same_state(single, fused, "a recorded step after fused ones");
  expect_same_state(single, fused_threads, "a recorded step after fused ones on 4 threads");
  ASSERT_EQ(single.pair_contacts().size(), fused.pair_contacts().size());
  ASSERT_GT(single.pair_contacts().size(), 0u);
  for (std::size_t k = 0; k < single.pair_contacts().size(); ++k) {
    EXPECT_EQ(single.pair_contacts()[k].fx, fused.pair_contacts()[k].fx) << k;
    EXPECT_EQ(single.pair_contacts()[k].fy, fused.pair_contacts()[k].fy) << k;
  }
}

TEST(ThreadsPerRun, AWholeRunGivesTheSerialResultBitForBit) {
  const Case c = small_discharge_case();
  const RunResult reference = run_discharge(c, 0, nullptr);
  RunControl control;
  control.threads = 2;
  const RunResult threaded = run_discharge(c, 0, nullptr, control);
  EXPECT_EQ(threaded.settle_time_used, reference.settle_time_used);
  expect_identical_runs(threaded, reference);
}

}  // namespace
}  // namespace silo::dem
