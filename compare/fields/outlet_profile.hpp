// The outlet profiles (issue 9, docs/physics.md section 10.1): the packing fraction phi, the
// vertical velocity v_y and the mass flux density phi v_y (rho = 1) across the orifice in the
// outlet row, the orifice integrals of each side and the decomposition of the continuum/DEM flux
// ratio into a density and a velocity factor.
//
// The rule, exactly (both sides, on the shared coarse-graining grid):
//  * Row: outlet_row(grid) (transition_point.hpp), the lowest cell row lying entirely at y >= 0,
//    the row the analysis samples v_y at the outlet in.
//  * Columns: every grid column i whose centre satisfies |x_i| < D/2 (the central domain of the
//    transition point), left to right; dx = the grid's cell width.
//  * phi_i: the field phi in that cell; a side without a phi field (the incompressible continuum
//    models) passes its uniform packing fraction rho_b / rho instead.
//  * f_i = phi_i v_y,i, the mass flux density (negative: downward).
//  * Orifice integrals over those n columns:
//        Q     = sum_i phi_i v_y,i dx          the flux through the row [rho g^1/2 d^3/2]
//        V     = sum_i v_y,i dx                the velocity integral [d sqrt(g d)]
//        phi_Q = Q / V                         the flux-weighted (v_y-weighted) packing fraction:
//                = sum phi_i |v_y,i| / sum |v_y,i| where every v_y,i has the same sign (at the
//                outlet: all downward), the mean phi weighted by |v_y|
//        v_mean = V / (n dx)                   the mean v_y over the columns [sqrt(g d)]
//    NaN when a column's phi or v_y is NaN, when there is no column (a closed silo) and, for phi_Q,
//    when V = 0.
//  * Decomposition of the flux ratio (continuum c over DEM d):
//        Q_c / Q_d = (phi_Q,c / phi_Q,d) x (V_c / V_d)
//                  =  density factor     x  velocity factor,
//    exact by the definition of phi_Q (both sides have the same columns, so V_c / V_d is also the
//    ratio of the mean velocities).
// Errors (the DEM's): the profile's phi and v_y errors are the fields' stderr; the flux density's
// is the spread of the replicas' f_i (attach_flux_density_errors); the integrals' are the
// jackknife over the replicas, like the summary's other scalars (dem/dem_run.cpp). The ratios'
// errors are first order in the DEM's relative errors (the continuum is deterministic).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/fields/field_io.hpp"
#include "compare/fields/field_set.hpp"
#include "compare/io/null_warnings.hpp"

namespace silo {

struct OutletProfile {
  double y = 0;                  // the outlet row's centre [d]
  double dx = 1;                 // column width [d]
  std::string phi_source;        // "the field phi" or the uniform value's origin
  std::vector<double> x;         // column centres [d]
  std::vector<double> phi, phi_stderr;                    // [1]
  std::vector<double> v_y, v_y_stderr;                    // [sqrt(g d)]
  std::vector<double> flux_density, flux_density_stderr;  // phi v_y [rho sqrt(g d)]
};

struct OutletIntegrals {
  double flux = std::numeric_limits<double>::quiet_NaN();               // Q
  double velocity_integral = std::numeric_limits<double>::quiet_NaN();  // V
  double phi_flux_weighted = std::numeric_limits<double>::quiet_NaN();  // phi_Q = Q / V
  double v_y_mean = std::numeric_limits<double>::quiet_NaN();           // V / (n dx)
  double width = 0;                                                     // n dx [d]
  std::size_t columns = 0;                                              // n
};

// The profile of `fs` over an orifice of width `orifice` [d]. Without a field phi the profile uses
// `uniform_phi` (described by `uniform_phi_source`); NaN there leaves phi and the flux NaN. The
// stderr columns hold the fields' stderr (NaN where a field has none); flux_density_stderr is NaN
// until attach_flux_density_errors. Throws std::out_of_range without a field vy and
// std::invalid_argument if the grid lies below y = 0.
OutletProfile outlet_profile(const FieldSet& fs, double orifice,
                             double uniform_phi = std::numeric_limits<double>::quiet_NaN(),
                             const std::string& uniform_phi_source = "");

// flux_density_stderr from the replicas' profiles (same columns): the standard error of the mean
// over the replicas with a finite value (mean_across_runs; NaN with fewer than 2).
void attach_flux_density_errors(OutletProfile& p, const std::vector<OutletProfile>& replicas);

OutletIntegrals outlet_integrals(const OutletProfile& p);

// The /profiles/outlet table of a fields file: x, phi, v_y, flux_density and, with `errors`, each
// one's _stderr column after it (docs/outputs.md section 2.3).
NamedTable outlet_table(const OutletProfile& p, bool errors);

// A side's summary "outlet" object: the integrals (flux, velocity_integral, phi_flux_weighted,
// v_y_mean; with `stderrs`, each one's KEY_stderr from it), columns, width, y, phi_source, the
// table's name in fields.h5 and the definition.
struct OutletErrors {
  double flux = std::numeric_limits<double>::quiet_NaN(), velocity_integral = flux,
         phi_flux_weighted = flux, v_y_mean = flux;
};
nlohmann::json outlet_summary(const OutletProfile& p, const OutletIntegrals& q, const OutletErrors* stderrs);

// Why the summary's "outlet" values are null (paths under `prefix`, e.g. "outlet."), for explain_nulls.
std::vector<NullReason> outlet_null_reasons(const OutletProfile& p, const OutletIntegrals& q,
                                            const std::string& prefix = "outlet.");

// The definitions above in one line, written beside the numbers (summaries, compare/summary.json).
inline constexpr const char* kOutletDefinition =
    "outlet row = the lowest cell row entirely at y >= 0; columns |x_i| < D/2; f_i = phi_i v_y,i (rho = 1); "
    "flux Q = sum_i phi_i v_y,i dx; velocity_integral V = sum_i v_y,i dx; phi_flux_weighted = Q / V (the "
    "mean phi weighted by |v_y| when all v_y point down); v_y_mean = V / (n dx); flux ratio Q_c / Q_d = "
    "density factor (phi_flux_weighted_c / phi_flux_weighted_d) x velocity factor (V_c / V_d), exactly "
    "(compare/fields/outlet_profile.hpp)";

}  // namespace silo
