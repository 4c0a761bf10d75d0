// The side-by-side comparison of a DEM and a continuum summary (DIR/compare/summary.json).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/io/null_warnings.hpp"

namespace silo {

// The summary keys both sides report and the comparison compares.
inline constexpr const char* kComparedQuantities[] = {"mass_flow_rate", "y_t_axis", "sigma_yy_base_mean",
                                                     "sigma_yy_at_y_t_axis"};

// The orifice integrals of the outlet profiles (compare/fields/outlet_profile.hpp) that
// compare_outlets compares.
inline constexpr const char* kOutletQuantities[] = {"flux", "phi_flux_weighted", "v_y_mean", "velocity_integral"};

// For each compared quantity (mass_flow_rate, y_t_axis, sigma_yy_base_mean,
// sigma_yy_at_y_t_axis): {"dem": {value, stderr}, "continuum": {value, stderr, discretisation_error}, "ratio"
// (continuum / DEM), "difference" (continuum - DEM), "combined_error", "agree"}. The continuum is
// deterministic (stderr null); its error is the discretisation error of its summary's "grid_error"
// (continuum/grid_error.hpp). `agree` is |difference| <= 2 combined errors (about 95 % for Gaussian
// errors), null when either value is missing or no error is known.
// "outlet": compare_outlets of the two summaries.
// The result carries "provenance" and a warning for each null (comparison_null_reasons).
nlohmann::json compare_summaries(const nlohmann::json& dem, const nlohmann::json& continuum);

// compare/summary.json's "outlet" from the two summaries' "outlet" objects (outlet_summary,
// compare/fields/outlet_profile.hpp): for each of kOutletQuantities a compared quantity as above
// (the DEM's jackknife error, no continuum error), and "decomposition": flux_ratio,
// density_factor, velocity_factor as {value, stderr} (stderr first order in the DEM's relative
// error), product_minus_flux_ratio (density_factor x velocity_factor - flux_ratio: round-off) and
// the definition. All null where a side has no "outlet" (a summary from before it existed).
nlohmann::json compare_outlets(const nlohmann::json& dem, const nlohmann::json& continuum);

// Why compare_outlets' values are null (paths under "outlet."), for explain_nulls before
// comparison_null_reasons: first a side's missing "outlet" object.
std::vector<NullReason> outlet_comparison_null_reasons(const nlohmann::json& dem, const nlohmann::json& continuum);

// One compared quantity in that structure from values and errors (NaN = unknown); the sweep's
// fitted C', k and K, where both sides have fit errors, use it directly. The combined error is
// sqrt(dem_stderr^2 + continuum_stderr^2 + continuum_discretisation_error^2) over the known ones;
// "continuum" has "discretisation_error" only when one is given (the sweep's fits have none).
nlohmann::json compare_quantity(double dem, double dem_stderr, double continuum, double continuum_stderr,
                                double continuum_discretisation_error = std::nan(""));

// The continuum summary's discretisation error of `key` (grid_error.quantities.KEY.error), NaN when
// it has none.
double continuum_discretisation_error(const nlohmann::json& continuum, const std::string& key);

// Why the entries of compare_quantity are null, for explain_nulls: `dem_source` and
// `continuum_source` say where a missing value's own reason is to be found (e.g. "the warnings of
// dem/summary.json"); `continuum_deterministic` says that a missing continuum error is expected.
std::vector<NullReason> comparison_null_reasons(const std::string& dem_source,
                                                const std::string& continuum_source,
                                                bool continuum_deterministic);

}  // namespace silo
