// Which MPI rank runs which DEM run of a sweep, and how long that takes.
//
// A sweep's DEM work is its (point, run) pairs: the runs of one point are independent (each is
// deterministic in its seed), so any rank may run any of them; the point's ensemble is assembled
// afterwards from the runs' files (dem/dem_run.hpp, ensemble_of_finished_runs). Spreading pairs
// rather than points keeps every rank busy when ranks outnumber points (the paper's Beverloo sweep:
// 6 points x 50 runs).
//
// The assignment is largest first (LPT, Graham 1969: within 4/3 of the best makespan): the pairs
// sorted by cost, largest first (ties keep the sweep's point order, then the run order), each
// dealt to the rank with the least total cost so far (ties: the lowest rank). It is a pure function
// of the pairs, so every rank computes the same assignment without talking to the others.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace silo {

// The cost of one particle-step of the DEM on one core, in seconds: `siloflow bench`'s paper case
// (N = 10920, H = 250, D = 14, every measurement of a run switched on) at 15.0 ns per particle-step
// of CPU, the slower of the quiet measurements of 2026-12-25 (docs/performance.md, "The pair kernel
// on grain records"). It prices every point; above ~1e5 grains a particle-step costs ~1.5x more
// (the bench's wide silo), which this leaves out. Update it here when `siloflow bench` measures
// the kernel faster.
inline constexpr double kSecondsPerParticleStep = 15.0e-9;

// One DEM run of a sweep point, with its cost in particle-steps.
struct SweepRunTask {
  std::size_t point = 0;  // index into the sweep's points
  std::int64_t run = 0;   // run index within the point's ensemble
  double cost = 0;        // particle-steps
};

// The cost of one run in particle-steps: its grains for its whole simulated time (the settle cap,
// the transient and the averaging window: an upper bound, since settling may end early), each
// time step of dt. The grain count stays constant through the discharge (grains are reinserted).
double run_particle_steps(double grains, double simulated_time, double dt);

struct SweepAssignment {
  std::vector<std::vector<SweepRunTask>> ranks;  // each rank's runs, largest first
  std::vector<double> load;                      // each rank's total cost [particle-steps]
};

// The pairs sorted largest first (stable), in place: the order in which a rank's threads take them.
void sort_largest_first(std::vector<SweepRunTask>& tasks);

// `tasks` spread over `ranks` ranks, largest first (see above). ranks >= 1.
SweepAssignment assign_largest_first(std::vector<SweepRunTask> tasks, int ranks);

// When the last of `tasks` ends, in particle-steps from the start, if `threads` threads take them
// in the given order, each task to the thread that is free first (as the sweep's worker threads
// do). threads >= 1.
double finish_time(const std::vector<SweepRunTask>& tasks, int threads);

// The expected makespan of an assignment [particle-steps]: its latest rank's finish_time.
struct Makespan {
  double cost = 0;  // particle-steps on the latest rank
  int rank = 0;     // that rank
};
Makespan makespan(const SweepAssignment& a, int threads);

}  // namespace silo
