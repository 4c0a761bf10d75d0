// Transition point y_t(x): the height below which the flow is accelerating fast, |d v_y / d y| >=
// critical (physics.md section 3; the paper's y_t0 ~ 23 d for critical 0.01 at H = 250, D = 14).
//
// The rule, exactly:
//  * g(i, j) = |dvy_dy| at the cell centres (the field dvy_dy if present, else partial_y of vy,
//    see derived_fields.hpp). Cells where g is NaN, and cells whose centre lies above y_max, are
//    skipped (y_max lets a caller exclude the free surface and the reinsertion band).
//  * Columns: every grid column i whose centre satisfies |x_i| < D/2 (the central domain).
//  * In each column, scan up from the outlet row (the lowest row entirely at y >= 0, below) and
//    stop at the first pair of consecutive (finite) cells b below a with g_b >= critical > g_a.
//    Then
//        y_t = y_b + (critical - g_b) (y_a - y_b) / (g_a - g_b),
//    linear interpolation between the two cell centres: the top of the gradient region that
//    starts at the orifice, the paper's "vertical extent of the region of orifice influence".
//    Why from below: in the plug above y_t the mean gradient is ~0 but a coarse-grained cell's
//    noise is ~1e-3-1e-2, so over a tall column some cell exceeds the critical value by chance; a
//    scan from the top would stop there (it gave y_t0 = 185 d at H = 350 with 3 x 30 sqrt(d/g)),
//    while the region next to the orifice is crossed once. An outlet cell already below the
//    critical value (no gradient region) or no crossing below y_max: y_t = NaN.
//  * y_t0 = y_t on the axis x = 0: the value of the column centred on x = 0 if there is one (within
//    1e-9 dx), else the linear interpolation in x between the two columns on either side of x = 0
//    (NaN if either is NaN).
// Sampling (linear in y between cell centres within a column, the same x rule on the axis):
//  * sample_in_column(fs, name, i, y): linear between the centres bracketing y; within half a cell
//    of the lowest / highest centre the end value; NaN outside the grid or for NaN neighbours.
//  * sample_on_axis(fs, name, y): the axis value at height y (the y_t0 rule in x).
//  * outlet row: the lowest cell row lying entirely at y >= 0 (the row just above the orifice);
//    outlet_value = the axis value of a field in that row.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "compare/fields/field_set.hpp"

namespace silo {

struct TransitionPoint {
  double critical = 0.01;           // [sqrt(g/d)]
  std::vector<std::size_t> column;  // grid column indices of the central domain, left to right
  std::vector<double> x;            // their centres [d]
  std::vector<double> y_t;          // y_t(x) [d], NaN where the column has no crossing
  double y_t0 = std::numeric_limits<double>::quiet_NaN();  // y_t on the axis [d]
};

// orifice_width = D [d]. Throws std::out_of_range if neither dvy_dy nor vy is in the set, and
// std::invalid_argument if the grid does not span x = 0.
TransitionPoint find_transition_point(const FieldSet& fs, double orifice_width,
                                      double critical = 0.01,
                                      double y_max = std::numeric_limits<double>::infinity());

// First-order (delta-method) standard error of y_t0 from the dvy_dy stderr field: the two cells
// each axis column interpolates between, with independent errors, propagated through the linear
// interpolation; NaN without a dvy_dy stderr or without a crossing. For results whose replicas are
// gone (`siloflow reanalyse`); a run's own summary uses the jackknife over its replicas instead.
double transition_axis_stderr(const FieldSet& fs, double critical = 0.01,
                              double y_max = std::numeric_limits<double>::infinity());

double sample_in_column(const FieldSet& fs, const std::string& name, std::size_t column, double y);
double sample_on_axis(const FieldSet& fs, const std::string& name, double y);

// Field `name` at (x_k, y_t(x_k)) for each central column of tp (NaN where y_t is NaN).
std::vector<double> sample_along_transition(const FieldSet& fs, const std::string& name,
                                            const TransitionPoint& tp);
// Field `name` at (0, y_t0), e.g. sigma_yy or vy at the transition point.
double sample_at_transition_axis(const FieldSet& fs, const std::string& name,
                                 const TransitionPoint& tp);

std::size_t outlet_row(const FieldGrid& grid);
double outlet_value(const FieldSet& fs, const std::string& name);  // e.g. v_y at the outlet

}  // namespace silo
