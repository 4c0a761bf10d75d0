#include "compare/calibration/calibration_consistency.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "compare/io/null_warnings.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kConsistentZ = 2.0;  // two combined standard errors, as the verdict's agreement test

double number_at(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

}  // namespace

nlohmann::json cell_discharge_consistency(const nlohmann::json& cells, const std::filesystem::path& cells_file,
                                          const DischargeCalibrationResult& r, const DischargeCalibrationOptions& o) {
  nlohmann::json out = {{"criterion", "per free parameter z = (discharge - cells) / sqrt(stderr_discharge^2 + "
                                      "stderr_cells^2), the errors taken as independent; consistent when |z| <= 2"},
                        {"cell_calibration", cells_file.string()},
                        {"parameters", nlohmann::json::array()},
                        {"held", nlohmann::json::array()},
                        {"largest_abs_z", nullptr}};
  if (!cells.is_object() || !cells.contains("parameters") || !cells["parameters"].is_object()) {
    out["status"] = "not_compared";
    out["reason"] = "no cell calibration of " + o.model + " (siloflow calibrate DIR --model " + o.model + ")";
    return out;
  }
  if (r.value.size() != r.free.size()) {
    out["status"] = "not_compared";
    out["reason"] = "the discharge calibration has no parameters (" + r.status + ": " + r.message + ")";
    return out;
  }
  const nlohmann::json& cp = cells["parameters"];
  double largest = -1;
  bool all_consistent = true;
  for (std::size_t j = 0; j < r.free.size(); ++j) {
    const std::string& key = r.free[j].key;
    if (!cp.contains(key)) continue;
    const double vc = number_at(cp[key], "value"), sc = number_at(cp[key], "stderr");
    const double vd = r.value[j], sd = j < r.error.size() ? r.error[j] : kNaN;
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
  for (const auto& [key, v] : o.fixed)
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

}  // namespace silo
