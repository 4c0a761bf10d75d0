#include "compare/side_by_side.hpp"

#include <cmath>
#include <string>

namespace silo {

namespace {

double number_or_nan(const nlohmann::json& j, const std::string& key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nan("");
  return j[key].get<double>();
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

nlohmann::json compare_quantity(double d, double de, double c, double ce) {
  const double combined = std::sqrt((std::isfinite(de) ? de * de : 0) + (std::isfinite(ce) ? ce * ce : 0));
  nlohmann::json q;
  q["dem"] = {{"value", number_or_null(d)}, {"stderr", number_or_null(de)}};
  q["continuum"] = {{"value", number_or_null(c)}, {"stderr", number_or_null(ce)}};
  q["ratio"] = number_or_null(c / d);
  q["difference"] = number_or_null(c - d);
  q["combined_stderr"] = number_or_null(combined > 0 ? combined : std::nan(""));
  if (std::isfinite(d) && std::isfinite(c) && combined > 0)
    q["agree"] = std::fabs(c - d) <= 2 * combined;
  else
    q["agree"] = nullptr;
  return q;
}

nlohmann::json compare_summaries(const nlohmann::json& dem, const nlohmann::json& continuum) {
  nlohmann::json out;
  out["agreement_criterion"] =
      "|continuum - DEM| <= 2 sqrt(stderr_DEM^2 + stderr_continuum^2); the continuum's stderr is "
      "null (deterministic), so only the DEM's statistical error enters";
  for (const char* key : {"mass_flow_rate", "y_t_axis", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis"}) {
    const std::string err = std::string(key) + "_stderr";
    out[key] = compare_quantity(number_or_nan(dem, key), number_or_nan(dem, err),
                                number_or_nan(continuum, key), number_or_nan(continuum, err));
  }
  return out;
}

}  // namespace silo
