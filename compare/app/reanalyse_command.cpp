// `siloflow reanalyse DIR`: recomputes the silo analysis (transition point, the stresses at it,
// phi_bulk; compare/fields/silo_analysis.hpp) of existing results from their fields files with
// the current rules, e.g. after the transition rule changed, without rerunning anything.
//
// DIR is a result directory or a sweep directory (each point). Per result: dem/ from
// dem/fields.h5 (its base_stress table); continuum/ and continuum_calibrated/ from
// solver_fields.h5, the grid their own summaries were computed on; then compare/summary.json from
// the new summaries as `run` writes it (rewrite_comparison). Each summary records what was done under
// "analysis"; the DEM's jackknife errors cannot be redone (the replicas are not kept), so y_t0's
// and sigma_yy(y_t0)'s errors become first-order ones from the fields' stderr
// (analysis_errors_from_fields). The fields files get the new summary in their attributes and
// their new transition table, and gammadot_over_mu where they were written before it existed
// (add_gammadot_over_mu, from the file's own shear_rate and mu_effective). Every file is rewritten
// atomically.
#include "compare/app/commands.hpp"
#include "compare/app/result_summary.hpp"

#include <cmath>
#include <iostream>
#include <sstream>

#include "compare/case/case_file.hpp"
#include "compare/fields/derived_fields.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/fields/silo_analysis.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/json_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/provenance.hpp"
#include "compare/side_by_side.hpp"

namespace siloapp {

namespace fs = std::filesystem;

namespace {

constexpr const char* kRule =
    "transition point scanned up from the outlet row (compare/fields/transition_point.hpp, "
    "docs/physics.md section 7)";

nlohmann::json num(double v) { return silo::number_or_null(v); }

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

// A fields file as read, to be written back with a new summary and transition table.
struct FieldsFile {
  fs::path path;
  silo::FieldSet fields;
  nlohmann::json attrs;
  std::vector<silo::NamedTable> tables;
};

FieldsFile read_fields_file(const fs::path& path) {
  FieldsFile f{path, {}, {}, {}};
  f.fields = silo::read_fields_h5(path, &f.attrs, &f.tables);
  return f;
}

// Writes the file back with `summary` (without per_run) in its attributes and `transition`
// replacing the table of its name (or added, for files written before the continuum had one).
void write_back(FieldsFile& f, const nlohmann::json& summary, const silo::NamedTable& transition) {
  f.attrs["summary"] = summary;
  f.attrs["summary"].erase("per_run");
  bool found = false;
  for (auto& t : f.tables)
    if (t.name == transition.name) {
      t = transition;
      found = true;
    }
  if (!found) f.tables.push_back(transition);
  if (!f.fields.has("gammadot_over_mu")) silo::add_gammadot_over_mu(f.fields);
  silo::write_fields_h5(f.path, f.fields, f.attrs, f.tables);
}

std::string change(const nlohmann::json& before, const nlohmann::json& after, const char* key) {
  std::ostringstream s;
  s << key << " " << before.value(key, nlohmann::json()).dump() << " -> " << after.value(key, nlohmann::json()).dump();
  return s.str();
}

nlohmann::json old_value(const nlohmann::json& j, const char* key) { return j.value(key, nlohmann::json()); }

// One side of a result: analysed from `analysed` (the file its summary was computed from: the
// DEM's fields.h5, the continuum's solver_fields.h5), every fields file of the side rewritten. The
// DEM side also gets first-order errors and its phi_bulk (whose region starts above y_t0).
void reanalyse_side(const fs::path& dir, const std::string& side, const std::string& analysed,
                    const silo::Case& c) {
  const bool dem = side == "dem";
  const fs::path sum_path = dir / side / "summary.json";
  std::vector<FieldsFile> files{read_fields_file(dir / side / analysed)};
  if (!dem && fs::exists(dir / side / "fields.h5")) files.push_back(read_fields_file(dir / side / "fields.h5"));
  const FieldsFile& src = files.front();
  const std::vector<double> base = column(table(src.tables, "base_stress", src.path), "sigma_yy", src.path);
  const silo::SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  const double critical = c.coarse_graining.critical_gradient;
  const silo::SiloAnalysis a = silo::analyse_silo(src.fields, base, shape, critical);
  nlohmann::json s = silo::read_json_file(sum_path);
  const nlohmann::json before = s;
  s["y_t_axis"] = num(a.y_t_axis);
  s["sigma_yy_at_y_t_axis"] = num(a.sigma_yy_at_y_t_axis);
  nlohmann::json was = {{"y_t_axis", old_value(before, "y_t_axis")},
                        {"sigma_yy_at_y_t_axis", old_value(before, "sigma_yy_at_y_t_axis")}};
  s["analysis"] = {{"reanalysed_by", "siloflow reanalyse"}, {"rule", kRule}};
  if (dem) {
    const silo::SiloAnalysisErrors e = silo::analysis_errors_from_fields(src.fields, a, shape, critical);
    s["y_t_axis_stderr"] = num(e.y_t_axis);
    s["sigma_yy_at_y_t_axis_stderr"] = num(e.sigma_yy_at_y_t_axis);
    s["phi_bulk"] = num(a.phi_bulk);  // its stderr is kept
    was["y_t_axis_stderr"] = old_value(before, "y_t_axis_stderr");
    s["analysis"]["errors"] = "y_t_axis and sigma_yy_at_y_t_axis: first order from the fields' stderr (the "
                              "jackknife needs the replicas, which are not kept); the other errors as the "
                              "run wrote them";
  }
  s["analysis"]["before"] = was;
  s["analysis"]["provenance"] = silo::provenance_json();  // the code that reanalysed; "provenance" made the run
  std::vector<silo::NullReason> reasons = silo::analysis_null_reasons(src.fields, a, shape, critical, dem);
  reasons.push_back({"analysis.before.*", "it was null before this reanalysis too (the run's own warnings said why)"});
  if (dem)
    for (const char* key : {"y_t_axis", "sigma_yy_at_y_t_axis"})
      reasons.push_back({std::string(key) + "_stderr",
                         s[key].is_number() ? "the fields file has no stderr to propagate (first-order error)"
                                            : std::string(key) + " is null"});
  for (const auto& w : silo::explain_nulls(s, reasons)) std::cerr << "warning: " << sum_path.string() << ": " << w << "\n";
  const silo::NamedTable transition = silo::transition_table(a);
  for (FieldsFile& f : files) write_back(f, s, transition);
  silo::write_file_atomically(sum_path, s.dump(2) + "\n");
  std::cout << "  " << sum_path.string() << ": " << change(before, s, "y_t_axis") << ", "
            << change(before, s, "sigma_yy_at_y_t_axis") << "\n";
}

// DIR/compare/summary.json again from the reanalysed summaries, with every part the old one had:
// the numbers recomputed (the comparison, "calibrated", the verdict), the notes only the run that
// wrote it knew kept (the rheology notes, the verdict's run labels).
void rewrite_comparison(const fs::path& dir) {
  const fs::path cmp = dir / "compare" / "summary.json";
  const nlohmann::json old = silo::read_json_file(cmp);
  const nlohmann::json dem = silo::read_json_file(dir / "dem" / "summary.json");
  nlohmann::json j = silo::compare_summaries(dem, silo::read_json_file(dir / "continuum" / "summary.json"));
  if (old.contains("rheology")) j["rheology"] = old["rheology"];
  if (old.contains("calibrated")) {
    const nlohmann::json& was = old["calibrated"];
    const fs::path side = dir / "continuum_calibrated" / "summary.json";
    if (was.contains("failed"))
      j["calibrated"] = was;  // the calibration could not fit: nothing was solved, it holds notes only
    else if (fs::exists(side))
      j["calibrated"] = calibrated_comparison(dem, silo::read_json_file(side), was.value("rheology", nlohmann::json()));
    else
      std::cerr << "warning: " << side.string() << " is gone: compare/summary.json loses its \"calibrated\" part\n";
  }
  const bool verdict = old.contains("verdict");
  complete_result_summary(dir, j, dem, verdict, verdict ? verdict_labels_of(old["verdict"]) : VerdictLabels{});
  silo::write_file_atomically(cmp, j.dump(2) + "\n");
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
  if (dem) reanalyse_side(dir, "dem", "fields.h5", c);
  for (const char* side : {"continuum", "continuum_calibrated"})
    if (fs::exists(dir / side / "solver_fields.h5") && fs::exists(dir / side / "summary.json"))
      reanalyse_side(dir, side, "solver_fields.h5", c);
  if (dem && fs::exists(dir / "compare" / "summary.json") && fs::exists(dir / "continuum" / "summary.json"))
    rewrite_comparison(dir);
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
