// Commands of the siloflow program that live outside main.cpp (sweep_command.cpp).
#pragma once

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

namespace siloapp {

struct SweepArgs {
  std::string file, out;
  std::vector<std::string> overrides;  // --set, applied to every point after the sweep's own set
  int jobs = 1;                        // points at once on this process (each DEM single-threaded)
  bool report = true;
  bool dry_run = false;                // validate and list the points, run nothing, write nothing
};

struct Session {
  int rank = 0, size = 1;   // MPI (size 1 without mpirun)
  bool mpi = false;         // MPI initialised by us
  const std::atomic<bool>* stop = nullptr;
  int* petsc_argc = nullptr;
  char*** petsc_argv = nullptr;
};

// `siloflow sweep`: runs the points not yet done, then (rank 0) fits, sweep.json and the report.
// Returns the exit code; throws silo::CaseError for invalid input (before anything is written).
int cmd_sweep(const SweepArgs& a, const Session& s);

// /usr/bin/python3 compare/report/report.py DIR; the script's exit status (1 if it did not run).
int run_report(const std::filesystem::path& dir);

}  // namespace siloapp
