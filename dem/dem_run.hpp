// The DEM side of a case: validation, derived contact quantities, the ensemble of runs and its
// summary (DIR/dem/summary.json).
#pragma once

#include <atomic>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"
#include "compare/fields/field_set.hpp"
#include "compare/fields/outlet_profile.hpp"
#include "compare/fields/silo_analysis.hpp"
#include "compare/io/progress.hpp"
#include "dem/discharge_run.hpp"

namespace silo::dem {

// Checks what needs the contact law (dt against the shortest contact time). Throws CaseError.
void validate(const Case& c);

// eta_n, t_c and steps per collision for mean and smallest pairs and wall contacts, in the
// paper's units (eta_n in m sqrt(g/d), m the mean grain mass).
nlohmann::json derived_quantities(const Case& c);

// A scalar with its jackknife standard error over the replicas (runs, or the blocks of a single
// run); leave-one-out estimates where it is undefined (NaN) are left out and counted.
struct ScalarEstimate {
  double value = 0, stderr_value = 0;
  std::size_t replicas = 0;
};

struct EnsembleFields {
  FieldSet fields;                          // ensemble-averaged, with stderr over replicas
  std::vector<double> base_stress, base_stress_stderr;  // sigma_yy^b(x) at the column centres
  // Side walls against height (coarse_graining.hpp, wall_traction_profile), each column with the
  // standard error of the replicas' profiles (NaN with one replica or where replicas lack data).
  WallTractionProfile wall;
  WallTractionProfile wall_stderr;  // the per-bin vectors only
  ScalarEstimate wall_mobilised_friction;  // shear / normal force over the wall, jackknife
  ScalarEstimate wall_at_limit_contacts, wall_at_limit_normal_force;  // sliding share, jackknife
  SiloAnalysis analysis;                    // from the averaged fields
  ScalarEstimate y_t_axis, sigma_yy_base_mean, sigma_yy_at_y_t_axis, phi_bulk;
  // phi, v_y and phi v_y across the orifice in the outlet row (compare/fields/outlet_profile.hpp):
  // the fields' stderr, the flux density's over the replicas' profiles; the integrals' jackknife.
  OutletProfile outlet;
  OutletIntegrals outlet_integrals;
  ScalarEstimate outlet_flux, outlet_velocity_integral, outlet_phi_flux_weighted, outlet_v_y_mean;
  std::string replicas;                     // "runs" or "blocks of one run"
};

struct EnsembleResult {
  std::vector<RunResult> runs;
  EnsembleFields fields;
  double mass_flow_rate = 0, mass_flow_rate_stderr = 0;
  std::string stderr_method;
  double phi0 = 0, phi0_stderr = 0;
  double wall_seconds = 0;
  std::int64_t steps = 0;
  double particle_steps_per_second = 0;  // discharge phases, summed over runs / their wall time
};

// Where an ensemble keeps its restart files and how it is spread. With an out_dir, every run
// writes DIR/dem/checkpoints/run_NNNN.ckpt when stopped (and every checkpoint_interval wall
// seconds) and DIR/dem/runs/run_NNNN.done when finished; `resume` continues from those.
// With MPI, this process runs the runs r with r % ranks == rank and rank 0 gathers them.
struct EnsembleControl {
  std::filesystem::path out_dir;
  bool resume = false;
  double checkpoint_interval = 0;
  const std::atomic<bool>* stop = nullptr;
  int rank = 0, ranks = 1;
  // Threads per run (--threads-per-run; SiloSystem::set_threads). run_ensemble raises it to
  // jobs / (runs on this process) when there are fewer runs than jobs.
  int threads_per_run = 1;
};

// Runs the ensemble on `jobs` threads per process (runs are independent and each is
// deterministic in its seed, so the result depends on neither jobs, ranks nor threads per run;
// with fewer runs here than jobs, the spare threads go to the runs, control.threads_per_run at least). On ranks other
// than 0 the result holds no runs. Throws Interrupted after checkpointing when stopped.
EnsembleResult run_ensemble(const Case& c, int jobs, Progress* progress,
                            const EnsembleControl& control = {});

// Spreading the runs of several ensembles (a sweep's points) over threads and ranks: any process
// runs any run of a case into control.out_dir with run_into, and once every run is finished one
// process assembles the ensemble with ensemble_of_finished_runs.
//
// Run `run` is finished when DIR/dem/runs/run_NNNN.done exists.
bool run_finished(const std::filesystem::path& out_dir, std::int64_t run);

// Runs run `run` of the case as run_ensemble does with out_dir and resume: a finished run is left
// as it is, a checkpointed one continues from its checkpoint, and the result is written to its
// .done file (nothing is returned: the ensemble is assembled from the files). Throws Interrupted
// after checkpointing when stopped.
void run_into(const Case& c, std::int64_t run, Progress* progress, const EnsembleControl& control);

// The ensemble of the finished runs 0 .. dem.runs - 1 of out_dir, read from their .done files and
// combined by the code run_ensemble uses, in run order, so it equals the ensemble run in one go bit
// for bit. wall_seconds is the runs' total (they ran apart). Throws std::runtime_error naming the
// first run that is not finished.
EnsembleResult ensemble_of_finished_runs(const Case& c, const std::filesystem::path& out_dir);

// Removes the restart files of a finished ensemble.
void remove_restart_files(const std::filesystem::path& out_dir);

// Ensemble fields from the runs' coarse-graining sums (numerators and denominators summed over
// snapshots and runs, then divided); errors from the spread over runs, or over the blocks of
// dem.block_time when there is one run.
EnsembleFields ensemble_fields(const Case& c, const std::vector<RunResult>& runs);

nlohmann::json summary_json(const Case& c, const EnsembleResult& e);

// Writes out_dir/dem/summary.json and out_dir/dem/fields.h5 (+ fields.xmf) atomically.
void write_outputs(const std::filesystem::path& out_dir, const Case& c, const EnsembleResult& e,
                   const nlohmann::json& summary);

}  // namespace silo::dem
