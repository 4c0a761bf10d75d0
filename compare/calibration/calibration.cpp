// mu(I) calibration from coarse-grained DEM fields; the selection and weighting rules are in the
// header.
#include "compare/calibration/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "compare/calibration/cell_selection.hpp"
#include "compare/case/case_file.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/provenance.hpp"

namespace silo {

namespace {

nlohmann::json num(double v) { return number_or_null(v); }

// Appends the cells of `fields` that pass the selection (cell_selection.hpp's candidates) to r.I,
// r.mu, r.mu_stderr; clears `weighted` when a selected cell has no usable stderr.
void select_cells(const FieldSet& fields, const std::string& source, const CalibrationOptions& o,
                  CalibrationResult& r, bool& weighted) {
  const CellFields c = derive_cell_fields(fields, source, {o, std::numeric_limits<double>::quiet_NaN()}, false);
  r.cells_total += c.grid.size();
  for (std::size_t k = 0; k < c.grid.size(); ++k) {
    if (!c.candidate[k]) continue;
    r.I.push_back(c.I[k]);
    r.mu.push_back(c.mu[k]);
    r.cell_source.push_back(r.sources.size());
    r.mu_stderr.push_back(c.mu_se[k]);
    weighted = weighted && std::isfinite(c.mu_se[k]) && c.mu_se[k] > 0;
  }
}

}  // namespace

CalibrationResult calibrate_mu_of_I(const std::vector<SourcedFields>& sets, const CalibrationOptions& o) {
  if (sets.empty()) throw std::runtime_error("mu(I) calibration: no fields given");
  CalibrationResult r;
  r.options = o;
  bool weighted = true;
  for (const auto& s : sets) {
    select_cells(*s.fields, s.source, o, r, weighted);
    r.source += (r.source.empty() ? "" : ", ") + s.source;
    r.sources.push_back(s.source);
  }
  r.cells_used = r.I.size();
  if (!weighted) r.mu_stderr.clear();
  if (r.cells_used < 4)
    throw std::runtime_error(r.source + ": only " + std::to_string(r.cells_used) +
                             " cells pass the calibration selection (phi > " + std::to_string(o.min_phi) +
                             ", P > " + std::to_string(o.min_pressure) + ", I in [" + std::to_string(o.min_I) +
                             ", " + std::to_string(o.max_I) + "]); mu(I) needs at least 4");
  r.fit = fit_mu_of_I(r.I, r.mu, r.mu_stderr);
  return r;
}

CalibrationResult calibrate_mu_of_I(const FieldSet& fields, const std::string& source,
                                    const CalibrationOptions& o) {
  return calibrate_mu_of_I(std::vector<SourcedFields>{{&fields, source}}, o);
}

namespace {

// mu(I) of the fit and of the case on 200 logarithmically spaced I over the selected cells' range.
nlohmann::json mu_of_I_curves(const CalibrationResult& r, bool case_known) {
  constexpr int kPoints = 200;
  nlohmann::json c = {{"I", nlohmann::json::array()}, {"mu_fit", nlohmann::json::array()}};
  if (case_known) c["mu_case"] = nlohmann::json::array();
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (double I : r.I)
    if (I > 0) {
      lo = std::min(lo, I);
      hi = std::max(hi, I);
    }
  if (!(hi > 0)) return c;
  for (int k = 0; k < kPoints; ++k) {
    const double I = lo * std::pow(hi / lo, static_cast<double>(k) / (kPoints - 1));
    c["I"].push_back(I);
    c["mu_fit"].push_back(num(mu_of_I(I, r.fit.mu_s.value, r.fit.mu_2.value, r.fit.I0.value)));
    if (case_known) c["mu_case"].push_back(mu_of_I(I, r.case_mu_s, r.case_mu_2, r.case_I0));
  }
  return c;
}

}  // namespace

nlohmann::json calibration_json(const CalibrationResult& r) {
  const auto pe = [](const FitParameter& p) { return nlohmann::json{{"value", num(p.value)}, {"stderr", num(p.error)}}; };
  const FitStatus& s = r.fit.status;
  nlohmann::json j;
  j["model"] = "mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I)";
  j["source"] = r.source;
  j["sources"] = r.sources;
  j["mu_s"] = pe(r.fit.mu_s);
  j["mu_2"] = pe(r.fit.mu_2);
  j["I0"] = pe(r.fit.I0);
  j["I_range"] = {num(r.fit.I_min), num(r.fit.I_max)};
  j["cells_used"] = r.cells_used;
  j["cells_total"] = r.cells_total;
  j["chi2"] = num(s.chi2);
  j["dof"] = s.dof;
  j["chi2_per_dof"] = num(s.dof ? s.chi2 / static_cast<double>(s.dof) : std::nan(""));
  j["weighted"] = s.weighted;
  j["converged"] = s.converged;
  if (!s.converged) j["message"] = s.message;
  j["selection"] = {
      {"min_phi", r.options.min_phi}, {"min_pressure", r.options.min_pressure},
      {"min_I", r.options.min_I}, {"max_I", r.options.max_I}, {"wall_margin", r.options.wall_margin},
      {"rule", "cells with phi (else density) > min_phi, P > min_pressure [rho g d], I finite in "
               "[min_I, max_I], mu finite > 0, centre at least wall_margin [d] from the side walls "
               "and the base; mu = |dev sigma| / P and I from compare/fields/derived_fields.hpp"},
      {"weights", s.weighted ? "1 / stderr(mu)^2, stderr propagated from the sigma_* stderr fields"
                             : "none (some cell had no stderr): covariance scaled by chi2/dof"}};
  const bool case_known = std::isfinite(r.case_mu_s) && std::isfinite(r.case_mu_2) && std::isfinite(r.case_I0);
  if (case_known) j["case_rheology"] = {{"mu_s", r.case_mu_s}, {"mu_2", r.case_mu_2}, {"I0", r.case_I0}};
  j["curves"] = mu_of_I_curves(r, case_known);
  j["provenance"] = provenance_json();
  explain_nulls(j, {{"*.stderr", "the fit's covariance gave no finite standard error"},
                    {"chi2*", "the fit has no residual (no degrees of freedom)"},
                    {"curves.mu_fit*", "the fitted parameters are not finite"}});
  return j;
}

namespace {

// The selected cells, one per line after the header; mu_stderr is empty when the fit was
// unweighted; source indexes calibration.json's sources.
std::string cells_csv(const CalibrationResult& r) {
  std::ostringstream out;
  out.precision(17);
  out << "I,mu,mu_stderr,source\n";  // the columns are described in docs/outputs.md section 7
  for (std::size_t k = 0; k < r.I.size(); ++k) {
    out << r.I[k] << ',' << r.mu[k] << ',';
    if (!r.mu_stderr.empty()) out << r.mu_stderr[k];
    out << ',' << r.cell_source[k] << '\n';
  }
  return out.str();
}

}  // namespace

std::vector<FieldSet> read_dem_fields(const std::vector<std::filesystem::path>& dirs) {
  std::vector<FieldSet> fields;
  fields.reserve(dirs.size());
  for (const auto& dir : dirs) {
    const auto h5 = dir / "dem" / "fields.h5";
    if (!std::filesystem::exists(h5))
      throw CaseError(h5.string(), "(file)", "does not exist: not a DEM result directory (run "
                      "`siloflow dem CASE --out " + dir.string() + "` first)");
    fields.push_back(read_fields_h5(h5));
  }
  return fields;
}

CalibrationResult calibrate_result_dirs(const std::vector<std::filesystem::path>& dirs,
                                        const std::filesystem::path& out_dir, const CalibrationOptions& o) {
  const std::vector<FieldSet> fields = read_dem_fields(dirs);
  std::vector<SourcedFields> sets;
  for (std::size_t d = 0; d < dirs.size(); ++d)
    sets.push_back({&fields[d], (dirs[d] / "dem" / "fields.h5").string()});
  CalibrationResult r = calibrate_mu_of_I(sets, o);
  // The case's mu(I), to draw beside the fit: a sweep's points share their [rheology].
  if (const auto case_file = dirs.front() / "case.toml"; std::filesystem::exists(case_file)) {
    const Case c = load_case(case_file);
    r.case_mu_s = c.rheology.mu_s;
    r.case_mu_2 = c.rheology.mu_2;
    r.case_I0 = c.rheology.I0;
  }
  std::string toml = "# mu(I) calibrated by siloflow from the DEM fields of " + std::to_string(dirs.size()) +
                     " result director" + (dirs.size() == 1 ? "y" : "ies") + ": " + r.source + "\n";
  toml += "# " + std::to_string(r.cells_used) + " of " + std::to_string(r.cells_total) +
          " cells: phi > " + nlohmann::json(o.min_phi).dump() + ", P > " + nlohmann::json(o.min_pressure).dump() +
          " rho g d, I in [" + nlohmann::json(o.min_I).dump() + ", " + nlohmann::json(o.max_I).dump() +
          "], at least " + nlohmann::json(o.wall_margin).dump() + " d from the side walls and the base\n";
  toml += "# paste this block into a case file (or run `siloflow run CASE --calibrated`)\n";
  toml += rheology_toml(r.fit);
  write_file_atomically(out_dir / "calibration" / "rheology.toml", toml);
  write_file_atomically(out_dir / "calibration" / "calibration.json", calibration_json(r).dump(2) + "\n");
  write_file_atomically(out_dir / "calibration" / "cells.csv", cells_csv(r));
  return r;
}

CalibrationResult calibrate_result_dir(const std::filesystem::path& dir, const CalibrationOptions& o) {
  return calibrate_result_dirs({dir}, dir, o);
}

}  // namespace silo
