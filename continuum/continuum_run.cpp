#include "continuum/continuum_run.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <petscsys.h>

#include "compare/case/case_file.hpp"
#include "compare/case/cell_grid.hpp"
#include "compare/fields/derived_fields.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/fields/outlet_profile.hpp"
#include "compare/fields/silo_analysis.hpp"
#include "compare/io/atomic_file.hpp"
#include "continuum/grid_error.hpp"
#include "continuum/rheology_model.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/provenance.hpp"
#include "continuum/solver.hpp"
#include "continuum/steady_solver.hpp"

namespace silo::continuum {

namespace {

constexpr double kDefaultBulkDensity = 0.84;  // the DEM's bulk packing fraction phi0
constexpr double kSteadyWindow = 1.0;         // [sqrt(d/g)], window of the steadiness measure
constexpr double kDivTolerance = 1e-6;        // max |div u| h / max |u| at convergence

double nan() { return std::numeric_limits<double>::quiet_NaN(); }

// json number, or null for NaN / infinity.
nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

// Why a value of the continuum summary is null (explain_nulls): the silo analysis' reasons for
// y_t0, sigma_yy there and the base mean; the base profile over the orifice; what the solver left
// undefined.
std::vector<NullReason> null_reasons(const Case& c, const FieldSet& fs, const SiloAnalysis& shown) {
  const SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  std::vector<NullReason> r = analysis_null_reasons(fs, shown, shape, c.coarse_graining.critical_gradient, false);
  r.push_back({"base_profile.sigma_yy[*]", "no base over the orifice (|x| < D/2)"});
  r.push_back({"residuals.inflow_outflow_mismatch", "nothing flows out (area_flux_out = 0): no relative mismatch"});
  r.push_back({"rheology.barker_gray_*", "defined only for rheology.regularisation = \"barker_gray\""});
  r.push_back({"stall", "no limit cycle was accepted: the solve met its tolerance (or did not converge, or the "
                        "transient solver ran; see \"converged\")"});
  const std::string solver = "the solver produced no finite value (it diverged or stopped before measuring "
                             "it; see \"converged\" and the solver's progress output)";
  for (const char* key : {"mass_flow_rate", "area_flux_*", "mass_flow_rate_steadiness", "residuals.*"})
    r.push_back({key, solver});
  return r;
}

}  // namespace

double bulk_density(const Case& c) {
  return c.continuum.bulk_density > 0 ? c.continuum.bulk_density : kDefaultBulkDensity;
}

PetscSession::PetscSession(int* argc, char*** argv) {
  PetscBool initialised = PETSC_FALSE;
  if (PetscInitialized(&initialised) != 0) throw std::runtime_error("PetscInitialized failed");
  if (initialised) return;
  if (PetscInitialize(argc, argv, nullptr, nullptr) != 0) throw std::runtime_error("PetscInitialize failed");
  owner_ = true;
}

PetscSession::~PetscSession() {
  if (owner_) (void)PetscFinalize();
}

void validate(const Case& c) {
  const std::string& f = c.source_path;
  const ContinuumSpec& s = c.continuum;
  const RheologySpec& r = c.rheology;
  const double h = s.cell_size;
  if (!(h > 0)) throw CaseError(f, "continuum.cell_size", "must be > 0");
  if (const std::string why = cell_grid_obstacle(c, h); !why.empty()) throw CaseError(f, "continuum.cell_size", why);
  if (c.silo.orifice >= c.silo.width) throw CaseError(f, "silo.orifice", "must be smaller than silo.width");
  (void)make_wall_law(c);  // throws CaseError naming the wall key
  if (s.bulk_density < 0 || s.bulk_density > 1)
    throw CaseError(f, "continuum.bulk_density", "must be in [0, 1] (0: the DEM's phi0 = 0.84)");
  if (!(s.steady_tolerance > 0)) throw CaseError(f, "continuum.steady_tolerance", "must be > 0");
  if (!(s.t_max > 2 * kSteadyWindow))
    throw CaseError(f, "continuum.t_max", "must exceed 2 sqrt(d/g) (twice the steadiness window)");
  if (!(s.cfl > 0 && s.cfl <= 1)) throw CaseError(f, "continuum.cfl", "must be in (0, 1]");
  if (!(r.eta_min > 0)) throw CaseError(f, "rheology.eta_min", "must be > 0");
  if (!(r.eta_max >= r.eta_min)) throw CaseError(f, "rheology.eta_max", "must be >= rheology.eta_min");
  if (!(r.p_min >= 0)) throw CaseError(f, "rheology.p_min", "must be >= 0");
  if (!(r.I0 > 0)) throw CaseError(f, "rheology.I0", "must be > 0");
  if (!(r.mu_s >= 0)) throw CaseError(f, "rheology.mu_s", "must be >= 0");
  if (!(r.mu_2 >= r.mu_s)) throw CaseError(f, "rheology.mu_2", "must be >= rheology.mu_s");
  if (r.regularisation == "barker_gray" && !(r.barker_gray_alpha > 0))
    throw CaseError(f, "rheology.barker_gray_alpha", "must be > 0");
  // The model's own keys and well-posedness conditions (rheology.model, the regularisation, the
  // dilatancy law, the nonlocal parameters): CaseError naming the key.
  const auto model = make_rheology_model(c, bulk_density(c));
  if (s.solver == "transient" && model->name() != "mu_of_I")
    throw CaseError(f, "continuum.solver",
                    "the transient solver implements rheology.model = \"mu_of_I\" only; use \"steady\" for \"" +
                        model->name() + "\"");
  if (s.solver != "steady" && s.solver != "transient")
    throw CaseError(f, "continuum.solver", "must be \"steady\" or \"transient\"");
  const double w = c.coarse_graining.width;
  if (!(w > 0) || cells_along(c.silo.width, w) < 1 || cells_along(c.silo.fill_height, w) < 1)
    throw CaseError(f, "coarse_graining.width",
                    "must divide silo.width and silo.fill_height (the continuum resamples onto that grid)");
}

namespace {

// One solve of a validated case at its cell size, from `initial` (a steady state on another grid)
// when given; the solver's own state into *state when asked. `stop` as in run.
ContinuumResult run_one(const Case& c, std::ostream& progress, const std::atomic<bool>* stop,
                        std::shared_ptr<const SolverOutput> initial = nullptr,
                        std::shared_ptr<const SolverOutput>* state = nullptr) {
  SolverConfig cfg;
  cfg.h = c.continuum.cell_size;
  cfg.nx = static_cast<int>(cells_along(c.silo.width, cfg.h));
  cfg.ny = static_cast<int>(cells_along(c.silo.fill_height, cfg.h));
  cfg.x0 = -0.5 * c.silo.width;
  cfg.y0 = 0;
  cfg.orifice_half = 0.5 * c.silo.orifice;
  cfg.wall = make_wall_law(c);
  cfg.rho_b = bulk_density(c);
  cfg.gx = 0;
  cfg.gy = -1;
  cfg.rheology = make_rheology(c.rheology);
  cfg.model = make_rheology_model(c, cfg.rho_b);
  cfg.cfl = c.continuum.cfl;
  cfg.dt_max = c.continuum.cfl * cfg.h;  // a velocity scale of sqrt(g d) before the flow starts
  cfg.t_max = c.continuum.t_max;
  cfg.steady_tolerance = c.continuum.steady_tolerance;
  cfg.steady_window = kSteadyWindow;
  cfg.div_tolerance = kDivTolerance;
  cfg.picard_tolerance = c.continuum.picard_tolerance;
  // Under mpirun the steady solver runs whole on every rank (PETSC_COMM_SELF, the same result on
  // each): the parallel direct factorisations of its saddle-point matrix (MUMPS, SuperLU_dist)
  // fail with a zero pivot here (measured on the smoke silo), while serial SuperLU works. The
  // transient solver keeps PETSc's domain decomposition.
  if (c.continuum.solver == "steady") cfg.self_comm = true;
  cfg.initial = std::move(initial);
  cfg.stop = stop;

  std::vector<std::pair<std::string, std::string>> opts(c.petsc_options.begin(), c.petsc_options.end());
  const auto inserted = insert_petsc_options(opts);
  SolverOutput o;
  try {
    o = c.continuum.solver == "transient" ? solve(cfg, progress) : solve_steady(cfg, progress);
  } catch (...) {
    clear_petsc_options(inserted);
    throw;
  }
  clear_petsc_options(inserted);
  if (state) *state = std::make_shared<const SolverOutput>(o);

  ContinuumResult res;
  FieldSet& fs = res.solver_fields;
  fs.grid.nx = static_cast<std::size_t>(o.nx);
  fs.grid.ny = static_cast<std::size_t>(o.ny);
  fs.grid.x0 = o.x0;
  fs.grid.y0 = o.y0;
  fs.grid.dx = fs.grid.dy = o.h;
  auto put = [&](const std::string& name, const std::string& unit, const std::string& desc,
                 const std::vector<double>& v) { fs.fields[name] = Field{unit, desc, v, {}}; };
  put("vx", "sqrt(g d)", "x velocity (mean of the two MAC faces)", o.vx);
  put("vy", "sqrt(g d)", "y velocity (mean of the two MAC faces)", o.vy);
  put("pressure", "rho g d", "continuum pressure p (total, used in mu(I))", o.p);
  put("sigma_xx", "rho g d", "stress xx, compressive positive: p - 2 eta D_xx", o.sigma_xx);
  put("sigma_yy", "rho g d", "stress yy, compressive positive: p - 2 eta D_yy", o.sigma_yy);
  put("sigma_xy", "rho g d", "stress xy, compressive positive: -2 eta D_xy", o.sigma_xy);
  put("shear_rate", "sqrt(g/d)", "sqrt(2 D:D) from the MAC strain rates", o.shear_rate);
  put("inertial_number", "1", "I = gammadot d / sqrt(p / rho)", o.inertial);
  put("dvy_dy", "sqrt(g/d)", "d v_y / d y across the cell", o.dvy_dy);
  put("eta", "rho d sqrt(g d)", "effective viscosity (regularised)", o.eta);
  if (cfg.model->compressible())
    put("phi", "1", "packing fraction of the compressible model (Phi(I), or relaxed towards it)", o.phi);
  if (cfg.model->nonlocal()) put("fluidity", "1/sqrt(d/g)", "granular fluidity g = gammadot / mu", o.fluidity);

  // sigma_yy on the base: linear extrapolation of the first two cell rows to y = 0 (NaN over
  // the orifice). The transition point and the mean base stress then follow the DEM's rules
  // (compare/fields/silo_analysis.hpp), so both sides report like for like.
  const double D = c.silo.orifice;
  std::vector<double> bx, bs;
  for (std::size_t i = 0; i < fs.grid.nx; ++i) {
    const double x = fs.grid.x_centre(i);
    const double s0 = o.sigma_yy[fs.grid.index(i, 0)], s1 = o.sigma_yy[fs.grid.index(i, 1)];
    bx.push_back(x);
    bs.push_back(std::abs(x) > 0.5 * D ? 1.5 * s0 - 0.5 * s1 : nan());
  }
  const SiloShape shape{c.silo.width, D, c.silo.fill_height};
  const SiloAnalysis analysis =
      D > 0 ? analyse_silo(fs, bs, shape, c.coarse_graining.critical_gradient) : SiloAnalysis{};
  const double y_t0 = D > 0 ? analysis.y_t_axis : nan();
  const double sigma_t = D > 0 ? analysis.sigma_yy_at_y_t_axis : nan();
  const double base_mean = mean_base_stress(fs.grid, bs, shape);
  const double rho_b = cfg.rho_b;
  nlohmann::json& s = res.summary;
  s["mass_flow_rate"] = num(o.mass_out);
  s["mass_flow_rate_unit"] =
      "rho g^1/2 d^3/2 (rho = grain areal density; the orifice flux of rho phi v, phi = rho_b / rho for "
      "incompressible models)";
  s["mass_flow_rate_in"] = num(o.mass_in);
  s["area_flux_out"] = num(o.q_out);
  s["area_flux_in"] = num(o.q_in);
  s["mass_flow_rate_steadiness"] = num(o.steadiness);
  s["steadiness_definition"] = "|Q(t) - Q(t - 1)| / (1 * Q(t)) per sqrt(d/g) at the end";
  s["y_t_axis"] = num(y_t0);
  s["sigma_yy_base_mean"] = num(base_mean);
  s["sigma_yy_at_y_t_axis"] = num(sigma_t);
  s["base_profile"] = {{"x", bx}, {"sigma_yy", nlohmann::json::array()}};
  for (double v : bs) s["base_profile"]["sigma_yy"].push_back(num(v));
  s["bulk_density"] = rho_b;
  s["cells"] = o.nx * o.ny;
  s["cells_x"] = o.nx;
  s["cells_y"] = o.ny;
  s["cell_size"] = o.h;
  s["steps"] = o.steps;
  s["t_end"] = o.t;
  s["wall_seconds"] = o.wall_seconds;
  s["converged"] = o.converged;
  // A steady iteration accepted in a limit cycle (continuum-numerics 12): the band of Q over the
  // last window is the iteration error of Q (and of m_f), added to the grid error.
  s["stall"] = o.stalled ? nlohmann::json{{"q_band_relative", o.stall_band},
                                          {"definition",
                                           "the steady iteration stalled in a limit cycle and was accepted: Q stayed "
                                           "within (max - min) / mean = q_band_relative over the last "
                                           "-steady_stall_window iterations; m_f carries that relative iteration "
                                           "error, the other quantities no estimate of theirs"}}
                         : nlohmann::json(nullptr);
  s["steady_tolerance"] = cfg.steady_tolerance;
  s["residuals"] = {{"div_u_max_relative", num(o.div_max_rel)},
                    {"du_dt_max_relative", num(o.du_dt_rel)},
                    {"inflow_outflow_mismatch", num(o.mass_out != 0 ? (o.mass_in - o.mass_out) / o.mass_out : nan())},
                    {"viscous_ksp_residual", num(o.visc_residual)},
                    {"projection_ksp_residual", num(o.proj_residual)},
                    {"viscous_ksp_iterations_total", o.visc_iterations},
                    {"projection_ksp_iterations_total", o.proj_iterations}};
  nlohmann::json so = nlohmann::json::object();
  for (const auto& [k, v] : o.solver_options) so[k] = v;
  s["solver_options"] = so;
  s["petsc_options_database"] = o.options_database;
  s["wall"] = c.continuum.wall;
  s["wall_law"] = make_wall_law(c)->parameters();
  s["rheology"] = cfg.model->parameters();
  s["model"] = cfg.model->description();
  s["solver"] = c.continuum.solver;
  s["provenance"] = provenance_json();
  SiloAnalysis shown = analysis;  // as summarised: a closed silo has no transition point
  shown.y_t_axis = y_t0;
  shown.sigma_yy_at_y_t_axis = sigma_t;
  shown.sigma_yy_base_mean = base_mean;
  res.null_reasons = null_reasons(c, fs, shown);
  explain_nulls(s, res.null_reasons);
  return res;
}

}  // namespace

// The grid_error object's nulls, explained with the run's own reasons (explain_nulls replaces the
// warnings it wrote before).
void explain_grid_error_nulls(ContinuumResult& res, const std::string& unavailable) {
  std::vector<NullReason> r = res.null_reasons;
  if (unavailable.empty()) {
    r.push_back({"grid_error.reason", "no obstacle: the coarse-grid estimate was made"});
    r.push_back({"grid_error.quantities.*", "the quantity is null on the solver grid or on the coarse grid (its "
                                            "warning says why on the solver grid)"});
  } else {
    r.push_back({"grid_error.*", "no coarse-grid estimate: " + unavailable});
  }
  explain_nulls(res.summary, r);
}

ContinuumResult run_from(const Case& c, std::ostream& progress, const SolverState& initial, SolverState* state,
                         const std::atomic<bool>* stop) {
  validate(c);
  ContinuumResult res = run_one(c, progress, stop, c.continuum.solver == "steady" ? initial : nullptr, state);
  const std::string why = "a solve started from a previous solution (run_from: a calibration's search)";
  res.summary["grid_error"] = grid_error_unavailable(why);
  res.summary["grid_error"]["fine_solve_started_from"] =
      initial && c.continuum.solver == "steady" ? "a previous solution of the silo" : "rest";
  explain_grid_error_nulls(res, why);
  return res;
}

ContinuumResult run(const Case& c, std::ostream& progress, SolverState* state, const std::atomic<bool>* stop) {
  validate(c);
  if (!c.continuum.grid_error) {
    ContinuumResult res = run_one(c, progress, stop, nullptr, state);
    res.summary["grid_error"] = grid_error_unavailable("continuum.grid_error = false");
    res.summary["grid_error"]["fine_solve_started_from"] = "rest";
    explain_grid_error_nulls(res, "continuum.grid_error = false");
    return res;
  }
  const std::string obstacle = coarse_grid_obstacle(c);
  if (!obstacle.empty()) {
    progress << "warning: no discretisation error estimate: " << obstacle << "\n";
    // Still a coarse start for the steady solver: the case at 2h with the orifice the 2h grid
    // allows (grid_error.hpp starting_case); measured: the nonlocal model at H = 250, D = 9 does
    // not converge from rest at h = 0.5.
    std::shared_ptr<const SolverOutput> start;
    std::string started_from = "rest";
    const std::optional<Case> sc = c.continuum.solver == "steady" ? starting_case(c) : std::nullopt;
    if (sc) {
      progress << "continuum: a starting state at cell size " << sc->continuum.cell_size << " with orifice "
               << sc->silo.orifice << " (the nearest that grid allows)\n";
      SolverState coarse_state;
      const ContinuumResult rs = run_one(*sc, progress, stop, nullptr, &coarse_state);
      if (rs.summary.at("converged").get<bool>()) {
        start = coarse_state;
        std::ostringstream t;
        t << "a solve at cell size " << sc->continuum.cell_size << " with orifice " << sc->silo.orifice
          << " (the nearest width that grid allows; a starting state only)";
        started_from = t.str();
      }
    }
    ContinuumResult res = run_one(c, progress, stop, start, state);
    res.summary["grid_error"] = grid_error_unavailable(obstacle);
    res.summary["grid_error"]["fine_solve_started_from"] = started_from;
    explain_grid_error_nulls(res, obstacle);
    return res;
  }
  // The coarse grid first: the steady solver starts the case's grid from its solution (grid
  // sequencing, docs/continuum-numerics.md section 13), which saves the iterations from rest.
  const Case coarse = coarse_grid_case(c);
  progress << "continuum: the case at cell size " << coarse.continuum.cell_size
           << " first, for the discretisation error (continuum.grid_error) and as the starting state\n";
  std::shared_ptr<const SolverOutput> coarse_state;
  const ContinuumResult r2 = run_one(coarse, progress, stop, nullptr, &coarse_state);
  const bool sequence = c.continuum.solver == "steady" && r2.summary.at("converged").get<bool>();
  ContinuumResult res = run_one(c, progress, stop, sequence ? coarse_state : nullptr, state);
  res.summary["grid_error"] = grid_error_from(res.summary, r2.summary);
  res.summary["grid_error"]["fine_solve_started_from"] = sequence ? "the coarse-grid solution" : "rest";
  explain_grid_error_nulls(res, "");
  if (!r2.summary.at("converged").get<bool>())
    progress << "warning: the coarse-grid solve (cell size " << coarse.continuum.cell_size
             << ") did not converge; its error estimate is unreliable\n";
  return res;
}

void write_outputs(const ContinuumResult& result, const Case& c, const std::filesystem::path& out_dir,
                   const std::string& side) {
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank != 0) return;
  const std::filesystem::path dir = out_dir / side;
  std::filesystem::create_directories(dir);
  nlohmann::json attrs = result.summary;
  attrs.erase("petsc_options_database");
  attrs["case"] = case_to_json(c);

  // The coarse-graining grid, and the DEM's definitions of the derived fields on it.
  const double w = c.coarse_graining.width;
  FieldGrid cg;
  cg.nx = static_cast<std::size_t>(cells_along(c.silo.width, w));
  cg.ny = static_cast<std::size_t>(cells_along(c.silo.fill_height, w));
  cg.x0 = -0.5 * c.silo.width;
  cg.y0 = 0;
  cg.dx = cg.dy = w;
  FieldSet coarse = resample_to_grid(result.solver_fields, cg);
  add_derived_fields(coarse);

  const auto& bp = result.summary.at("base_profile");
  NamedTable base{"base_stress", {"x", "sigma_yy"}, {"d", "rho g d"}, {{}, {}}};
  for (std::size_t k = 0; k < bp.at("x").size(); ++k) {
    base.columns[0].push_back(bp.at("x")[k].get<double>());
    const auto& v = bp.at("sigma_yy")[k];
    base.columns[1].push_back(v.is_null() ? nan() : v.get<double>());
  }
  // y_t(x) and the velocities at it, by the analysis the summary's values come from (on the
  // solver grid), so that readers of either fields file need not recompute them.
  const SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  std::vector<NamedTable> tables{base};
  if (c.silo.orifice > 0)
    tables.push_back(transition_table(
        analyse_silo(result.solver_fields, base.columns[1], shape, c.coarse_graining.critical_gradient)));
  // phi, v_y and phi v_y across the orifice in the outlet row of the coarse-graining grid, the
  // DEM's rule on the DEM's grid (compare/fields/outlet_profile.hpp); an incompressible model's
  // phi is its uniform bulk density. Into fields.h5 and the summary's "outlet" (not the solver
  // grid's file: the table belongs to the coarse grid).
  const OutletProfile outlet =
      outlet_profile(coarse, c.silo.orifice, result.summary.value("bulk_density", nan()),
                     "uniform: the incompressible model's bulk_density rho_b / rho");
  const OutletIntegrals outlet_q = outlet_integrals(outlet);
  nlohmann::json summary = result.summary;
  summary["outlet"] = outlet_summary(outlet, outlet_q, nullptr);
  explain_nulls(summary, outlet_null_reasons(outlet, outlet_q));
  attrs["outlet"] = summary["outlet"];
  attrs["warnings"] = summary["warnings"];
  std::vector<NamedTable> cg_tables = tables;
  cg_tables.push_back(outlet_table(outlet, false));
  nlohmann::json cg_attrs = attrs;
  cg_attrs["grid"] = "coarse-graining grid (conservative remap of the solver fields)";
  write_fields_h5(dir / "fields.h5", coarse, cg_attrs, cg_tables);
  nlohmann::json sg_attrs = attrs;
  sg_attrs["grid"] = "solver grid (cell-centred)";
  write_fields_h5(dir / "solver_fields.h5", result.solver_fields, sg_attrs, tables);
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
}

}  // namespace silo::continuum
