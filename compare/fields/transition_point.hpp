// Transition point y_t(x): the height below which the flow is accelerating fast, |d v_y / d y| >=
// critical (physics.md section 3; the paper's y_t0 ~ 23 d for critical 0.01 at H = 250, D = 14).
//
// The rule, exactly:
//  * g(i, j) = |dvy_dy| at the cell centres (the field dvy_dy if present, else partial_y of vy,
//    see derived_fields.hpp). Cells where g is NaN, and cells whose centre lies above y_max, are
//    skipped (y_max lets a caller exclude the free surface and the reinsertion band).
//  * Columns: every grid column i whose centre satisfies |x_i| < D/2 (the central domain).
//  * In each column, scan the remaining cells from the top down, and stop at the first pair of
//    consecutive (finite) cells a above b with g_a < critical <= g_b. Then
//        y_t = y_a + (critical - g_a) (y_b - y_a) / (g_b - g_a),
//    linear interpolation between the two cell centres. Cells at the top that already exceed the
//    critical value (free surface, falling reinserted grains) do not count: only a crossing from
//    below to above does. No crossing: y_t = NaN.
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
