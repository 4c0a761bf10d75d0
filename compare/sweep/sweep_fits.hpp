// The fits of a sweep (physics.md section 4) from the points' result directories, in the format
// of docs/outputs.md section 6.1 (SWEEPDIR/compare/fits.json), and the sweep's side-by-side
// comparison of the fitted C', k and K (SWEEPDIR/compare/summary.json, section 4.3).
//
// Every fit needs at least kMinFitPoints points with finite values; one that cannot be made
// (too few points, a fit that throws or does not converge) is recorded with a "reason" and null
// parameters, never fatal.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/io/null_warnings.hpp"

namespace silo {

inline constexpr std::size_t kMinFitPoints = 3;

// One side (DEM or continuum) of one point, as read from its result directory.
struct SweepSide {
  bool present = false;          // <side>/summary.json was read
  nlohmann::json summary;        // <side>/summary.json
  // y_t(x) and v_y at y_t(x) and at the outlet over the central domain: the DEM's
  // /profiles/transition table, or for the continuum computed from its fields.h5 by the same
  // rules (compare/fields/silo_analysis.hpp); empty if neither is available.
  std::vector<double> x, y_t, v_y_at_y_t, v_y_outlet;
};

struct SweepPointResult {
  double orifice = 0, fill_height = 0;  // D, H [d]
  double width = 0, wall_friction = 0;  // W [d] and mu_w of the point's case
  std::string dir;                      // relative to the sweep directory
  // The point's varied case values ({"contact.friction": 0.5}; SweepPoint::varied): the fits
  // group points by them. Empty for a sweep over D and H alone.
  nlohmann::json varied = nlohmann::json::object();
  SweepSide dem, continuum;
  SweepSide continuum_calibrated;  // `sweep --calibrated`: the continuum with the DEM-calibrated mu(I)
};

// Reads DIR/dem, DIR/continuum and DIR/continuum_calibrated (summary.json, fields.h5 profiles);
// a missing side is left not present. `critical_gradient` is the case's transition criterion.
SweepPointResult load_sweep_point(const std::filesystem::path& point_dir, double orifice,
                                  double fill_height, double width, double wall_friction,
                                  double critical_gradient);

// The points grouped by their varied values: (varied, indices) in first-seen order; one group
// holding every point when nothing is varied.
std::vector<std::pair<nlohmann::json, std::vector<std::size_t>>> sweep_groups(
    const std::vector<SweepPointResult>& points);

// fits.json: {"beverloo": {dem: [...], continuum: [...], continuum_calibrated: [...]}, "janssen":
// {...}, "velocity_scaling": {...}, "definitions": {...}, "provenance", "warnings"}; a side with no
// present point is left out. Every null has a warning (a fit that could not be made says why).
// When points have varied values, the fits are made per group instead: {"groups": [{"varied",
// "points" (their dirs), "beverloo", "janssen", "velocity_scaling"}], "definitions", ...}.
nlohmann::json sweep_fits(const std::vector<SweepPointResult>& points);

// compare/summary.json of a sweep from its fits: C_prime and k at the fill height with the most
// orifices fitted on both sides (ties: nearest H = 250), K_base and K_transition at the orifice
// with the most fill heights (ties: nearest D = 14), each as compare_quantity; and the same per
// fill height / orifice under C_prime_by_fill_height, ..., K_transition_by_orifice. The
// continuum side compared is `continuum_side` ("continuum" or "continuum_calibrated"); each
// quantity's "continuum" member is that side. With "provenance" and a warning for each null.
// For grouped fits: {"agreement_criterion", "groups": [{"varied", those entries of the group's
// fits, "y_t0": the Janssen mean y_t0 at K_base's orifice, compared}], "provenance", "warnings"}.
nlohmann::json sweep_comparison(const nlohmann::json& fits, const std::string& continuum_side = "continuum");

// The null reasons of a sweep comparison (for explain_nulls after adding to it).
std::vector<NullReason> sweep_comparison_null_reasons();

}  // namespace silo
