// `siloflow reanalyse DIR`: recomputes the silo analysis (transition point, the stresses at it,
// phi_bulk; compare/fields/silo_analysis.hpp) of existing results from their fields files with
// the current rules, e.g. after the transition rule changed, without rerunning anything.
//
// DIR is a result directory or a sweep directory (each point). Per result: dem/ from
// dem/fields.h5 (its base_stress table); continuum/ and continuum_calibrated/ from
// solver_fields.h5, the grid their own summaries were computed on; then compare/summary.json from
// the two summaries (keeping its rheology note). Each summary records what was done under
// "analysis"; the DEM's jackknife errors cannot be redone (the replicas are not kept), so y_t0's
// and sigma_yy(y_t0)'s errors become first-order ones from the fields' stderr
// (analysis_errors_from_fields). The fields files get the new summary in their attributes and
// their new transition table. Every file is rewritten atomically.
#include "compare/app/commands.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "compare/case/case_file.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/fields/silo_analysis.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/side_by_side.hpp"

namespace siloapp {

namespace fs = std::filesystem;

namespace {

constexpr const char* kRule =
    "transition point scanned up from the outlet row (compare/fields/transition_point.hpp, "
    "docs/physics.md section 7)";

nlohmann::json read_json_file(const fs::path& p) {
  std::ifstream in(p);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(p.string() + ": cannot parse: " + e.what());
  }
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

const silo::NamedTable& table(const std::vector<silo::NamedTable>& tables, const std::string& name,
                              const fs::path& file) {
  for (const auto& t : tables)
    if (t.name == name) return t;
  throw std::runtime_error(file.string() + ": no '" + name + "' table (not written by siloflow?)");
}

std::vector<double> column(const silo::NamedTable& t, const std::string& name, const fs::path& file) {
  for (std::size_t k = 0; k < t.column_names.size(); ++k)
    if (t.column_names[k] == name) return t.columns[k];
  throw std::runtime_error(file.string() + ": table '" + t.name + "' has no column '" + name + "'");
}

// Rewrites a fields file with `summary` (without per_run) in its attributes and, if given, a
// table replacing the one of its name (or added, for files written before it existed).
void rewrite_fields(const fs::path& h5, const nlohmann::json& summary, const silo::NamedTable* replaced) {
  nlohmann::json attrs;
  std::vector<silo::NamedTable> tables;
  const silo::FieldSet f = silo::read_fields_h5(h5, &attrs, &tables);
  attrs["summary"] = summary;
  attrs["summary"].erase("per_run");
  if (replaced) {
    bool found = false;
    for (auto& t : tables)
      if (t.name == replaced->name) {
        t = *replaced;
        found = true;
      }
    if (!found) tables.push_back(*replaced);
  }
  silo::write_fields_h5(h5, f, attrs, tables);
}

std::string change(const nlohmann::json& before, const nlohmann::json& after, const char* key) {
  std::ostringstream s;
  s << key << " " << before.value(key, nlohmann::json()).dump() << " -> " << after.value(key, nlohmann::json()).dump();
  return s.str();
}

void reanalyse_dem(const fs::path& dir, const silo::Case& c) {
  const fs::path h5 = dir / "dem" / "fields.h5", sum_path = dir / "dem" / "summary.json";
  nlohmann::json attrs;
  std::vector<silo::NamedTable> tables;
  const silo::FieldSet f = silo::read_fields_h5(h5, &attrs, &tables);
  const std::vector<double> base = column(table(tables, "base_stress", h5), "sigma_yy", h5);
  const silo::SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  const double critical = c.coarse_graining.critical_gradient;
  const silo::SiloAnalysis a = silo::analyse_silo(f, base, shape, critical);
  const silo::SiloAnalysisErrors e = silo::analysis_errors_from_fields(f, a, shape, critical);
  nlohmann::json s = read_json_file(sum_path);
  const nlohmann::json before = s;
  s["y_t_axis"] = num(a.y_t_axis);
  s["y_t_axis_stderr"] = num(e.y_t_axis);
  s["sigma_yy_at_y_t_axis"] = num(a.sigma_yy_at_y_t_axis);
  s["sigma_yy_at_y_t_axis_stderr"] = num(e.sigma_yy_at_y_t_axis);
  s["phi_bulk"] = num(a.phi_bulk);  // its region starts above y_t0; its stderr is kept
  s["analysis"] = {{"reanalysed_by", "siloflow reanalyse"}, {"rule", kRule},
                   {"errors", "y_t_axis and sigma_yy_at_y_t_axis: first order from the fields' stderr "
                              "(the jackknife needs the replicas, which are not kept); the other errors "
                              "as the run wrote them"},
                   {"before", {{"y_t_axis", before.value("y_t_axis", nlohmann::json())},
                               {"y_t_axis_stderr", before.value("y_t_axis_stderr", nlohmann::json())},
                               {"sigma_yy_at_y_t_axis", before.value("sigma_yy_at_y_t_axis", nlohmann::json())}}}};
  const silo::NamedTable transition = silo::transition_table(a);
  rewrite_fields(h5, s, &transition);
  silo::write_file_atomically(sum_path, s.dump(2) + "\n");
  std::cout << "  " << sum_path.string() << ": " << change(before, s, "y_t_axis") << ", "
            << change(before, s, "sigma_yy_at_y_t_axis") << "\n";
}

void reanalyse_continuum(const fs::path& dir, const std::string& side, const silo::Case& c) {
  const fs::path solver = dir / side / "solver_fields.h5", sum_path = dir / side / "summary.json";
  nlohmann::json attrs;
  std::vector<silo::NamedTable> tables;
  const silo::FieldSet f = silo::read_fields_h5(solver, &attrs, &tables);
  const std::vector<double> base = column(table(tables, "base_stress", solver), "sigma_yy", solver);
  const silo::SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  const silo::SiloAnalysis a = silo::analyse_silo(f, base, shape, c.coarse_graining.critical_gradient);
  nlohmann::json s = read_json_file(sum_path);
  const nlohmann::json before = s;
  s["y_t_axis"] = num(a.y_t_axis);
  s["sigma_yy_at_y_t_axis"] = num(a.sigma_yy_at_y_t_axis);
  s["analysis"] = {{"reanalysed_by", "siloflow reanalyse"}, {"rule", kRule},
                   {"before", {{"y_t_axis", before.value("y_t_axis", nlohmann::json())},
                               {"sigma_yy_at_y_t_axis", before.value("sigma_yy_at_y_t_axis", nlohmann::json())}}}};
  const silo::NamedTable transition = silo::transition_table(a);
  rewrite_fields(solver, s, &transition);
  if (fs::exists(dir / side / "fields.h5")) rewrite_fields(dir / side / "fields.h5", s, &transition);
  silo::write_file_atomically(sum_path, s.dump(2) + "\n");
  std::cout << "  " << sum_path.string() << ": " << change(before, s, "y_t_axis") << ", "
            << change(before, s, "sigma_yy_at_y_t_axis") << "\n";
}

void reanalyse_result(const fs::path& dir) {
  const fs::path case_file = dir / "case.toml";
  if (!fs::exists(case_file))
    throw silo::CaseError(case_file.string(), "(file)", "does not exist: not a result directory");
  const silo::Case c = silo::load_case(case_file);
  std::cout << "reanalyse " << dir.string() << "\n";
  if (c.silo.orifice <= 0) {
    std::cout << "  closed silo: no transition point, nothing to do\n";
    return;
  }
  const bool dem = fs::exists(dir / "dem" / "fields.h5") && fs::exists(dir / "dem" / "summary.json");
  if (dem) reanalyse_dem(dir, c);
  for (const char* side : {"continuum", "continuum_calibrated"})
    if (fs::exists(dir / side / "solver_fields.h5") && fs::exists(dir / side / "summary.json"))
      reanalyse_continuum(dir, side, c);
  const fs::path cmp = dir / "compare" / "summary.json";
  if (dem && fs::exists(cmp) && fs::exists(dir / "continuum" / "summary.json")) {
    const nlohmann::json old = read_json_file(cmp);
    nlohmann::json j = silo::compare_summaries(read_json_file(dir / "dem" / "summary.json"),
                                               read_json_file(dir / "continuum" / "summary.json"));
    if (old.contains("rheology")) j["rheology"] = old["rheology"];
    silo::write_file_atomically(cmp, j.dump(2) + "\n");
  }
}

}  // namespace

int cmd_reanalyse(const std::string& dir_arg) {
  const fs::path dir(dir_arg);
  if (fs::exists(dir / "sweep.json")) {
    for (const fs::path& point : sweep_point_dirs(dir))
      if (fs::exists(point / "case.toml")) reanalyse_result(point);
    std::cout << "rerun `siloflow sweep SWEEP` (nothing is rerun) to refit and redraw the sweep\n";
    return 0;
  }
  if (!fs::exists(dir / "case.toml"))
    throw silo::CaseError(dir.string(), "(directory)", "is neither a result directory (case.toml) nor a sweep "
                                                       "directory (sweep.json)");
  reanalyse_result(dir);
  std::cout << "rerun `siloflow report " << dir.string() << "` to redraw the figures\n";
  return 0;
}

}  // namespace siloapp
