// Pointwise mu(I) rheology, apart from any grid (unit-tested alone in tests/continuum).
// Units: d = 1, grain areal density rho = 1, g = 1. Stress rho g d, shear rate sqrt(g/d),
// viscosity rho d sqrt(g d).
//
//   I      = gammadot d / sqrt(p / rho)                       (grain density rho in I)
//   mu(I)  = mu_s + (mu_2 - mu_s) I / (I0 + I)                 (Jop, Forterre & Pouliquen 2006)
//   eta    = clamp(mu(I) p / gammadot, eta_min, eta_max),  p clipped below at p_min;
//            p <= 0 is unconfined material: eta = eta_min.
// Option "barker_gray" (Barker & Gray 2017, partial regularisation): below I_1
//   mu(I) = sqrt(alpha / ln(A / I)),
// with A = I_1 exp(alpha / mu(I_1)^2) (mu continuous at I_1) and I_1 the point where the slopes of
// both branches agree too (C^1 junction), found by bisection. mu -> 0 as I -> 0 (no yield stress).
#pragma once

#include <string>

#include "compare/case/case.hpp"

namespace silo::continuum {

struct Rheology {
  double mu_s = 0.32;
  double mu_2 = 0.60;
  double I0 = 0.40;
  double eta_min = 1.0;
  double eta_max = 1e4;
  double p_min = 1e-3;
  double grain_density = 1.0;   // rho in I [rho]
  double grain_diameter = 1.0;  // d in I [d]
  bool barker_gray = false;
  double alpha = 1.9;  // Barker & Gray alpha
  double I1 = 0.0;     // junction of the regularised branch (derived by make_rheology)
  double A = 0.0;      // ln(A / I) scale (derived by make_rheology)
};

// Builds the pointwise law from the case; computes I_1 and A for "barker_gray".
// Throws std::invalid_argument when no C^1 junction exists for these parameters.
Rheology make_rheology(const RheologySpec& spec);

// The local (unregularised) Jop law.
double mu_jop(const Rheology& r, double I);
// mu(I) with the selected regularisation (the Jop law, or Barker-Gray below I_1).
double mu_of_I(const Rheology& r, double I);
// I = gammadot d / sqrt(p / rho), with p clipped at p_min (p <= 0 gives +infinity).
double inertial_number(const Rheology& r, double gammadot, double p);
// eta = clamp(mu(I) p / gammadot, eta_min, eta_max), the regularisation described above.
double eta_eff(const Rheology& r, double gammadot, double p);

}  // namespace silo::continuum
