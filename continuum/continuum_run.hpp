// Public API of the continuum side: the mu(I) silo of a Case, run to a steady state on PETSc and
// SUNDIALS, with its summary and fields in the common FieldSet form. The numerics are documented in
// docs/continuum-numerics.md; the CLI (`siloflow continuum CASE`) calls validate, run, write_outputs.
#pragma once

#include <atomic>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"
#include "compare/fields/field_set.hpp"
#include "compare/io/null_warnings.hpp"

namespace silo::continuum {

// RAII PetscInitialize / PetscFinalize. Uses an MPI that is already initialised (and then leaves
// it running); a session opened while PETSc is already initialised does nothing.
class PetscSession {
 public:
  PetscSession(int* argc, char*** argv);
  ~PetscSession();
  PetscSession(const PetscSession&) = delete;
  PetscSession& operator=(const PetscSession&) = delete;

 private:
  bool owner_ = false;
};

// Cross-field checks of the continuum keys (grid alignment with W, H, D/2 and the coarse-graining
// width, regularisation limits). Throws silo::CaseError("file", "continuum.key", reason).
void validate(const Case& c);

// The incompressible models' bulk density rho_b / rho: continuum.bulk_density, or the DEM's
// phi0 = 0.84 where that is 0.
double bulk_density(const Case& c);

struct SolverOutput;
// A converged solver state (velocity, pressure, fluidity on its grid) that another solve of the
// same silo can start from, on any grid (interpolated bilinearly).
using SolverState = std::shared_ptr<const SolverOutput>;

struct ContinuumResult {
  nlohmann::json summary;  // the keys of summary.json (see write_outputs)
  FieldSet solver_fields;  // cell-centred on the solver grid
  std::vector<NullReason> null_reasons;  // why a summary value is null (summary["warnings"])
};

// Validates, then integrates from rest to the steady state (or t_max); with continuum.grid_error
// (default) solves the case again at twice the cell size for summary["grid_error"]
// (continuum/grid_error.hpp), or says there why it could not. Collective over
// PETSC_COMM_WORLD; every rank returns the same result. Progress lines go to `progress` on rank 0.
// Case::petsc_options go into the PETSc options database unless the command line set them.
// With `state`, the case-grid solve's final state is returned there (for run_from).
// With `stop` (siloflow's SIGINT/SIGTERM flag), a solve polls it before every iteration or time
// step and ends with silo::Interrupted (compare/io/interrupted.hpp) once it is set on any rank of
// the solver's communicator; nothing is returned then, so nothing of the stopped solve is written.
ContinuumResult run(const Case& c, std::ostream& progress, SolverState* state = nullptr,
                    const std::atomic<bool>* stop = nullptr);

// One solve at the case's cell size started from `initial` (the steady solver; the transient one
// starts from rest), no 2h solve: summary["grid_error"] says so. For many solves of one silo with
// nearby parameters (a calibration), where the previous solution is a far better start than a
// coarse grid. `state` as in run.
ContinuumResult run_from(const Case& c, std::ostream& progress, const SolverState& initial,
                         SolverState* state = nullptr, const std::atomic<bool>* stop = nullptr);

// Writes (rank 0 only, each file atomically) out_dir/continuum/summary.json,
// out_dir/continuum/fields.h5 + fields.xmf (resampled onto the coarse-graining grid: cells of side
// coarse_graining.width over [-W/2, W/2] x [0, H]) and out_dir/continuum/solver_fields.h5 + .xmf
// (the solver grid). Summary keys: mass_flow_rate, mass_flow_rate_steadiness, y_t_axis,
// sigma_yy_base_mean, sigma_yy_at_y_t_axis, bulk_density, cells, cell_size, steps, wall_seconds,
// converged, residuals, solver_options, grid_error, and more (docs/continuum-numerics.md). `side` names the
// subdirectory: "continuum", or "continuum_calibrated" for a sweep's DEM-calibrated solves.
void write_outputs(const ContinuumResult& result, const Case& c, const std::filesystem::path& out_dir,
                   const std::string& side = "continuum");

}  // namespace silo::continuum
