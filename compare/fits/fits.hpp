// The paper's fits (physics.md section 4) and the continuum's rheology calibration, each a pure model
// function plus a least-squares wrapper (least_squares.hpp) returning values with standard errors.
//
// Errors: with measurement errors sigma_i the fit is weighted by 1/sigma_i^2 and the covariance is
// NOT rescaled; without them the covariance is scaled by chi2/dof (see least_squares.hpp). Points
// with a non-finite value are dropped; FitStatus::n_points counts those used.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "compare/fits/least_squares.hpp"

namespace silo {

// ---- Beverloo (2D): m_f = C' phi0 (D - k)^(3/2) [rho g^1/2 d^3/2], D and k in d -------------------
// (D - k) is clipped at 0, which keeps the model smooth while the solver explores.
double beverloo_rate(double D, double C, double k, double phi0 = 1.0);

struct BeverlooFit {
  FitParameter C;  // C'
  FitParameter k;  // [d]
  double phi0 = 1.0;
  double correlation = 0;  // corr(C', k): large, the two trade off
  FitStatus status;
};
// phi0 = 1 leaves the packing fraction out (C' then absorbs it: the paper's 1.23); pass the initial
// packing fraction (~0.84) for the paper's C' ~ 1.46. Start: a straight-line fit of m^(2/3) against
// D (gsl_fit_linear), which is exact for noise-free data.
BeverlooFit fit_beverloo(std::span<const double> D, std::span<const double> m_f,
                         std::span<const double> sigma = {}, double phi0 = 1.0);

// ---- Janssen (2D slot) -------------------------------------------------------------------------
// sigma_yy(z) = gamma W / (2 mu_w K) (1 - exp(-2 mu_w K z / W)), z the depth below the fill
// height [d], gamma = rho phi g the specific weight [rho g], W the width [d], mu_w the wall friction.
// K -> 0 gives the hydrostatic gamma z (evaluated without cancellation).
double janssen_stress(double depth, double K, double gamma, double W, double mu_w);

struct JanssenFit {
  FitParameter K;
  double gamma = 0, W = 0, mu_w = 0;  // as given
  FitStatus status;
};
// Needs at least 2 finite points. Start K = 1.
JanssenFit fit_janssen(std::span<const double> depth, std::span<const double> sigma_yy,
                       double gamma, double W, double mu_w, std::span<const double> sigma = {});

// ---- mu(I) rheology ------------------------------------------------------------------------------
// mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I)   (Jop, Forterre & Pouliquen 2006)
double mu_of_I(double I, double mu_s, double mu_2, double I0);

struct MuOfIFit {
  FitParameter mu_s, mu_2, I0;
  double I_min = 0, I_max = 0;  // range of I covered by the points used
  FitStatus status;
};
// Points with I < 0 are dropped. I0 is fitted as ln I0 (keeps it positive); its error is
// I0 * err(ln I0), the same first-order error as fitting I0 directly. Start: mu_s and mu_2 by linear
// least squares (gsl_multifit_linear) for each I0 on a logarithmic scan, the best of the scan.
// Needs at least 4 points.
MuOfIFit fit_mu_of_I(std::span<const double> I, std::span<const double> mu,
                     std::span<const double> sigma = {});

// The fit as a [rheology] block for a case file (keys mu_s, mu_2, I0), with the standard errors,
// the I range, chi2 and the weighting in comments; a warning comment if it did not converge.
std::string rheology_toml(const MuOfIFit& fit);

// ---- Velocity-scaling collapse -----------------------------------------------------------------
// Curves k = 1..K, each v_k(x) sampled at its own x (any order, non-finite pairs dropped, at least
// 2 points), and a scale s_k per curve (e.g. sqrt(g D_k)). Collapse quality:
//   u_k(x) = v_k(x) / s_k, linearly interpolated (gsl_interp_linear) within each curve;
//   common abscissae: every sample x of any curve inside the overlap [max_k min x_k, min_k max x_k];
//   at each, r(x) = sd_k(u_k(x)) / |mean_k(u_k(x))| (sd with K - 1), skipped where the mean is 0;
//   mean_relative_spread = mean of r over those x, max_relative_spread = max of r.
// 0 for a perfect collapse; of order the relative differences between the curves otherwise;
// NaN if every common abscissa has a zero mean.
// Throws std::invalid_argument for fewer than 2 curves, a scale that is 0 or not finite, a curve
// with repeated x, or no overlap.
struct Curve {
  std::vector<double> x, v;
};
struct CollapseQuality {
  double mean_relative_spread = 0;
  double max_relative_spread = 0;
  std::size_t n_points = 0;  // common abscissae used
  double x_min = 0, x_max = 0;  // the overlap
};
CollapseQuality collapse_quality(std::span<const Curve> curves, std::span<const double> scales);

}  // namespace silo
