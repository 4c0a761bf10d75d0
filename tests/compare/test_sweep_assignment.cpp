// The largest-first assignment of a sweep's DEM runs to MPI ranks (compare/sweep/sweep_assignment.hpp)
// against hand-dealt cases: largest first to the least loaded rank, ties to the lowest rank and in
// the sweep's order, every run once; the threads' finish time and the makespan; the paper's
// Beverloo sweep (6 points x 50 runs) keeps 64 ranks busy where point k on rank k % P kept 6.
#include <gtest/gtest.h>

#include <set>
#include <utility>

#include "compare/sweep/sweep_assignment.hpp"

namespace silo {
namespace {

// `runs` runs of each point, point k's runs costing costs[k].
std::vector<SweepRunTask> runs_of(const std::vector<double>& costs, std::int64_t runs) {
  std::vector<SweepRunTask> tasks;
  for (std::size_t k = 0; k < costs.size(); ++k)
    for (std::int64_t r = 0; r < runs; ++r) tasks.push_back({k, r, costs[k]});
  return tasks;
}

std::vector<std::pair<std::size_t, std::int64_t>> pairs(const std::vector<SweepRunTask>& tasks) {
  std::vector<std::pair<std::size_t, std::int64_t>> out;
  for (const auto& t : tasks) out.emplace_back(t.point, t.run);
  return out;
}

using Pairs = std::vector<std::pair<std::size_t, std::int64_t>>;

TEST(SweepAssignment, LargestFirstToTheLeastLoadedRank) {
  // Point 0's runs cost 10, point 1's 4 (listed smallest first: the order must not matter).
  std::vector<SweepRunTask> tasks = runs_of({4, 10}, 3);
  const SweepAssignment a = assign_largest_first(tasks, 2);
  // 10 -> r0, 10 -> r1, 10 -> r0 (a tie: the lowest rank), then every 4 to r1 (14, 18, 22): r1
  // stays below r0's 20 until the last.
  EXPECT_EQ(pairs(a.ranks[0]), (Pairs{{1, 0}, {1, 2}}));
  EXPECT_EQ(pairs(a.ranks[1]), (Pairs{{1, 1}, {0, 0}, {0, 1}, {0, 2}}));
  EXPECT_EQ(a.load, (std::vector<double>{20, 22}));
  const Makespan m = makespan(a, 1);
  EXPECT_EQ(m.cost, 22);
  EXPECT_EQ(m.rank, 1);
}

TEST(SweepAssignment, EqualCostsAreDealtInTheSweepsOrder) {
  const SweepAssignment a = assign_largest_first(runs_of({1, 1, 1}, 3), 4);
  EXPECT_EQ(pairs(a.ranks[0]), (Pairs{{0, 0}, {1, 1}, {2, 2}}));
  EXPECT_EQ(pairs(a.ranks[1]), (Pairs{{0, 1}, {1, 2}}));
  EXPECT_EQ(pairs(a.ranks[2]), (Pairs{{0, 2}, {2, 0}}));
  EXPECT_EQ(pairs(a.ranks[3]), (Pairs{{1, 0}, {2, 1}}));
}

TEST(SweepAssignment, EveryRunOnceAndIdleRanksEmpty) {
  std::vector<SweepRunTask> tasks = runs_of({5, 3, 8}, 2);
  const SweepAssignment a = assign_largest_first(tasks, 10);
  ASSERT_EQ(a.ranks.size(), 10u);
  std::set<std::pair<std::size_t, std::int64_t>> seen;
  for (const auto& rank : a.ranks)
    for (const auto& t : rank) EXPECT_TRUE(seen.insert({t.point, t.run}).second) << t.point << " " << t.run;
  EXPECT_EQ(seen.size(), tasks.size());
  for (std::size_t r = 6; r < 10; ++r) EXPECT_TRUE(a.ranks[r].empty()) << r;
  EXPECT_EQ(makespan(a, 1).cost, 8);  // one run each: the largest run
  EXPECT_TRUE(assign_largest_first({}, 3).ranks[2].empty());
}

TEST(SweepAssignment, GrahamsTightCaseEndsAtItsBound) {
  // Runs of 2, 2, 2, 3, 3 on 2 ranks: the best is 3+3 | 2+2+2 = 6; largest first deals
  // 3 | 3, 2 | 2, 2 = 7 | 5, Graham's bound (4/3 - 1/(3 ranks)) x 6 = 7 exactly.
  std::vector<SweepRunTask> tasks{{0, 0, 2}, {1, 0, 2}, {2, 0, 2}, {3, 0, 3}, {4, 0, 3}};
  const SweepAssignment a = assign_largest_first(tasks, 2);
  EXPECT_EQ(pairs(a.ranks[0]), (Pairs{{3, 0}, {0, 0}, {2, 0}}));
  EXPECT_EQ(pairs(a.ranks[1]), (Pairs{{4, 0}, {1, 0}}));
  EXPECT_EQ(makespan(a, 1).cost, 7);
  EXPECT_EQ(a.load[1], 5);
}

TEST(SweepAssignment, FinishTimeOfThreadsTakingRunsInOrder) {
  const std::vector<SweepRunTask> tasks{{0, 0, 5}, {0, 1, 3}, {0, 2, 3}, {0, 3, 2}};
  EXPECT_EQ(finish_time(tasks, 1), 13);
  // Two threads: 5 | 3, then 3 on the second (6), then 2 on the first (7).
  EXPECT_EQ(finish_time(tasks, 2), 7);
  EXPECT_EQ(finish_time(tasks, 8), 5);
  EXPECT_EQ(finish_time({}, 2), 0);
}

TEST(SweepAssignment, PaperBeverlooSweepFillsSixtyFourRanks) {
  // 6 orifices at H = 250 (10920 grains), 50 runs of at most 140 sqrt(d/g) at dt = 1e-4.
  const double run = run_particle_steps(10920, 140, 1e-4);
  EXPECT_DOUBLE_EQ(run, 10920 * 1.4e6);
  const SweepAssignment a = assign_largest_first(runs_of(std::vector<double>(6, run), 50), 64);
  for (std::size_t r = 0; r < 64; ++r) EXPECT_FALSE(a.ranks[r].empty()) << "rank " << r;
  // 300 runs on 64 ranks: 5 rounds, against 50 runs on each of 6 busy ranks by point.
  EXPECT_DOUBLE_EQ(makespan(a, 1).cost, 5 * run);
}

}  // namespace
}  // namespace silo
