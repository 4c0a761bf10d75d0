#include "compare/calibration/calibration_consistency.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "compare/io/json_file.hpp"
#include "compare/io/null_warnings.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kConsistentZ = 2.0;  // two combined standard errors, as the verdict's agreement test

double number_at(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

struct FittedParameter {
  std::string key;
  double value = 0, stderr_ = 0;
};

nlohmann::json consistency(const nlohmann::json& cells, const std::filesystem::path& cells_file,
                           const std::vector<FittedParameter>& fitted, const std::string& why_none,
                           const std::map<std::string, double>& held) {
  nlohmann::json out = {{"criterion", "per free parameter z = (discharge - cells) / sqrt(stderr_discharge^2 + "
                                      "stderr_cells^2), the errors taken as independent; consistent when |z| <= 2"},
                        {"cell_calibration", cells_file.string()},
                        {"parameters", nlohmann::json::array()},
                        {"held", nlohmann::json::array()},
                        {"largest_abs_z", nullptr}};
  if (!cells.is_object() || !cells.contains("parameters") || !cells["parameters"].is_object()) {
    out["status"] = "not_compared";
    out["reason"] = "no cell calibration (siloflow calibrate DIR --model MODEL)";
    return out;
  }
  if (fitted.empty()) {
    out["status"] = "not_compared";
    out["reason"] = "the discharge calibration has no parameters (" + why_none + ")";
    return out;
  }
  const nlohmann::json& cp = cells["parameters"];
  double largest = -1;
  bool all_consistent = true;
  for (const auto& fp : fitted) {
    const std::string& key = fp.key;
    if (!cp.contains(key)) continue;
    const double vc = number_at(cp[key], "value"), sc = number_at(cp[key], "stderr");
    const double vd = fp.value, sd = fp.stderr_;
    const double combined = std::hypot(std::isfinite(sc) ? sc : 0.0, std::isfinite(sd) ? sd : 0.0);
    const double z = combined > 0 && std::isfinite(vc) ? (vd - vc) / combined : kNaN;
    const bool consistent = std::isfinite(z) && std::abs(z) <= kConsistentZ;
    all_consistent = all_consistent && consistent;
    if (std::isfinite(z)) largest = std::max(largest, std::abs(z));
    out["parameters"].push_back({{"key", key},
                                 {"cells", number_or_null(vc)},
                                 {"cells_stderr", number_or_null(sc)},
                                 {"discharge", number_or_null(vd)},
                                 {"discharge_stderr", number_or_null(sd)},
                                 {"difference", number_or_null(vd - vc)},
                                 {"relative_difference", number_or_null(vc != 0 ? (vd - vc) / vc : kNaN)},
                                 {"z", number_or_null(z)},
                                 {"consistent", consistent}});
  }
  for (const auto& [key, v] : held)
    if (cp.contains(key) && number_at(cp[key], "value") == v) out["held"].push_back(key);
  if (out["parameters"].empty()) {
    out["status"] = "not_compared";
    out["reason"] = "the cell calibration gives none of the discharge fit's free parameters";
    return out;
  }
  out["largest_abs_z"] = number_or_null(largest >= 0 ? largest : kNaN);
  if (!cells.value("ok", false)) {
    out["status"] = "cell_calibration_failed";
    out["reason"] = "the cell calibration failed (" + cells.value("message", std::string("no message")) +
                    "): its values are compared as they are";
  } else {
    out["status"] = all_consistent ? "consistent" : "inconsistent";
  }
  return out;
}

}  // namespace

nlohmann::json cell_discharge_consistency(const nlohmann::json& cells, const std::filesystem::path& cells_file,
                                          const nlohmann::json& discharge) {
  std::vector<FittedParameter> fitted;
  // (named: items() of a temporary would dangle)
  const nlohmann::json parameters = discharge.value("parameters", nlohmann::json::array());
  const nlohmann::json fixed = discharge.value("fixed", nlohmann::json::object());
  for (const auto& p : parameters)
    if (p.is_object() && p.contains("key") && p["value"].is_number())
      fitted.push_back({p["key"].get<std::string>(), p["value"].get<double>(), number_at(p, "stderr")});
  std::map<std::string, double> held;
  for (const auto& [k, v] : fixed.items())
    if (v.is_number()) held[k] = v.get<double>();
  return consistency(cells, cells_file, fitted,
                     discharge.value("status", std::string("?")) + ": " + discharge.value("message", std::string()), held);
}

nlohmann::json cell_consistency_of(const std::filesystem::path& model_dir, const nlohmann::json& discharge) {
  const std::filesystem::path f = model_dir / "cells" / "calibration.json";
  nlohmann::json cells = nullptr;
  try {
    if (std::filesystem::exists(f)) cells = read_json_file(f);
  } catch (const std::exception& e) {
    nlohmann::json out = cell_discharge_consistency(nullptr, f, discharge);
    out["reason"] = std::string("the cell calibration cannot be read: ") + e.what();
    return out;
  }
  return cell_discharge_consistency(cells, f, discharge);
}

}  // namespace silo
