#include "continuum/rheology_curves.hpp"

#include <cmath>
#include <string>

#include "compare/case/case_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "continuum/continuum_run.hpp"

namespace silo::continuum {

namespace {

bool is_rheology_key(const std::string& key) {
  for (const CaseKeyInfo& k : case_schema())
    if (k.section == "rheology" && k.key == key) return true;
  return false;
}

// The rheology keys of `params` ({"mu_2": 0.7} or {"rheology.mu_2": 0.7}) onto `values`.
void collect(const nlohmann::json& params, nlohmann::json& values) {
  if (!params.is_object()) return;
  for (const auto& [k, v] : params.items()) {
    const std::string key = k.rfind("rheology.", 0) == 0 ? k.substr(9) : k;
    if (key == "model" || !is_rheology_key(key)) continue;
    if (v.is_number() || v.is_string() || v.is_boolean()) values["rheology." + key] = v;
  }
}

}  // namespace

std::vector<double> curve_inertial_numbers() {
  std::vector<double> I;
  for (int k = 0; k <= 50; ++k) I.push_back(std::pow(10.0, -4.0 + k / 10.0));
  return I;
}

nlohmann::json rheology_curves(const RheologyModel& model) {
  nlohmann::json out = {{"model", model.name()}, {"parameters", model.parameters()},
                        {"sampled_by", "continuum/rheology_model.hpp: RheologyModel::friction(I), packing_fraction(I)"}};
  out["I"] = out["mu"] = out["phi"] = nlohmann::json::array();
  for (double I : curve_inertial_numbers()) {
    out["I"].push_back(I);
    out["mu"].push_back(number_or_null(model.friction(I)));
    out["phi"].push_back(number_or_null(model.packing_fraction(I)));
  }
  return out;
}

Case case_of_run(const std::filesystem::path& case_file, const silo::VerdictRun& run) {
  Case c = load_case(case_file);
  nlohmann::json values = nlohmann::json::object();
  if (!run.model.empty() && run.model != "unknown") values["rheology.model"] = run.model;
  collect(run.parameters, values);
  if (run.parameters.is_object() && run.parameters.contains("calibration") &&
      run.parameters["calibration"].is_object())
    collect(run.parameters["calibration"].value("parameters", nlohmann::json::object()), values);
  collect(run.fixed, values);
  apply_case_values(c, values, run.source);
  return c;
}

nlohmann::json verdict_run_curves(const std::filesystem::path& case_file, const silo::VerdictRun& run) {
  const Case c = case_of_run(case_file, run);
  const bool recorded = run.parameters.is_object() && run.parameters.contains("bulk_density") &&
                        run.parameters["bulk_density"].is_number();
  const double rho_b = recorded ? run.parameters["bulk_density"].get<double>() : bulk_density(c);
  return rheology_curves(*make_rheology_model(c, rho_b));
}

}  // namespace silo::continuum
