// Commands of the siloflow program that live outside main.cpp (sweep_command.cpp).
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "compare/calibration/calibration.hpp"
#include "compare/io/output_lock.hpp"

namespace siloapp {

// --target and --model of run and sweep --calibrated (model_calibration.hpp).
struct CalibrationChoice {
  std::string target, model;             // both empty: the old mu(I) cell fit into DIR/calibration/
  const CLI::Option* min_I = nullptr;    // --calibration-min-I, given or not
  bool legacy() const { return target.empty() && model.empty(); }
};

struct SweepArgs {
  std::string file, out;
  std::vector<std::string> overrides;  // --set, applied to every point after the sweep's own set
  int jobs = 1;                        // DEM runs at once on this process (threads of one rank)
  int threads_per_run = 1;             // threads inside each of those runs (--threads-per-run)
  bool report = true;
  bool dry_run = false;                // validate and list the points, run nothing, write nothing
  int dry_run_ranks = 0;               // -np P: the ranks the dry run spreads the DEM runs over
  const CLI::Option* ranks_option = nullptr;  // -np, given or not (it needs --dry-run)
  bool calibrated = false;             // also the DEM-calibrated continuum (or the sweep file's key)
  silo::CalibrationOptions calibration;  // its cell selection
  CalibrationChoice choice;              // which calibration (--target, --model)
};

struct Session {
  int rank = 0, size = 1;   // MPI (size 1 without mpirun)
  bool mpi = false;         // MPI initialised by us
  const std::atomic<bool>* stop = nullptr;
  int* petsc_argc = nullptr;
  char*** petsc_argv = nullptr;
  std::string command;      // the command line, recorded in the output directory's lock
};

// `siloflow calibrate DIR --target discharge` (calibrate_discharge_command.cpp).
struct DischargeArgs {
  std::string dir, model;                  // model empty: the points' rheology.model
  std::vector<std::string> targets, free;  // comma-separated lists allowed
  std::vector<std::string> bounds;         // KEY=LO:HI
  std::string start = "cells";             // "cells" (the model's cell calibration if made) or "case"
  double search_cell_size = 0;             // 0: each point's continuum.cell_size
  int max_iterations = 20;
  std::string jacobian = "broyden";        // "broyden" or "fd"
  // Further result or sweep directories whose points join DIR's in one fit (a joint calibration:
  // written to DIR/calibration/MODEL+NAME.../, K fitted per directory and orifice).
  std::vector<std::string> with;
};

// Locks DIR for this process (silo::OutputLock) before anything is written there. Rank 0 takes
// the lock; under MPI (mpi_active) every rank learns the outcome, so that a busy directory ends
// every rank with silo::OutputBusy (exit code 2) and a free one is written by this run's ranks
// only. Returns the lock on rank 0, null elsewhere. Collective when mpi_active.
std::unique_ptr<silo::OutputLock> lock_output_dir(const std::filesystem::path& dir, const Session& s);

// `siloflow sweep`: runs the points not yet done, then (rank 0) fits, sweep.json and the report.
// Returns the exit code; throws silo::CaseError for invalid input (before anything is written).
int cmd_sweep(const SweepArgs& a, const Session& s);

// mu(I) parameters calibrated from result directories, the same on every MPI rank.
struct SharedCalibration {
  double mu_s = 0, mu_2 = 0, I0 = 0;
  nlohmann::json note;  // calibration.json's content (rank 0 only; null elsewhere)
};

// Rank 0 fits mu(I) to the pooled dem/fields.h5 of DIRS and writes OUT_DIR/calibration/
// (silo::calibrate_result_dirs); the parameters are broadcast when MPI is active. Throws
// std::runtime_error on every rank when rank 0 could not fit (a missing fields file included) or
// the fit gives a mu(I) the continuum cannot use (needs 0 < mu_s < mu_2, I0 > 0). Collective when
// mpi_active.
SharedCalibration calibrate_on_rank0(const std::vector<std::filesystem::path>& dirs,
                                     const std::filesystem::path& out_dir, int rank, bool mpi_active,
                                     const silo::CalibrationOptions& options = {});

// The cell-selection options of a calibration on a command (`prefix` + min-phi, min-pressure,
// min-I, max-I, wall-margin), and the check that min-I < max-I (silo::CaseError naming the option).
void add_calibration_options(CLI::App* cmd, silo::CalibrationOptions& o, const std::string& prefix);
void check_calibration_options(const silo::CalibrationOptions& o, const std::string& prefix);

// The point directories sweep.json of SWEEPDIR lists (relative ones resolved against SWEEPDIR).
// Throws std::runtime_error naming the file when it cannot be read.
std::vector<std::filesystem::path> sweep_point_dirs(const std::filesystem::path& sweep_dir);

// The result directories a calibration of DIR pools: DIR itself, or the points of a sweep
// directory (sweep.json). Throws silo::CaseError when DIR is neither.
std::vector<std::filesystem::path> calibration_dirs(const std::filesystem::path& dir);

// Fits the model's free parameters to the DEM's discharge of DIR's points and writes
// DIR/calibration/<model>/ (discharge.json, rheology.toml, solves/). Collective under MPI.
// Returns 0, or 1 when the calibration cannot fit (the reason on stderr); throws silo::CaseError
// for invalid input.
int cmd_calibrate_discharge(const DischargeArgs& a, const Session& s);

// The same without the lock and the PETSc session, for commands that hold both (run and sweep
// --calibrated): `before_solving` runs once the input is valid, before anything is written
// (cmd_calibrate_discharge locks and starts PETSc there). `parameters` are the fitted keys with
// rheology.model, the same on every rank; status 1 when the calibration cannot fit.
struct DischargeOutcome {
  int status = 0;
  std::string model, message;
  nlohmann::json parameters;    // {"rheology.model": M, "rheology.mu_2": 0.71, ...}
  std::filesystem::path dir;    // DIR/calibration/<model>
};
DischargeOutcome calibrate_discharge_in(const DischargeArgs& a, const Session& s,
                                        const std::function<void()>& before_solving = {});

// `siloflow reanalyse DIR` (reanalyse_command.cpp): the silo analysis of a result or sweep
// directory recomputed from its fields files. Returns the exit code; throws silo::CaseError for a
// directory that is neither kind.
int cmd_reanalyse(const std::string& dir);

// `siloflow fit-wall DIR` (fit_wall_command.cpp): the rate-dependent wall law fitted to the DEM's
// side-wall profiles of a result directory, or of a sweep's points pooled.
struct FitWallArgs {
  std::string dir;
  double min_normal_stress = 0.5;  // [rho g d]
  bool fixed_friction = false;     // hold mu_w at the DEM's contact.wall_friction
};
CLI::App* add_fit_wall_command(CLI::App& app, FitWallArgs& args);
// Writes DIR/calibration/wall/; returns the exit code (1 when the fit did not converge or gave
// u_c <= 0). Throws silo::CaseError for a directory that is neither kind.
int cmd_fit_wall(const FitWallArgs& args);

// `siloflow bench-continuum` (bench_continuum_command.cpp): the continuum solver's times on one
// core for every model (docs/performance.md). Writes OUT/bench_continuum.json; returns the exit code.
struct BenchContinuumArgs {
  std::vector<std::string> models;  // empty: all
  std::vector<std::string> only;    // run names; empty: all
  std::string out;                  // default out/bench
  bool no_transient = false;
  const std::atomic<bool>* stop = nullptr;  // SIGINT/SIGTERM: the run in progress ends (silo::Interrupted)
};
CLI::App* add_bench_continuum_command(CLI::App& app, BenchContinuumArgs& args);
int cmd_bench_continuum(const BenchContinuumArgs& args);

// /usr/bin/python3 compare/report/report.py DIR, with this build's provenance in the environment
// (SILOFLOW_PROVENANCE, JSON) for the report to show; the script's exit status (1 if it did not
// run).
int run_report(const std::filesystem::path& dir);

}  // namespace siloapp
