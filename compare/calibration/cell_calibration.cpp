// Cell calibration for each model; what is fitted for which model is in the header, the fits in
// fits.hpp (mu(I)), dilatancy_fit.hpp and nonlocal_fit.hpp.
#include "compare/calibration/cell_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "compare/case/case_file.hpp"
#include "compare/fields/derived_fields.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/number_text.hpp"
#include "compare/io/provenance.hpp"

namespace silo {

namespace {

nlohmann::json num(double v) { return number_or_null(v); }
nlohmann::json value_json(const FitParameter& p) { return {{"value", num(p.value)}, {"stderr", num(p.error)}}; }

bool finite(const FitParameter& p) { return std::isfinite(p.value) && std::isfinite(p.error); }

// Marks the calibration failed (the first reason is kept) unless `ok`.
void check(CellCalibration& r, bool ok, const std::string& why) {
  if (ok || !r.ok) return;
  r.ok = false;
  r.message = why;
}

// Values of the flowing cells of every set, and whether all their errors are usable weights.
struct Pooled {
  std::vector<double> x, y, se;
  bool weighted = true;
};
Pooled pool(const CellCalibration& r, const std::vector<double> CellFields::*x, const std::vector<double> CellFields::*y,
            const std::vector<double> CellFields::*se) {
  Pooled p;
  for (const CellFields& c : r.fields)
    for (std::size_t k = 0; k < c.grid.size(); ++k) {
      if (!c.flowing[k]) continue;
      p.x.push_back((c.*x)[k]);
      p.y.push_back((c.*y)[k]);
      p.se.push_back((c.*se)[k]);
      p.weighted = p.weighted && std::isfinite(p.se.back()) && p.se.back() > 0;
    }
  if (!p.weighted) p.se.clear();  // fit unweighted, covariance scaled by chi2/dof
  return p;
}

// ---- each model's fit beyond the shared mu(I) ---------------------------------------------------

void fit_nothing_more(CellCalibration&) {}

void fit_dilatancy_cells(CellCalibration& r) {
  const Pooled p = pool(r, &CellFields::I, &CellFields::phi, &CellFields::phi_se);
  r.dilatancy = fit_dilatancy(p.x, p.y, p.se);
  const DilatancyFit& d = *r.dilatancy;
  r.parameters.push_back({"rheology.phi_max", d.phi_max});
  r.parameters.push_back({"rheology.phi_min", d.phi_min});
  r.parameters.push_back({"rheology.I_phi", d.I_phi});
  check(r, d.status.converged, "the Phi(I) fit did not converge: " + d.status.message);
}

void fit_nonlocal_cells(CellCalibration& r) {
  std::vector<FluidityCells> sets;
  for (const CellFields& c : r.fields) sets.push_back(fluidity_cells(c));
  r.nonlocal = fit_nonlocal_amplitude(sets, r.mu, r.options.nonlocal_b, r.options.nonlocal_xi_max);
  r.parameters.push_back({"rheology.nonlocal_A", r.nonlocal->A});
  check(r, r.nonlocal->converged, "the nonlocal amplitude fit failed: " + r.nonlocal->message);
}

struct ModelFit {
  std::string model;
  void (*fit)(CellCalibration&);
};
const std::vector<ModelFit>& model_fits() {
  static const std::vector<ModelFit> table{{"mu_of_I", fit_nothing_more},
                                           {"mu_of_I_phi_of_I", fit_dilatancy_cells},
                                           // its Phi(I) only: K would need the cells' div u
                                           {"mu_of_I_dilatancy", fit_dilatancy_cells},
                                           {"nonlocal", fit_nonlocal_cells}};
  return table;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

}  // namespace

const FitParameter& CellCalibration::at(const std::string& key) const {
  for (const auto& p : parameters)
    if (p.key == key) return p.value;
  throw std::out_of_range("cell calibration (" + model + "): no parameter " + key);
}

const std::vector<std::string>& cell_calibration_models() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& m : model_fits()) n.push_back(m.model);
    return n;
  }();
  return names;
}

CellCalibration calibrate_cells(const std::vector<SourcedFields>& sets, const std::string& model,
                                const CellCalibrationOptions& o) {
  const auto entry = std::find_if(model_fits().begin(), model_fits().end(),
                                  [&](const ModelFit& m) { return m.model == model; });
  if (entry == model_fits().end())
    throw std::invalid_argument("cell calibration: unknown model '" + model + "' (one of " +
                                join(cell_calibration_models(), ", ") + ")");
  if (sets.empty()) throw std::invalid_argument("cell calibration: no fields given");
  CellCalibration r;
  r.model = model;
  r.options = o;
  for (const auto& s : sets) {
    r.fields.push_back(derive_cell_fields(*s.fields, s.source, o.cells));
    r.sources.push_back(s.source);
    r.cells_total += r.fields.back().grid.size();
    r.candidates += r.fields.back().candidates;
    r.flowing += r.fields.back().flowing_cells;
  }
  if (r.flowing < 4)
    throw std::runtime_error(join(r.sources, ", ") + ": only " + std::to_string(r.flowing) + " of " +
                             std::to_string(r.candidates) + " selected cells have a shear rate above " +
                             shortest_decimal(o.cells.min_shear_significance) +
                             " standard errors; the mu(I) fit needs at least 4");
  const Pooled p = pool(r, &CellFields::I, &CellFields::mu, &CellFields::mu_se);
  r.mu = fit_mu_of_I(p.x, p.y, p.se);
  r.parameters = {{"rheology.mu_s", r.mu.mu_s}, {"rheology.mu_2", r.mu.mu_2}, {"rheology.I0", r.mu.I0}};
  check(r, r.mu.status.converged, "the mu(I) fit did not converge: " + r.mu.status.message);
  entry->fit(r);
  for (const auto& q : r.parameters)
    check(r, finite(q.value), q.key + " has no finite value or standard error");
  return r;
}

// ---- outputs ----------------------------------------------------------------------------------

namespace {

nlohmann::json status_json(const FitStatus& s) {
  return {{"chi2", num(s.chi2)},
          {"dof", s.dof},
          {"chi2_per_dof", num(s.dof ? s.chi2 / static_cast<double>(s.dof) : std::nan(""))},
          {"cells", s.n_points},
          {"weighted", s.weighted},
          {"converged", s.converged},
          {"message", s.message},
          {"covariance", s.covariance}};
}

}  // namespace

nlohmann::json cell_calibration_json(const CellCalibration& r) {
  const FlowingCellOptions& sel = r.options.cells;
  nlohmann::json j;
  j["model"] = r.model;
  j["target"] = "cells";
  j["ok"] = r.ok;
  if (!r.ok) j["message"] = r.message;
  j["parameters"] = nlohmann::json::object();
  for (const auto& q : r.parameters) j["parameters"][q.key] = value_json(q.value);
  j["cells"] = {{"total", r.cells_total}, {"selected", r.candidates}, {"flowing", r.flowing}};
  nlohmann::json per = nlohmann::json::array();
  for (const CellFields& c : r.fields)
    per.push_back({{"source", c.source}, {"total", c.grid.size()}, {"selected", c.candidates}, {"flowing", c.flowing_cells}});
  j["cells"]["per_source"] = per;
  j["selection"] = {
      {"min_phi", sel.base.min_phi}, {"min_pressure", sel.base.min_pressure}, {"min_I", sel.base.min_I},
      {"max_I", sel.base.max_I}, {"wall_margin", sel.base.wall_margin},
      {"min_shear_significance", sel.min_shear_significance},
      {"rule", "selected: phi (else density) > min_phi, P > min_pressure [rho g d], I finite in [min_I, "
               "max_I], mu finite > 0, centre at least wall_margin [d] from the side walls and the base; "
               "flowing: selected and gammadot > min_shear_significance * stderr(gammadot), the stderr "
               "propagated from vx_stderr, vy_stderr (compare/calibration/cell_errors.hpp)"}};
  j["mu_of_I"] = status_json(r.mu.status);
  j["mu_of_I"]["law"] = "mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I), on the flowing cells, weights 1 / stderr(mu)^2";
  j["mu_of_I"]["I_range"] = {num(r.mu.I_min), num(r.mu.I_max)};
  if (r.dilatancy) {
    j["dilatancy"] = status_json(r.dilatancy->status);
    j["dilatancy"]["law"] = "Phi(I) = phi_max - (phi_max - phi_min) I / (I_phi + I), on the flowing cells, "
                            "weights 1 / stderr(phi)^2";
    j["dilatancy"]["I_range"] = {num(r.dilatancy->I_min), num(r.dilatancy->I_max)};
    j["dilatancy"]["slope_at_0"] = value_json(r.dilatancy->slope_at_0);
  }
  if (r.nonlocal) {
    const NonlocalFit& n = *r.nonlocal;
    j["nonlocal"] = {
        {"law", "g - xi^2 lap g = g_loc, g = gammadot / mu, g_loc = sqrt(p) (mu - mu_s) / (b mu), "
                "xi = min(A / sqrt(|mu - mu_s|), xi_max); A^2 minimises the errors-in-variables chi2 over the flowing "
                "cells with a 5-point Laplacian (compare/calibration/nonlocal_fit.hpp)"},
        {"A2", value_json(n.A2)},
        {"A_stderr_statistical", num(n.A_stat_error)},
        {"A_stderr_method", n.weighted ? "parametric bootstrap: every cell's gammadot, mu, p redrawn from its stderr, refitted"
                                       : "unweighted: chi2/dof / sum x^2"},
        {"A_stderr_from_mu_of_I", num(n.A_mu_error)},
        {"b", value_json(n.b_derived)},
        {"b_from", r.options.nonlocal_b > 0 ? "rheology.nonlocal_b" : "(mu_2 - mu_s) / I0 of the mu(I) fit"},
        {"xi_max", n.xi_max},
        {"centres", n.centres},
        {"cells_used", n.cells_used},
        {"cells_capped", n.cells_capped},
        {"laplacian_resolved", n.laplacian_resolved},
        {"chi2", num(n.chi2)},
        {"dof", n.dof},
        {"chi2_per_dof", num(n.dof ? n.chi2 / static_cast<double>(n.dof) : std::nan(""))},
        {"weighted", n.weighted},
        {"converged", n.converged},
        {"chi2_evaluations", n.chi2_evaluations},
        {"bootstrap", n.bootstrap},
        {"bootstrap_failed", n.bootstrap_failed},
        {"message", n.message}};
  }
  j["fixed"] = {{"rheology.nonlocal_xi_max", r.options.nonlocal_xi_max}, {"rheology.nonlocal_b", r.options.nonlocal_b}};
  if (r.case_rheology) {
    const RheologySpec& c = *r.case_rheology;
    j["case_rheology"] = {{"rheology.model", c.model},       {"rheology.mu_s", c.mu_s},
                          {"rheology.mu_2", c.mu_2},         {"rheology.I0", c.I0},
                          {"rheology.phi_max", c.phi_max},   {"rheology.phi_min", c.phi_min},
                          {"rheology.I_phi", c.I_phi},       {"rheology.nonlocal_A", c.nonlocal_A},
                          {"rheology.bulk_friction", c.bulk_friction}};
  }
  j["sources"] = r.sources;
  j["provenance"] = provenance_json();
  explain_nulls(j, {{"parameters.*", "the fit gave no finite value or standard error (see ok and message)"},
                    {"*chi2*", "the fit has no residual (no degrees of freedom) or did not run"},
                    {"nonlocal.*", "the nonlocal amplitude fit failed (see nonlocal.message)"},
                    {"*covariance*", "the fit gave no finite covariance"},
                    {"*I_range*", "no cells"}});
  return j;
}

std::string cell_calibration_toml(const CellCalibration& r) {
  const auto& sel = r.options.cells;
  std::string out = "# cell calibration (siloflow calibrate DIR --model " + r.model + ") from the DEM fields of " +
                    join(r.sources, ", ") + "\n";
  out += "# " + std::to_string(r.flowing) + " flowing cells of " + std::to_string(r.candidates) + " selected, " +
         std::to_string(r.cells_total) + " in all: gammadot > " + shortest_decimal(sel.min_shear_significance) +
         " stderr, phi > " + shortest_decimal(sel.base.min_phi) + ", P > " + shortest_decimal(sel.base.min_pressure) +
         " rho g d, I in [" + shortest_decimal(sel.base.min_I) + ", " + shortest_decimal(sel.base.max_I) + "], " +
         shortest_decimal(sel.base.wall_margin) + " d from the walls; errors: one standard error\n";
  if (!r.ok) out += "# WARNING: " + r.message + "\n";
  out += "[rheology]\n";
  out += "model = \"" + r.model + "\"\n";
  for (const auto& q : r.parameters)
    out += q.key.substr(q.key.find('.') + 1) + " = " + toml_float(q.value.value) + "  # +- " +
           shortest_decimal(q.value.error) + "\n";
  if (r.nonlocal) {
    out += "nonlocal_xi_max = " + toml_float(r.options.nonlocal_xi_max) + "  # not fitted\n";
    out += "nonlocal_b = " + toml_float(r.options.nonlocal_b) + "  # b = " + shortest_decimal(r.nonlocal->b_derived.value) +
           " +- " + shortest_decimal(r.nonlocal->b_derived.error) +
           (r.options.nonlocal_b > 0 ? " (fixed)\n" : " = (mu_2 - mu_s) / I0, as the fit of A used\n");
  }
  if (r.dilatancy) {
    // Not fitted, but the model refuses it below 2 (1 - mu_s) (Heyman et al. 2017, physics.md 11.2).
    const double mu_b = r.case_rheology ? r.case_rheology->bulk_friction : RheologySpec{}.bulk_friction;
    const double bound = 2 * (1 - r.mu.mu_s.value);
    out += "bulk_friction = " + toml_float(mu_b) + "  # not fitted (the case's); must exceed 2 (1 - mu_s) = " +
           shortest_decimal(bound) + "\n";
    if (!(mu_b > bound)) out += "# WARNING: bulk_friction is below that bound: raise it before using this block\n";
    if (!(r.dilatancy->phi_min.value < r.dilatancy->phi_max.value))
      out += "# WARNING: phi_min >= phi_max: no dilatancy in the DEM's cells; the model refuses this block\n";
  }
  return out;
}

std::string cell_calibration_csv(const CellCalibration& r) {
  // Per flowing cell; lap_g, g_loc and nonlocal only for the nonlocal model (nonlocal: "used" in
  // the fit of A, "capped" xi = xi_max, empty without a Laplacian). Columns: docs/outputs.md 7.1.
  std::vector<std::vector<const NonlocalCell*>> nl(r.fields.size());
  for (std::size_t s = 0; s < r.fields.size(); ++s) nl[s].assign(r.fields[s].grid.size(), nullptr);
  if (r.nonlocal)
    for (const NonlocalCell& c : r.nonlocal->cells) nl[c.set][c.k] = &c;
  std::ostringstream out;
  out << "source,x,y,I,mu,mu_stderr,gammadot,gammadot_stderr,phi,phi_stderr,P,P_stderr,g,lap_g,g_loc,nonlocal\n";
  const auto v = [&](double x) { out << shortest_decimal(x); };
  for (std::size_t s = 0; s < r.fields.size(); ++s) {
    const CellFields& c = r.fields[s];
    for (std::size_t j = 0; j < c.grid.ny; ++j)
      for (std::size_t i = 0; i < c.grid.nx; ++i) {
        const std::size_t k = c.grid.index(i, j);
        if (!c.flowing[k]) continue;
        out << s << ',';
        for (double x : {c.grid.x_centre(i), c.grid.y_centre(j), c.I[k], c.mu[k], c.mu_se[k], c.gammadot[k],
                         c.gammadot_se[k], c.phi[k], c.phi_se[k], c.P[k], c.P_se[k], granular_fluidity(c.gammadot[k], c.mu[k])}) {
          v(x);
          out << ',';
        }
        if (const NonlocalCell* n = nl[s][k]) {
          v(n->lap_g);
          out << ',';
          v(n->g_loc);
          out << ',' << (n->capped ? "capped" : "used");
        } else {
          out << ",,";
        }
        out << '\n';
      }
  }
  return out.str();
}

std::filesystem::path cell_calibration_dir(const std::filesystem::path& out_dir, const std::string& model) {
  return out_dir / "calibration" / model / "cells";
}

void write_cell_calibration(const CellCalibration& r, const std::filesystem::path& out_dir) {
  const auto dir = cell_calibration_dir(out_dir, r.model);
  write_file_atomically(dir / "calibration.json", cell_calibration_json(r).dump(2) + "\n");
  write_file_atomically(dir / "rheology.toml", cell_calibration_toml(r));
  write_file_atomically(dir / "cells.csv", cell_calibration_csv(r));
}

CellCalibration calibrate_cells_result_dirs(const std::vector<std::filesystem::path>& dirs,
                                            const std::filesystem::path& out_dir, const std::string& model,
                                            CellCalibrationOptions o) {
  const std::vector<FieldSet> fields = read_dem_fields(dirs);
  std::optional<RheologySpec> case_rheology;
  // A sweep's points share their [rheology]: the first point's stands for all.
  if (const auto case_file = dirs.front() / "case.toml"; std::filesystem::exists(case_file)) {
    case_rheology = load_case(case_file).rheology;
    o.nonlocal_xi_max = case_rheology->nonlocal_xi_max;
    o.nonlocal_b = case_rheology->nonlocal_b;
  }
  std::vector<SourcedFields> sets;
  for (std::size_t d = 0; d < dirs.size(); ++d) sets.push_back({&fields[d], (dirs[d] / "dem" / "fields.h5").string()});
  CellCalibration r = calibrate_cells(sets, model, o);
  r.case_rheology = case_rheology;
  write_cell_calibration(r, out_dir);
  return r;
}

}  // namespace silo
