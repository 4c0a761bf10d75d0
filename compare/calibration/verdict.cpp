#include "compare/calibration/verdict.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "compare/calibration/calibration_consistency.hpp"
#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/json_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/provenance.hpp"
#include "compare/side_by_side.hpp"
#include "compare/sweep/sweep_fits.hpp"

namespace silo {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The goal for a model that reproduces the DEM (issue 10, "Done when").
constexpr double kGoalMassFlow = 0.03;  // relative, at every point
constexpr double kGoalTransition = 2.0; // [d], y_t0
constexpr double kGoalK = 0.15;         // relative, K_base and K_t

double num(const nlohmann::json& j, const std::string& key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

nlohmann::json read_if(const fs::path& f) {
  if (!fs::exists(f)) return nullptr;
  return read_json_file(f);
}

// A continuum-summary-like object from a discharge calibration's evaluation of one point: its
// values, and as discretisation errors its own or else those of `fallback` (the start's 2h solves).
nlohmann::json summary_from(const nlohmann::json& point, const nlohmann::json& fallback) {
  nlohmann::json s = nlohmann::json::object();
  const nlohmann::json values = point.value("value", nlohmann::json::object());
  for (const auto& [k, v] : values.items()) s[k] = v;
  const nlohmann::json own = point.value("grid_error", nlohmann::json::object());
  const nlohmann::json start = fallback.value("grid_error", nlohmann::json::object());
  for (const std::string& k : verdict_quantities()) {
    double e = num(own, k);
    if (!std::isfinite(e)) e = num(start, k);
    s["grid_error"]["quantities"][k]["error"] = number_or_null(e);
  }
  return s;
}

std::vector<nlohmann::json> evaluation_summaries(const nlohmann::json& eval, const nlohmann::json& start,
                                                 const std::vector<fs::path>& point_dirs) {
  std::vector<nlohmann::json> out(point_dirs.size(), nullptr);
  const nlohmann::json pts = eval.value("points", nlohmann::json::array());
  const nlohmann::json spts = start.value("points", nlohmann::json::array());
  for (std::size_t i = 0; i < point_dirs.size(); ++i)
    for (std::size_t k = 0; k < pts.size(); ++k)
      if (fs::path(pts[k].value("dir", "")) == point_dirs[i] || pts[k].value("point", "") == point_dirs[i].filename().string())
        out[i] = summary_from(pts[k], k < spts.size() ? spts[k] : nlohmann::json::object());
  return out;
}

std::string model_of(const fs::path& point_dir) {
  try {
    return load_case(point_dir / "case.toml").rheology.model;
  } catch (const std::exception&) {
    return "unknown";
  }
}

}  // namespace

const std::vector<std::string>& verdict_quantities() {
  static const std::vector<std::string> q = {"mass_flow_rate", "y_t_axis", "sigma_yy_at_y_t_axis", "sigma_yy_base_mean"};
  return q;
}

std::vector<VerdictRun> find_verdict_runs(const fs::path& dir, const std::vector<fs::path>& point_dirs) {
  std::vector<VerdictRun> runs;
  for (const char* side : {"continuum", "continuum_calibrated"}) {
    VerdictRun r;
    r.kind = std::string(side) == "continuum" ? "case" : "sweep_calibrated";
    bool any = false;
    for (const auto& p : point_dirs) {
      nlohmann::json s = read_if(p / side / "summary.json");
      if (!s.is_null()) {
        any = true;
        if (r.parameters.is_null() && s.contains("rheology")) r.parameters = s["rheology"];
      }
      r.point_summaries.push_back(std::move(s));
    }
    if (!any) continue;
    r.model = model_of(point_dirs.front());
    if (r.kind == "sweep_calibrated" && r.parameters.is_object() && r.parameters.contains("model"))
      r.model = r.parameters["model"].get<std::string>();
    r.label = r.model + (r.kind == "case" ? " (case parameters)" : " (calibrated continuum: " + std::string(side) + "/)");
    r.source = std::string("POINT/") + side + "/summary.json";
    runs.push_back(std::move(r));
  }
  const fs::path cal = dir / "calibration";
  if (fs::is_directory(cal))
    for (const auto& e : fs::directory_iterator(cal)) {
      const fs::path f = e.path() / "discharge.json";
      if (!fs::exists(f)) continue;
      const nlohmann::json j = read_json_file(f);
      const std::string model = j.value("model", e.path().filename().string());
      nlohmann::json params = nlohmann::json::object();
      const nlohmann::json fitted = j.value("parameters", nlohmann::json::array());
      nlohmann::json start_params = nlohmann::json::object();
      const nlohmann::json fixed = j.contains("fixed") && j["fixed"].is_object() ? j["fixed"] : nlohmann::json::object();
      for (const auto& p : fitted) {
        params[p.value("key", "")] = p["value"];
        start_params[p.value("key", "")] = p["start"];
      }
      const std::string start_from = j.value("start_from", "");
      const bool from_case = start_from.find("the case's") != std::string::npos;
      // A start from the case's parameters is the model's literature run, listed unless the points'
      // own continuum/ already is one of the same model (a sweep run with continuum = false has none).
      const bool case_run_listed = std::any_of(runs.begin(), runs.end(), [&](const VerdictRun& r) {
        return r.kind == "case" && r.model == model;
      });
      if (j.contains("start") && !(from_case && case_run_listed)) {
        VerdictRun r;
        r.kind = from_case ? "case" : "cells";
        r.model = model;
        r.label = model + (from_case ? " (case parameters: the discharge calibration's start)"
                           : start_from.find("cell calibration") != std::string::npos ? " (cell-calibrated)"
                                                                                       : " (start file)");
        r.parameters = start_params;
        r.fixed = fixed;
        r.source = f.string() + " start (" + start_from + ")";
        r.point_summaries = evaluation_summaries(j["start"], j["start"], point_dirs);
        runs.push_back(std::move(r));
      }
      if (j.contains("final") && !j["parameters"].empty() && j["parameters"][0]["value"].is_number()) {
        VerdictRun r;
        r.kind = "discharge";
        r.model = model;
        std::string with;
        for (const auto& w : j.value("with", nlohmann::json::array()))
          with += (with.empty() ? " jointly with " : ", ") + w.get<std::string>();
        r.label = model + " (discharge-calibrated" + with + (j.value("status", "ok") == "ok" ? "" : ", " + j.value("status", "")) + ")";
        r.parameters = params;
        r.fixed = fixed;
        r.source = f.string() + " final";
        r.point_summaries = evaluation_summaries(j["final"], j.value("start", nlohmann::json::object()), point_dirs);
        runs.push_back(std::move(r));
      }
    }
  return runs;
}

nlohmann::json verdict_json(const std::vector<fs::path>& point_dirs, const std::vector<VerdictRun>& runs,
                            const VerdictCurves& curves) {
  // The DEM side and the points' geometry, read once.
  std::vector<SweepPointResult> base;
  for (const auto& p : point_dirs) {
    const Case c = load_case(p / "case.toml");
    base.push_back(load_sweep_point(p, c.silo.orifice, c.silo.fill_height, c.silo.width, c.contact.wall_friction,
                                    c.coarse_graining.critical_gradient));
  }
  nlohmann::json out;
  out["criterion"] =
      "per point: |continuum - DEM| <= 2 sqrt(stderr_DEM^2 + e_continuum^2), e_continuum the discretisation error "
      "|q(h) - q(2h)| (a calibration's final solves: that of its start); fits: the same with the fits' standard "
      "errors (sweep_comparison)";
  out["goal_definition"] = "m_f within 3 % of the DEM's at every point, |y_t0 - DEM| <= 2 d at every point, "
                           "K_base and K_t within 15 % (issue 10)";
  out["chi2_definition"] = "sum over points and the four per-point quantities of ((continuum - DEM) / combined "
                           "error)^2, where the combined error is finite; ranked by chi2 per term";
  out["runs"] = nlohmann::json::array();
  std::vector<std::pair<double, std::string>> rank;
  for (const auto& run : runs) {
    nlohmann::json rj = {{"label", run.label}, {"model", run.model}, {"kind", run.kind},
                         {"parameters", run.parameters}, {"source", run.source}};
    if (!run.fixed.empty()) rj["fixed"] = run.fixed;
    // The model's own mu(I) and Phi(I) (sampled by the continuum's code, passed in).
    rj["curves"] = nullptr;
    if (curves && !point_dirs.empty()) {
      try {
        rj["curves"] = curves(point_dirs.front() / "case.toml", run);
      } catch (const std::exception& e) {
        rj["curves_error"] = e.what();
      }
    }
    rj["points"] = nlohmann::json::array();
    double chi2 = 0, chi2_mf = 0;
    std::size_t terms = 0, agree = 0, compared = 0;
    bool mf_goal = true, yt_goal = true, any_mf = false, any_yt = false;
    std::vector<SweepPointResult> pts = base;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const nlohmann::json& s = i < run.point_summaries.size() ? run.point_summaries[i] : nlohmann::json();
      pts[i].continuum = SweepSide{};
      pts[i].continuum_calibrated = SweepSide{};
      if (s.is_object()) {
        pts[i].continuum.present = true;
        pts[i].continuum.summary = s;
      }
      nlohmann::json pj = {{"point", point_dirs[i].filename().string()},
                           {"orifice", pts[i].orifice},
                           {"fill_height", pts[i].fill_height}};
      const nlohmann::json& dem = pts[i].dem.summary;
      for (const std::string& k : verdict_quantities()) {
        const double e = s.is_object() ? continuum_discretisation_error(s, k) : kNaN;
        const nlohmann::json q = compare_quantity(num(dem, k), num(dem, k + "_stderr"), s.is_object() ? num(s, k) : kNaN,
                                                  kNaN, e);
        pj[k] = q;
        const double d = num(q["dem"], "value"), c = num(q["continuum"], "value"), ce = num(q, "combined_error");
        if (std::isfinite(d) && std::isfinite(c) && std::isfinite(ce) && ce > 0) {
          const double z = (c - d) / ce;
          chi2 += z * z;
          ++terms;
          if (k == "mass_flow_rate") chi2_mf += z * z;
        }
        if (q["agree"].is_boolean()) {
          ++compared;
          agree += q["agree"].get<bool>() ? 1 : 0;
        }
        if (k == "mass_flow_rate" && std::isfinite(d) && std::isfinite(c)) {
          any_mf = true;
          mf_goal = mf_goal && std::abs(c - d) <= kGoalMassFlow * std::abs(d);
        }
        if (k == "y_t_axis" && std::isfinite(d) && std::isfinite(c)) {
          any_yt = true;
          yt_goal = yt_goal && std::abs(c - d) <= kGoalTransition;
        }
      }
      rj["points"].push_back(pj);
    }
    const nlohmann::json cmp = sweep_comparison(sweep_fits(pts), "continuum");
    nlohmann::json fits = nlohmann::json::object();
    bool k_goal = true, any_k = false;
    for (const char* key : {"C_prime", "k", "K_base", "K_transition"}) {
      if (!cmp.contains(key)) continue;
      fits[key] = cmp[key];
      if (std::string(key).rfind("K_", 0) == 0) {
        const double d = num(cmp[key]["dem"], "value"), c = num(cmp[key]["continuum"], "value");
        if (std::isfinite(d) && std::isfinite(c)) {
          any_k = true;
          k_goal = k_goal && std::abs(c - d) <= kGoalK * std::abs(d);
        }
      }
    }
    rj["fits"] = fits;
    rj["chi2"] = chi2;
    rj["chi2_terms"] = terms;
    rj["chi2_per_term"] = number_or_null(terms ? chi2 / static_cast<double>(terms) : kNaN);
    rj["chi2_mass_flow_rate"] = chi2_mf;
    rj["agreeing"] = agree;
    rj["compared"] = compared;
    rj["goal"] = {{"m_f_within_3_percent", any_mf ? nlohmann::json(mf_goal) : nlohmann::json(nullptr)},
                  {"y_t0_within_2_d", any_yt ? nlohmann::json(yt_goal) : nlohmann::json(nullptr)},
                  {"K_within_15_percent", any_k ? nlohmann::json(k_goal) : nlohmann::json(nullptr)}};
    out["runs"].push_back(rj);
    rank.emplace_back(terms ? chi2 / static_cast<double>(terms) : std::numeric_limits<double>::infinity(), run.label);
  }
  std::stable_sort(rank.begin(), rank.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  out["ranking"] = nlohmann::json::array();
  for (const auto& [v, label] : rank) out["ranking"].push_back(label);
  out["provenance"] = provenance_json();
  explain_nulls(out, verdict_null_reasons(""));
  return out;
}

std::vector<NullReason> verdict_null_reasons(const std::string& prefix) {
  return {{prefix + "runs*.points*.continuum.stderr",
           "a continuum solve has no standard error; its error is the discretisation_error beside it"},
          {prefix + "runs*.goal.*", "no point (or no fit) has both a DEM and a continuum value of it"},
          {prefix + "runs*.chi2_per_term", "no quantity has both sides and a combined error"},
          {prefix + "runs*.fits.*", "the fit could not be made on one side (a single point, or see compare/fits.json)"},
          {prefix + "runs*.points*", "the side has no value there: see that side's summary warnings"},
          {prefix + "runs*.parameters*", "not recorded by the run's summary"},
          {prefix + "runs*.curves", "the model curves were not sampled: curves_error says why, or the verdict was "
                                    "made without the continuum's rheology models"},
          {prefix + "runs*.curves.*", "the model gives no finite value there"},
          {prefix + "calibration_consistency*.largest_abs_z", "nothing was compared (its reason says why)"},
          {prefix + "calibration_consistency*.parameters*",
           "one of the calibrations has no value or standard error for the parameter (see its calibration file)"}};
}

nlohmann::json calibration_consistency(const fs::path& dir) {
  std::vector<std::pair<std::string, nlohmann::json>> found;
  const fs::path cal = dir / "calibration";
  if (fs::is_directory(cal))
    for (const auto& e : fs::directory_iterator(cal)) {
      const nlohmann::json j = read_if(e.path() / "discharge.json");
      if (!j.is_object()) continue;
      // Computed from the files as they are now (a cell calibration made after the discharge one
      // counts).
      nlohmann::json c = cell_consistency_of(e.path(), j);
      c["model"] = j.value("model", e.path().filename().string());
      found.emplace_back(c["model"].get<std::string>(), std::move(c));
    }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  nlohmann::json out = nlohmann::json::array();
  for (auto& [model, c] : found) out.push_back(std::move(c));
  return out;
}

nlohmann::json summary_verdict(const fs::path& dir, const std::vector<fs::path>& point_dirs,
                               const std::vector<VerdictRun>& runs, const VerdictCurves& curves) {
  nlohmann::json v = verdict_json(point_dirs, runs, curves);
  v["calibration_consistency"] = calibration_consistency(dir);
  v.erase("warnings");  // explained in the summary's own warnings, under "verdict."
  return v;
}

nlohmann::json write_verdict(const fs::path& dir, const std::vector<fs::path>& point_dirs,
                             const VerdictCurves& curves) {
  nlohmann::json v = summary_verdict(dir, point_dirs, find_verdict_runs(dir, point_dirs), curves);
  const fs::path f = dir / "compare" / "summary.json";
  nlohmann::json s = fs::exists(f) ? read_json_file(f) : nlohmann::json::object();
  s["verdict"] = v;
  explain_nulls(s, verdict_null_reasons("verdict."));
  write_file_atomically(f, s.dump(2) + "\n");
  return v;
}

}  // namespace silo
