// Standard errors of the derived cell quantities the calibrations use, by linear (first-order)
// propagation of the stderr fields of the coarse-grained DEM fields (the standard errors of the
// replica or block means, dem/dem_run.cpp), each input cell's error treated as independent.
//
// mu = |dev sigma| / P from sigma_xx, sigma_xy, sigma_yy (compare/fields/derived_fields.hpp):
//   tau = sqrt(a^2 + sigma_xy^2), a = (sigma_xx - sigma_yy) / 2, P = (sigma_xx + sigma_yy) / 2,
//   d mu / d sigma_xx = (a / tau - mu) / (2 P),  d mu / d sigma_yy = (-a / tau - mu) / (2 P),
//   d mu / d sigma_xy = sigma_xy / (tau P).
//
// gammadot = 2 r, r = sqrt(a^2 + b^2), a = (dvx/dx - dvy/dy) / 2, b = (dvx/dy + dvy/dx) / 2, the
// derivatives the linear stencils of derived_fields.cpp (central between the two neighbours, one
// sided where the grid ends or a neighbour is NaN). With (c, s) = (a, b) / r,
//   d gammadot = c (d dvx/dx - d dvy/dy) + s (d dvx/dy + d dvy/dx),
// so the coefficient of a velocity sample m is  vx_m: c wx_m + s wy_m,  vy_m: s wx_m - c wy_m
// (wx, wy its weights in the x and y stencils of the cell; the centre can sit in both), and
//   stderr(gammadot)^2 = sum_m (coef_vx_m^2 stderr(vx_m)^2 + coef_vy_m^2 stderr(vy_m)^2).
// Where r = 0 the direction is undefined and the average over directions, c^2 = s^2 = 1/2 with the
// cross term 0, is used. Independence of neighbouring cells' errors is an upper bound: the
// coarse-graining kernel correlates neighbours positively, which cancels in the differences.
// (dem/fields.h5 also holds shear_rate_stderr, the replica spread of the replicas' own gammadot:
// the error of a different estimator, biased upward where the shear is unresolved, and absent from
// resampled continuum fields; the calibration uses the propagation above.)
#pragma once

#include <vector>

#include "compare/fields/field_set.hpp"

namespace silo {

// stderr(mu) as above; NaN where tau = 0 (mu's derivative is undefined there).
double mu_stderr(double sigma_xx, double sigma_xy, double sigma_yy, double stderr_xx, double stderr_xy,
                 double stderr_yy);

// stderr(gammadot) per cell (grid.size() values) from vx, vy and their stderr fields. NaN where
// gammadot is undefined (derived_fields' NaN rules) or a sample in its stencils has no finite
// stderr. Throws std::out_of_range if vx or vy is missing, std::invalid_argument if either has no
// stderr field.
std::vector<double> shear_rate_stderr(const FieldSet& fs);

}  // namespace silo
