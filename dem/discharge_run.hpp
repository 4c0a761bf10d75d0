// One run of the continuous-discharge experiment: fill, settle with the orifice closed until the
// kinetic energy has decayed, open, let the transient pass, then measure over the steady window.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "compare/case/case.hpp"
#include "compare/io/interrupted.hpp"
#include "compare/io/progress.hpp"
#include "dem/coarse_graining.hpp"
#include "dem/silo_system.hpp"

namespace silo::dem {

struct RunResult {
  std::int64_t run_index = 0;
  std::uint64_t seed = 0;
  std::int64_t n_particles = 0;
  double phi0 = 0;                 // settled packing fraction in the interior (before opening)
  double settled_height = 0;       // pile top after settling [d]
  double settle_time_used = 0;     // [sqrt(d/g)]
  bool settled = false;            // kinetic energy fell below settle_energy within settle_time
  // Mean flow rate over the steady window [t1, t2] = mass through y = 0 / (t2 - t1), in
  // rho g^1/2 d^3/2; standard error from the means of non-overlapping blocks of block_time.
  double mass_flow_rate = 0, mass_flow_rate_stderr = 0;
  double window_start = 0, window_end = 0;
  std::vector<double> block_rates;
  double drift_z = 0;              // (second-half mean - first-half mean) / combined stderr
  std::vector<double> sample_time, sample_outflow_rate;  // per sample interval
  // Coarse-graining sums of the steady window, one per block of block_time (the last block may
  // hold fewer snapshots); their total is the run's contribution to the ensemble fields.
  std::vector<CoarseSums> field_blocks;
  std::int64_t steps = 0, discharge_steps = 0, reinserted = 0, neighbor_builds = 0;
  double wall_seconds = 0, discharge_wall_seconds = 0;
  std::vector<std::string> warnings;
};

std::uint64_t run_seed(std::int64_t base_seed, std::int64_t run_index);

// Area fraction of grains inside the box [x0, x1] x [y0, y1], disks cut by the box edges counted
// by their part inside (exact except where a disk straddles a box corner).
double packing_fraction_in_box(const Particles& p, double x0, double x1, double y0, double y1);

// Checkpointing of a run: the file to write (empty: none), whether to resume from it when it
// exists, the wall-clock interval between checkpoints (0: only when stopped), and a stop flag
// (set by SIGINT/SIGTERM) after which the run writes its checkpoint and throws Interrupted.
// stop_at_time stops the same way once the simulation time reaches it (drivers and tests).
struct RunControl {
  std::filesystem::path checkpoint;
  bool resume = false;
  double checkpoint_interval = 0;
  const std::atomic<bool>* stop = nullptr;
  double stop_at_time = std::numeric_limits<double>::infinity();
  // Threads of this one run (SiloSystem::set_threads): the result is the same bit for bit.
  int threads = 1;
};

// The run was stopped and its checkpoint written (continue with --resume). A silo::Interrupted
// (compare/io/interrupted.hpp), so that a command catching any stop catches this one too.
class Interrupted : public silo::Interrupted {
 public:
  using silo::Interrupted::Interrupted;
};

RunResult run_discharge(const Case& c, std::int64_t run_index, Progress* progress,
                        const RunControl& control = {});

void save_run(ArchiveWriter& w, const RunResult& r);
RunResult load_run(ArchiveReader& r);

// Settles a freshly filled system with the orifice closed (shared by runs and the benchmark).
// Returns the time used; `settled` tells whether the energy criterion was met.
double settle(SiloSystem& s, const Case& c, bool& settled, Progress* progress,
              const std::string& task);

}  // namespace silo::dem
