// A command stopped by SIGINT/SIGTERM (siloflow's request_stop sets a stop flag that the long
// loops poll: the DEM's discharge runs, the continuum solvers' iterations). Exit code 130. The
// message says what was stopped and what is kept, in one line (main prints "interrupted: " and
// it); whoever knows more on the way up (a command: which directory is unchanged, what a rerun
// does) rethrows it with that added. silo::dem::Interrupted (dem/discharge_run.hpp), the DEM's
// stop after checkpointing its runs, derives from it: main adds the resume hint to that one.
#pragma once

#include <atomic>
#include <stdexcept>
#include <string>

namespace silo {

class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether the stop flag is set; null means never (a caller without signal handling).
inline bool stop_requested(const std::atomic<bool>* stop) { return stop && stop->load(); }

}  // namespace silo
