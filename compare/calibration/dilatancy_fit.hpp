// The dilatancy law of the mu_of_I_phi_of_I model (continuum/rheology_phi_of_I.cpp, docs/physics.md
// 11.2) fitted to the packing fraction of the DEM's flowing cells against their inertial number:
//   Phi(I) = phi_max - (phi_max - phi_min) I / (I_phi + I).
// Phi(I) is the Jop form mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I) with (mu_s, mu_2, I0) =
// (phi_max, phi_min, I_phi), so the fit is fit_mu_of_I's (compare/fits/fits.hpp: GSL trust region,
// I_phi fitted as ln I_phi, a linear scan for the start), its weighting and errors included:
// weighted by 1 / stderr(phi)^2 and not rescaled when every cell has a stderr, else unweighted
// with the covariance scaled by chi2/dof.
#pragma once

#include <span>

#include "compare/fits/fits.hpp"

namespace silo {

// Phi(I) as the continuum evaluates it for finite I >= 0.
double dilatancy_phi(double I, double phi_max, double phi_min, double I_phi);

struct DilatancyFit {
  FitParameter phi_max, phi_min, I_phi;
  // dPhi/dI at I = 0, -(phi_max - phi_min) / I_phi, error from the covariance (J C J^T): well
  // determined even where the cells' I range shows no saturation and phi_min, I_phi trade off.
  FitParameter slope_at_0;
  double I_min = 0, I_max = 0;  // I range of the cells used
  FitStatus status;             // covariance in (phi_max, phi_min, I_phi)
};

// Needs at least 4 finite points (std::invalid_argument otherwise, as fit_mu_of_I).
DilatancyFit fit_dilatancy(std::span<const double> I, std::span<const double> phi,
                           std::span<const double> sigma = {});

}  // namespace silo
