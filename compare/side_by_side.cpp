#include "compare/side_by_side.hpp"

#include <cmath>
#include <string>

#include "compare/fields/outlet_profile.hpp"
#include "compare/io/provenance.hpp"

namespace silo {

namespace {

double number_or_nan(const nlohmann::json& j, const std::string& key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nan("");
  return j[key].get<double>();
}

}  // namespace

double continuum_discretisation_error(const nlohmann::json& continuum, const std::string& key) {
  if (!continuum.is_object() || !continuum.contains("grid_error")) return std::nan("");
  const nlohmann::json& g = continuum.at("grid_error");
  if (!g.is_object() || !g.contains("quantities") || !g.at("quantities").is_object()) return std::nan("");
  const nlohmann::json& q = g.at("quantities");
  return q.contains(key) ? number_or_nan(q.at(key), "error") : std::nan("");
}

nlohmann::json compare_quantity(double d, double de, double c, double ce, double cd) {
  const auto sq = [](double e) { return std::isfinite(e) ? e * e : 0.0; };
  const double combined = std::sqrt(sq(de) + sq(ce) + sq(cd));
  nlohmann::json q;
  q["dem"] = {{"value", number_or_null(d)}, {"stderr", number_or_null(de)}};
  q["continuum"] = {{"value", number_or_null(c)}, {"stderr", number_or_null(ce)}};
  if (std::isfinite(cd)) q["continuum"]["discretisation_error"] = cd;
  q["ratio"] = number_or_null(c / d);
  q["difference"] = number_or_null(c - d);
  q["combined_error"] = number_or_null(combined > 0 ? combined : std::nan(""));
  if (std::isfinite(d) && std::isfinite(c) && combined > 0)
    q["agree"] = std::fabs(c - d) <= 2 * combined;
  else
    q["agree"] = nullptr;
  return q;
}

nlohmann::json compare_summaries(const nlohmann::json& dem, const nlohmann::json& continuum) {
  nlohmann::json out;
  out["agreement_criterion"] =
      "|continuum - DEM| <= 2 sqrt(stderr_DEM^2 + e_continuum^2), e_continuum = the continuum's "
      "discretisation error abs(q(h) - q(2h)) (its summary's grid_error; null: the DEM's error alone)";
  for (const char* key : kComparedQuantities) {
    const std::string err = std::string(key) + "_stderr";
    const double e = continuum_discretisation_error(continuum, key);
    out[key] = compare_quantity(number_or_nan(dem, key), number_or_nan(dem, err), number_or_nan(continuum, key),
                                std::nan(""), e);
    out[key]["continuum"]["discretisation_error"] = number_or_null(e);  // null too: every summary has the key
  }
  out["outlet"] = compare_outlets(dem, continuum);
  out["provenance"] = provenance_json();
  std::vector<NullReason> reasons = outlet_comparison_null_reasons(dem, continuum);
  for (NullReason& r : comparison_null_reasons("the warnings of dem/summary.json",
                                               "the warnings of continuum/summary.json", true))
    reasons.push_back(std::move(r));
  explain_nulls(out, reasons);
  return out;
}

namespace {

const nlohmann::json& outlet_of(const nlohmann::json& summary) {
  static const nlohmann::json none = nlohmann::json::object();
  return summary.is_object() && summary.contains("outlet") && summary.at("outlet").is_object() ? summary.at("outlet")
                                                                                              : none;
}

// {value, stderr} of a ratio c / d whose error is the DEM's alone: first order, |r| e_d / |d|.
nlohmann::json ratio_entry(double c, double d, double d_stderr) {
  const double r = c / d;
  return {{"value", number_or_null(r)}, {"stderr", number_or_null(std::fabs(r) * d_stderr / std::fabs(d))}};
}

}  // namespace

nlohmann::json compare_outlets(const nlohmann::json& dem, const nlohmann::json& continuum) {
  const nlohmann::json& d = outlet_of(dem);
  const nlohmann::json& c = outlet_of(continuum);
  nlohmann::json out;
  out["definition"] = kOutletDefinition;
  out["profiles"] = "/profiles/outlet of dem/fields.h5 and continuum/fields.h5";
  const auto val = [](const nlohmann::json& j, const std::string& key) { return number_or_nan(j, key); };
  for (const char* key : kOutletQuantities)
    out[key] = compare_quantity(val(d, key), val(d, std::string(key) + "_stderr"), val(c, key), std::nan(""));
  const double qd = val(d, "flux"), qc = val(c, "flux");
  const double pd = val(d, "phi_flux_weighted"), pc = val(c, "phi_flux_weighted");
  const double vd = val(d, "velocity_integral"), vc = val(c, "velocity_integral");
  // Q = phi_Q V on each side, so Q_c / Q_d = (phi_Q,c / phi_Q,d) (V_c / V_d) exactly.
  out["decomposition"] = {
      {"flux_ratio", ratio_entry(qc, qd, val(d, "flux_stderr"))},
      {"density_factor", ratio_entry(pc, pd, val(d, "phi_flux_weighted_stderr"))},
      {"velocity_factor", ratio_entry(vc, vd, val(d, "velocity_integral_stderr"))},
      {"product_minus_flux_ratio", number_or_null((pc / pd) * (vc / vd) - qc / qd)},
      {"definition",
       "flux_ratio = Q_c / Q_d = density_factor x velocity_factor; density_factor = phi_flux_weighted_c / "
       "phi_flux_weighted_d; velocity_factor = velocity_integral_c / velocity_integral_d (= v_y_mean_c / "
       "v_y_mean_d: the same columns); stderr: first order from the DEM's jackknife error alone (the "
       "continuum is deterministic), the three not independent; product_minus_flux_ratio: round-off"}};
  return out;
}

std::vector<NullReason> outlet_comparison_null_reasons(const nlohmann::json& dem, const nlohmann::json& continuum) {
  std::vector<NullReason> r;
  const auto missing = [](const nlohmann::json& s, const std::string& file) {
    return outlet_of(s).empty() ? file + " has no \"outlet\" object (written by a siloflow before the outlet "
                                         "profiles: rerun that side)"
                                : std::string();
  };
  const std::string md = missing(dem, "dem/summary.json"), mc = missing(continuum, "continuum/summary.json");
  if (!md.empty()) r.push_back({"outlet.*.dem.*", md});
  if (!mc.empty()) r.push_back({"outlet.*.continuum.value", mc});
  const std::string either = !md.empty() ? md : mc;
  if (!either.empty()) r.push_back({"outlet.*", either});
  r.push_back({"outlet.decomposition.*.stderr", "the DEM side has no standard error of that integral, or the value is null"});
  r.push_back({"outlet.decomposition.*", "a ratio needs both sides' integrals (see the warnings of dem/summary.json "
                                         "and continuum/summary.json) and a DEM value other than 0"});
  return r;
}

std::vector<NullReason> comparison_null_reasons(const std::string& dem_source,
                                                const std::string& continuum_source,
                                                bool continuum_deterministic) {
  std::vector<NullReason> r{
      {"*.dem.value", "the DEM side has no value (see " + dem_source + ")"},
      {"*.dem.stderr", "the DEM side has no standard error (see " + dem_source + ")"},
      {"*.continuum.value", "the continuum side has no value (see " + continuum_source + ")"}};
  if (continuum_deterministic)
    r.push_back({"*.continuum.stderr", "the continuum is deterministic: it has no statistical error"});
  r.push_back({"*.continuum.stderr", "the continuum side has no standard error (see " + continuum_source + ")"});
  r.push_back({"*.ratio", "the ratio needs both values and a DEM value other than 0"});
  r.push_back({"*.difference", "the difference needs both values"});
  r.push_back({"*.continuum.discretisation_error",
               "the continuum has no grid error estimate (see its grid_error.reason in " + continuum_source + ")"});
  r.push_back({"*.combined_error", "neither side has an error (DEM standard error, continuum discretisation error)"});
  r.push_back({"*.agree", "the agreement test needs both values and an error on at least one side"});
  return r;
}

}  // namespace silo
