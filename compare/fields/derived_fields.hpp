// Fields derived from the coarse-grained (or resampled continuum) velocity and stress, the same code
// for both sides so that they are compared through identical definitions (physics.md section 3,
// continuum.md section 1). Units: d = 1, rho = 1 (grain density), g = 1; stresses compressive positive.
//
//   D = (grad v + grad v^T) / 2,  G = D - tr(D)/2 I (its 2D deviator)
//   shear rate     gammadot = sqrt(2 G:G) = 2 sqrt(((D_xx - D_yy)/2)^2 + D_xy^2)
//                  (simple shear v_x = a y gives gammadot = a; for incompressible flow it equals
//                  the continuum's sqrt(2 D:D))
//   pressure       P = (sigma_xx + sigma_yy) / 2            (the 2D mean normal stress)
//   inertial number I = gammadot d / sqrt(P / rho), d = rho = 1, NaN where P <= 0
//   friction       mu = |dev sigma| / P, NaN where P <= 0, with the norm
//                  |dev sigma| = sqrt(((sigma_xx - sigma_yy)/2)^2 + sigma_xy^2) = sqrt(s:s / 2),
//                  s the stress deviator: the radius of Mohr's circle (the largest shear stress).
//                  It pairs with gammadot = |2 G| in the same sqrt(A:A / 2) norm, as the tensorial
//                  mu(I) law s = mu(I) P (2 G) / gammadot assumes, and reduces to |sigma_xy| / P in
//                  simple shear with equal normal stresses.
//   fluidity       g = gammadot / mu (the granular fluidity of Kamrin & Koval 2012, physics.md
//                  section 11.3), NaN where mu is not > 0
//
// Derivatives: central differences between the two neighbouring cell centres; one-sided (first order)
// where the grid ends or a neighbour is NaN; NaN where the cell itself is NaN or both neighbours are
// missing. Linear fields are differentiated exactly everywhere.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "compare/fields/field_set.hpp"

namespace silo {

// d f / d x and d f / d y of cell values f (grid.size() entries, layout FieldGrid::index).
std::vector<double> partial_x(const FieldGrid& grid, const std::vector<double>& f);
std::vector<double> partial_y(const FieldGrid& grid, const std::vector<double>& f);

// Velocity gradient per cell: the fields dvx_dx, dvx_dy, dvy_dx, dvy_dy when all four are in the
// set (a smooth coarse-graining kernel's derivative, dem/coarse_graining_kernel.hpp), else the
// differences above of the fields vx, vy (throws std::out_of_range if one is missing).
struct VelocityGradient {
  std::vector<double> dvx_dx, dvx_dy, dvy_dx, dvy_dy;
};
bool has_velocity_gradient_fields(const FieldSet& fs);
VelocityGradient velocity_gradient(const FieldSet& fs);

// Strain-rate tensor D per cell (symmetric: xy = yx).
struct StrainRate {
  std::vector<double> xx, xy, yy;
};
StrainRate strain_rate(const VelocityGradient& grad);

// Pointwise definitions (see the header comment).
double shear_rate(double d_xx, double d_xy, double d_yy);
double mean_pressure(double sigma_xx, double sigma_yy);
double deviatoric_stress_norm(double sigma_xx, double sigma_xy, double sigma_yy);
double inertial_number(double shear_rate, double pressure);  // d = rho = 1; NaN if P <= 0
double effective_friction(double sigma_xx, double sigma_xy, double sigma_yy);  // NaN if P <= 0
double granular_fluidity(double shear_rate, double mu);  // gammadot / mu; NaN unless mu > 0

std::vector<double> shear_rate(const StrainRate& d);

// Adds (or replaces) the derived fields whose inputs are present:
//   shear_rate, dvy_dy            from vx, vy (or the four gradient fields, which are kept)
//   pressure                      from sigma_xx, sigma_yy           [rho g d]
//   mu_effective                  from sigma_xx, sigma_xy, sigma_yy [1]
//   inertial_number               from vx, vy, sigma_xx, sigma_yy   [1]
//   gammadot_over_mu              from shear_rate and mu_effective  [sqrt(g/d)] (add_gammadot_over_mu)
// Derived fields carry no standard errors (errors of nonlinear combinations of correlated fields
// need the per-run fields: derive per run, then average).
void add_derived_fields(FieldSet& fs);

// Adds (or replaces) gammadot_over_mu = granular_fluidity(shear_rate, mu_effective) per cell when
// both fields are in the set (the DEM's fluidity, and a local model's, beside the nonlocal model's
// solved `fluidity`); `siloflow reanalyse` adds it to fields files written before it existed.
void add_gammadot_over_mu(FieldSet& fs);

// Conservative remap onto `target`: each target cell gets the area-weighted average of the source
// cells it overlaps, counting only finite source values, i.e.
//   f_t = sum_s A_ts f_s / sum_s A_ts   over source cells s with finite f_s,
// NaN where no finite source cell overlaps. Where the target covers the source domain exactly and
// nothing is NaN, sum_t f_t |t| = sum_s f_s |s| (integrals are preserved to round-off); target cells
// partly outside the source are averages over their covered part. Standard errors, if present, are
// averaged with the same weights (treats neighbouring cells as fully correlated: an upper bound).
// Overlaps shorter than 1e-9 of a cell side are ignored (round-off slivers at coincident edges).
FieldSet resample_to_grid(const FieldSet& source, const FieldGrid& target);

// Index of the column (row) whose cell contains x (y); the upper edge belongs to the last cell.
// Throws std::out_of_range outside the grid.
std::size_t column_index(const FieldGrid& grid, double x);
std::size_t row_index(const FieldGrid& grid, double y);

// Values of field `name` along y (ny values, bottom to top) in the column containing x, and along
// x (nx values, left to right) in the row containing y.
std::vector<double> column_profile(const FieldSet& fs, const std::string& name, double x);
std::vector<double> row_profile(const FieldSet& fs, const std::string& name, double y);

}  // namespace silo
