// The nonlocal granular fluidity law's two local functions (Kamrin & Koval 2012; Henann & Kamrin
// 2013; docs/physics.md section 10), in one place for the continuum model
// (rheology_nonlocal.cpp) and the cell calibration's fit of A (compare/calibration/nonlocal_fit.cpp).
#pragma once

#include <algorithm>
#include <cmath>

namespace silo::continuum {

// g_loc = gammadot / mu of the linear local law mu = mu_s + b I at (mu, p): I = (mu - mu_s) / b,
// gammadot = I sqrt(p / rho) / d; 0 where mu <= mu_s or p <= 0. Units: p [rho g d] with rho and
// d the grain density and diameter gives g_loc in [sqrt(g/d)].
inline double nonlocal_local_fluidity(double mu, double p, double mu_s, double b, double rho = 1.0, double d = 1.0) {
  if (!(p > 0) || !(mu > mu_s)) return 0.0;
  return std::sqrt(p / rho) / d * (mu - mu_s) / (b * mu);
}

// xi = A d / sqrt(|mu - mu_s|), capped at xi_max (it diverges at mu = mu_s; a finite screening
// length keeps the operator g / xi^2 - lap g positive definite).
inline double nonlocal_cooperativity_length(double mu, double mu_s, double A, double xi_max, double d = 1.0) {
  const double dmu = std::abs(mu - mu_s);
  if (!(dmu > 0)) return xi_max;
  return std::min(A * d / std::sqrt(dmu), xi_max);
}

}  // namespace silo::continuum
