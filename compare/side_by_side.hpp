// The side-by-side comparison of a DEM and a continuum summary (DIR/compare/summary.json).
#pragma once

#include <nlohmann/json.hpp>

namespace silo {

// For each compared quantity (mass_flow_rate, y_t_axis, sigma_yy_base_mean,
// sigma_yy_at_y_t_axis): {"dem": {value, stderr}, "continuum": {value, stderr}, "ratio"
// (continuum / DEM), "difference" (continuum - DEM), "combined_stderr", "agree"}. `agree` is
// |difference| <= 2 combined standard errors (about 95 % for Gaussian errors), null when either
// value is missing or no error is known. The continuum is deterministic: its stderr is null and
// its discretisation error is not included (docs/validation.md gives its grid convergence).
nlohmann::json compare_summaries(const nlohmann::json& dem, const nlohmann::json& continuum);

// One compared quantity in that structure from values and standard errors (NaN = unknown); the
// sweep's fitted C', k and K, where both sides have fit errors, use it directly.
nlohmann::json compare_quantity(double dem, double dem_stderr, double continuum,
                                double continuum_stderr);

}  // namespace silo
