// Discharge calibration (issue 10; docs/physics.md section 12): a continuum model's free
// parameters fitted so that continuum solves of every point of a result or sweep directory
// reproduce the DEM's observables (m_f by default; the base stress, the stress at y_t0, y_t0, and
// for sweeps the Janssen K at the base and at y_t0).
//
// The objective is chi2 = sum_i r_i^2 with
//     r_i = (q_i^cont(p) - q_i^DEM) / sqrt(s_i,DEM^2 + s_i,cont^2),
// s_DEM the DEM's standard error (its summary's *_stderr) and s_cont the continuum's
// discretisation error |q(h) - q(2h)| (continuum.grid_error), estimated once per point at the
// starting parameters and held fixed during the search (the weights then do not move with p, so
// the objective is a plain weighted least squares). A point whose grid has no 2h estimate (an
// orifice the 2h grid cannot place, e.g. D = 9 at h = 0.5) borrows the relative error of the
// nearest point of the same fill height that has one; the output says which.
//
// Minimised by GSL's trust region (gsl_multifit_nlinear, double-dogleg steps) in internal
// coordinates x with p = lo + (hi - lo) (1 + sin x) / 2 (the bounds lo < p < hi hold for every
// x), the Jacobian by forward differences in p (step relative_step * max(|p|, (hi - lo) / 10)),
// every perturbed point of one Jacobian solved as one batch so that the solver can spread them.
// With jacobian = "broyden" (the default) only the start's Jacobian is a finite difference; at
// each later accepted step it is Broyden's rank-one update from the step and the change of the
// residuals (no solves), in coordinates scaled by each parameter's range. A search that converges
// on updated Jacobians is checked with a finite-difference Jacobian at its solution: when that
// Jacobian's Gauss-Newton step is still above the convergence test, the search goes on from
// there with it (at most twice).
// A trial parameter set outside the model's domain (a CaseError when the case is validated, e.g.
// mu_2 <= mu_s) is given the residuals of the current iterate times 10, which the trust region
// rejects (the step shrinks); so is a trial the continuum cannot solve. Converged when a step moves
// every parameter by less than sigma_tolerance (0.1) of its standard error or x_tolerance of its
// range. The covariance is (J^T J)^-1 of the weighted residuals at the
// solution, in p (errors taken at face value; chi2/dof says whether they are right).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"

namespace silo {

// The observables a calibration can target, by their command-line names: m_f, sigma_base,
// sigma_t, y_t (per point) and K (per orifice with >= 3 fill heights: K_base and K_t).
const std::vector<std::string>& discharge_target_names();

// The summary key of a per-point target ("m_f" -> "mass_flow_rate", ...); throws for "K".
std::string target_summary_key(const std::string& target);

// One point: a result directory with case.toml and dem/summary.json.
struct DischargePoint {
  std::string name;  // the directory's name (a sweep's point: H250_D14); SOURCE/NAME in a joint calibration
  std::filesystem::path dir;
  // The result or sweep directory the point came from (K is fitted over the fill heights of one
  // orifice of one source: two sweeps' points are not one Janssen series).
  std::string source;
  Case c;              // DIR/case.toml
  nlohmann::json dem;  // DIR/dem/summary.json
};

// The points of DIR: DIR itself or the points of a sweep directory (`point_dirs`). A point
// without case.toml or dem/summary.json is a CaseError naming the file.
std::vector<DischargePoint> load_discharge_points(const std::vector<std::filesystem::path>& point_dirs);

struct FreeParameter {
  std::string key;  // a case key, "rheology.mu_s"
  double lower = 0, upper = 0;
  double start = std::numeric_limits<double>::quiet_NaN();
};

// The default free parameters of a model, in order of preference (the first min(2, residuals)
// are freed by default), and the default bounds of the keys the calibration knows.
std::vector<std::string> default_free_parameters(const std::string& model);
std::optional<std::pair<double, double>> default_bounds(const std::string& key);

// What a continuum solve of one point gives the calibration: the per-point observables under
// their summary keys (NaN when the solve has none) and their discretisation errors (NaN when no
// 2h estimate was made), plus bulk_density for K.
struct PointSolution {
  bool converged = false;
  std::string failure;  // why not: the solver's exception, or "did not converge"
  std::map<std::string, double> value, grid_error;
  double wall_seconds = 0;
  long iterations = 0;
};

// Keys of PointSolution::value a solver fills: the four per-point observables and bulk_density.
const std::vector<std::string>& point_solution_keys();

// One solve to make: point `point` with the full case `c` (parameters applied, grid set).
struct SolveRequest {
  std::size_t point = 0;
  Case c;                   // c.continuum.grid_error: also solve at 2h for PointSolution::grid_error
  std::string key;          // the cache key (a hash of the case as run; set by the calibration)
};

// Called by a batch solver as soon as it has made request k's solve, on the process that made it
// (so that an interrupted batch keeps the solves it finished: the calibration writes them to its
// cache at once).
using SolvedHook = std::function<void(std::size_t k, const PointSolution&)>;

// Solves a batch; the results in the order of the requests. Collective under MPI: every rank
// passes the same batch and receives every result. A solver may stop making solves after one has
// failed (the rest returned not converged, with the reason in `failure`): one failure rejects a
// trial step (a batch of one parameter set) or ends the calibration either way.
using BatchSolver = std::function<std::vector<PointSolution>(const std::vector<SolveRequest>&, const SolvedHook&)>;

struct DischargeCalibrationOptions {
  std::string model;                              // rheology.model of every solve
  std::vector<std::string> targets = {"m_f"};
  std::vector<FreeParameter> free;                // with bounds; start NaN = from `start`
  std::map<std::string, double> fixed;            // other keys set in every solve (the start file's: a cell calibration)
  std::string start_source = "the case's [rheology]";
  double search_cell_size = 0;                    // 0 = each point's continuum.cell_size
  int max_iterations = 20;
  std::string jacobian = "broyden";               // "broyden" or "fd" (a finite difference at every accepted step)
  double relative_step = 0.01;                    // forward-difference step, see above
  double x_tolerance = 1e-3;                      // converged: a step below this of every range,
  double sigma_tolerance = 0.1;                   // or below this many standard errors in every parameter
  std::filesystem::path cache_dir;                // DIR/calibration/<model>/solves (empty: no cache)
  bool write_cache = true;                        // the solves this process makes (and, after a batch, any not yet written)
  std::function<void(const std::string&)> progress;  // one line per event (stderr)
};

struct ResidualEntry {
  std::string point, target;  // target: m_f, ..., K_base, K_t (point: the orifice for K)
  double dem = 0, dem_error = 0, continuum = 0, continuum_error = 0, residual = 0;
  std::string continuum_error_source;  // "2h estimate", "borrowed from POINT", "none"
};

struct DischargeEvaluation {
  double cell_size = 0;  // of the solves (each point's when 0)
  std::vector<ResidualEntry> residuals;
  double chi2 = 0;
  std::vector<PointSolution> solutions;  // per point
};

struct DischargeCalibrationResult {
  std::string status = "ok";  // "ok", or why it cannot fit: "too_few_residuals", "solve_failed", "at_bound", "not_converged"
  std::string message;        // one line, for the command's exit 1
  std::vector<FreeParameter> free;
  std::vector<double> value, error;               // per free parameter
  std::vector<bool> at_bound;
  std::vector<std::vector<double>> covariance, correlation;
  std::size_t n_residuals = 0, dof = 0;
  int iterations = 0;
  bool converged = false;
  std::string gsl_reason;
  DischargeEvaluation start;               // at the starting parameters (the cell calibration's when it started from it)
  DischargeEvaluation search, final_grid;  // final_grid: on the cases' grid (== search when the same)
  bool final_resolved = false;             // the final parameters were solved again on the case grid
  struct SolveRecord {
    std::string key, point;
    std::vector<double> parameters;
    double cell_size = 0;
    bool cached = false, converged = false;
    double wall_seconds = 0;
    long iterations = 0;
  };
  std::vector<SolveRecord> solves;
  std::size_t solves_made = 0, solves_cached = 0;
  int jacobians_fd = 0, jacobians_broyden = 0;  // finite-difference Jacobians and Broyden updates used
  int broyden_restarts = 0;  // searches continued after the finite-difference check of a Broyden solution
};

// Runs the calibration. Throws CaseError for invalid options (a target unknown or impossible for
// these points, a free key without bounds or with a start outside them); a calibration that
// cannot fit returns status != "ok" with the message (nothing thrown).
DischargeCalibrationResult calibrate_discharge(const std::vector<DischargePoint>& points,
                                               const DischargeCalibrationOptions& options,
                                               const BatchSolver& solve);

// Whether a grid of this cell size can carry the silo (the continuum's own rule,
// compare/case/cell_grid.hpp): the search grid is used for a point only where it can.
bool search_grid_fits(const Case& c, double cell_size);

// The case of `point` as a solve uses it: the model, the parameters p of `free`, and the cell
// size (0, or one that does not fit the point's silo (search_grid_fits): the point's own); throws
// CaseError when the values are outside the model's domain.
Case calibration_case(const DischargePoint& point, const std::string& model, const std::vector<FreeParameter>& free,
                      const std::vector<double>& p, double cell_size, const std::map<std::string, double>& fixed = {});

// The stable cache key of a solve: 16 hex digits of the FNV-1a hash of what sets the case apart
// from the defaults (case_settings_text: a key added to the schema later, at a default that keeps
// the old behaviour, leaves it unchanged) and whether the 2h solve is made.
std::string solve_cache_key(const Case& c, bool grid_error);
// The key of caches written before 2026-12-15 evening: the hash of the whole case text, which every
// key added since changes. Looked up when solve_cache_key misses, so that those caches still serve.
std::string legacy_solve_cache_key(const Case& c, bool grid_error);

// DIR/calibration/<model>/discharge.json (everything above, with provenance) and the [rheology]
// block that reproduces the result (rheology.toml).
nlohmann::json discharge_calibration_json(const DischargeCalibrationResult& r, const DischargeCalibrationOptions& o,
                                          const std::vector<DischargePoint>& points);
std::string discharge_rheology_toml(const DischargeCalibrationResult& r, const DischargeCalibrationOptions& o,
                                    const std::vector<DischargePoint>& points);

}  // namespace silo
