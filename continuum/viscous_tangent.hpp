// The Newton tangent of the viscous operator (docs/continuum-numerics.md section 13): the part of
// d(L(eta(u, p)) u)/d(u, p) that the Picard operator L(eta) leaves out, the change of the stresses
// through the change of eta,
//   sum_s (d F_row / d eta_s) (d eta_s / d gammadot_s  d gammadot_s / d(u)  +  d eta_s / d p_s  d p_s / d(p)),
// s over the stress points (cells: the normal stresses 2 eta_c D'_xx, 2 eta_c D'_yy; interior
// vertices: the shear stress eta_v S_v). With it the steady iteration is Newton's method for the
// viscous part: the local mu(I) law's stress barely grows with gammadot at low I (eta ~ 1/gammadot),
// which is where Picard's lagged eta converges slowly (rate -> 1 as I mu'(I) / mu -> 0).
// Wall vertices (the wall law's traction) and the compressible model's bulk term stay lagged.
#pragma once

#include "continuum/mac_grid.hpp"

namespace silo::continuum::mac {

// Adds scale * tangent rows into M, a matrix of `dm` (the steady solver's coupled (u, v, p) DM),
// at the current Ul, Pl, Gl and the eta of the last compute_coefficients. No assembly.
// d eta / d gammadot and d eta / d p are central differences of the model's viscosity (relative
// step 1e-6), so every model's own regularisation is differentiated as it is implemented.
// Without `pressure`, the d eta / d p columns are left out (the velocity part alone); with `walls`,
// the wall traction is differentiated in u_t and p_w too.
PetscErrorCode add_viscous_tangent_rows(MacGrid& c, DM dm, Mat M, double scale, bool pressure = true,
                                        bool walls = true);

}  // namespace silo::continuum::mac
