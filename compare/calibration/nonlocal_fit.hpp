// The amplitude A of the nonlocal fluidity model (continuum/rheology_nonlocal.cpp,
// continuum/fluidity.cpp; docs/physics.md 11.3 and 12.3) fitted to the DEM's fluidity field.
//
// The model: g - xi(mu)^2 lap g = g_loc(mu, p), with, in units d = rho = 1 (the DEM's),
//   g      = gammadot / mu                                   (the fluidity)
//   g_loc  = sqrt(p) (mu - mu_s) / (b mu)  for mu > mu_s and p > 0, else 0
//   xi     = min(A / sqrt(|mu - mu_s|), xi_max)              (xi_max where mu = mu_s)
// (the continuum also floors p at p_min = 1e-3; the cells fitted have p > min_pressure = 0.5, where
// that floor never acts). On a cell where xi is not capped the equation reads
//   y = A^2 x,   y = g - g_loc,   x = lap g / |mu - mu_s|,
// linear in A^2 once mu_s and b are fixed (from the mu(I) fit: mu_s, and b = (mu_2 - mu_s) / I0
// unless rheology.nonlocal_b sets it); a capped cell's equation does not involve A and is left out.
//
// Cells: the centres are the flowing cells (cell_selection.hpp); the 5-point Laplacian
//   lap g = (g_E + g_W - 2 g_C) / dx^2 + (g_N + g_S - 2 g_C) / dy^2
// (the continuum's cell-centred operator, fluidity.cpp, on the fields grid) needs the four
// neighbours to be candidates (dense, confined, away from the walls) with a finite g; they need
// not be flowing: an unresolved neighbour's g is a measurement with its error like any other.
//
// The fit: A^2 minimises
//   chi2(A^2) = sum_k r_k^2 / var(r_k),   r = g - g_loc - xi^2 lap g,   xi^2 = min(A^2 / |dmu|, xi_max^2)
// over every centre with a Laplacian (capped cells' r does not depend on A but keeps chi2
// continuous), var(r) the linear propagation of the errors of g = gammadot / mu at the five cells of
// the stencil (gammadot's and mu's, independent), a quadratic in xi^2. The errors of mu_C and p_C
// through xi and g_loc are left out of var(r): with them a cell whose |mu - mu_s| is within its
// error gets a var(r) growing as xi^4, and chi2 falls without bound as A grows and every cell is
// capped (it did on the DEM's fields); they are in the error of A (the bootstrap below). Why not
// the linear formula A^2 = sum w x y / sum w x^2: x = lap g / |dmu| and y share g_C's noise with
// opposite signs (lap g holds -4 g_C), which biases it toward A^2 < 0 wherever the Laplacian is
// noisy (it gave A^2 < 0 on the demo's DEM fields); with var(r) depending on A^2 the chi2 above
// is the errors-in-variables (effective variance, York) form, whose estimating
// equation is unbiased. Minimised in ln A^2: a scan of 240 points over [1e-8, xi_max^2 max|dmu|]
// (above it every cell is capped) and a golden section in the best bracket to 1e-13; a minimum
// at either end is a failure (no nonlocal term, or A unconstrained), and so is a Laplacian not
// resolved: |lap g| > 2 stderr(lap g) on no more cells than noise alone gives (4.55 % + 3
// binomial sigma; A and its value then come back, converged false). Without errors (some var(r)
// not finite or 0) every var(r) is taken as 1.
// Known limit: the errors of mu enter x through |mu - mu_s| and y through g_loc, correlated, and
// var(r) leaves that covariance out (above), so the fit is biased by them: on the synthetic field
// of the tests (A = 0.8, |mu - mu_s| ~ 0.1) by +0.8 (+3.4) standard errors at mu errors of 0.001
// (0.003); at the DEM's per-cell errors (g 20 %, mu 0.05) 93 of 100 fits fail and the rest give
// A = 2.6-2.8. A from DEM cells with errors of that size is not a measurement.
// Error of A (statistical): a parametric bootstrap, the input errors carried through the whole fit:
// `bootstrap` (100) redraws of every cell's gammadot, mu and p from N(value, stderr^2),
// independently, each refitted; the standard deviation of their A (and A^2). It keeps what a
// linearisation loses here: each g enters five equations (the neighbours' errors are correlated),
// and the Laplacian's noise is comparable with its signal on the DEM's 1 d cells, so that the
// first-order formula evaluated at the measured x is off by a factor 4 (the synthetic tests) and
// at the model's x (y / A^2) by a factor 3 to 8 on the DEM's fields where the model fits poorly.
// The tests check the bootstrap's errors against the spread over independent noisy fields. Not
// rescaled by chi2/dof (reported: far from 1, the per-cell errors or the model are off). The
// seed is fixed (reruns agree); a warning in message when more than 10 % of the redraws fail.
// Without errors (some var(r) not finite or 0) every var(r) is 1 and
// var(A^2) = chi2/dof / sum x^2 over the uncapped cells.
// Error from mu(I): A^2(mu_s, mu_2, I0) refitted at each parameter +- one standard error (central
// differences, a secant over the parameter's error, robust to the capped set changing), then
// J C J^T with the mu(I) fit's covariance C. stderr(A) = stderr(A^2) / (2 A), both added in
// quadrature.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "compare/calibration/cell_selection.hpp"
#include "compare/fits/fits.hpp"
#include "continuum/nonlocal_law.hpp"

namespace silo {

// The continuum's pointwise definitions (continuum/nonlocal_law.hpp), used at d = rho = 1 without
// the continuum's p_min.
using continuum::nonlocal_cooperativity_length;
using continuum::nonlocal_local_fluidity;

// One fields grid: g = gammadot / mu with the inputs' errors, and which cells are centres and
// which may be neighbours. All arrays grid.size() long.
struct FluidityCells {
  FieldGrid grid;
  std::vector<double> gammadot, gammadot_se, mu, mu_se, P, P_se;
  std::vector<char> centre, neighbour;
  double g(std::size_t k) const { return gammadot[k] / mu[k]; }
};
// From a calibration's cell fields: centres the flowing cells, neighbours the candidates.
FluidityCells fluidity_cells(const CellFields& c);

struct NonlocalCell {
  std::size_t set = 0, k = 0;  // grid and cell index
  double lap_g = 0, g_loc = 0;
  bool capped = false;         // xi = xi_max at the fitted A: not in the fit
};

struct NonlocalFit {
  FitParameter A;    // stderr: statistical and from mu(I) in quadrature
  FitParameter A2;   // A^2 with its statistical error
  double A_stat_error = std::numeric_limits<double>::quiet_NaN();
  double A_mu_error = std::numeric_limits<double>::quiet_NaN();  // 0 when mu(I) was held exact
  double mu_s = 0, b = 0, xi_max = 0;
  FitParameter b_derived;  // b = (mu_2 - mu_s) / I0 with its error, or the fixed b (error 0)
  std::size_t centres = 0;       // flowing cells offered
  std::size_t cells_used = 0;    // uncapped cells with a Laplacian: the fit
  std::size_t cells_capped = 0;  // with a Laplacian, xi capped
  std::size_t laplacian_resolved = 0;  // with |lap g| > 2 stderr(lap g) (noise alone: 4.55 %)
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  std::size_t dof = 0;
  bool weighted = false, converged = false;
  std::size_t chi2_evaluations = 0;  // of the fit
  std::size_t bootstrap = 0, bootstrap_failed = 0;  // redraws made, and failed
  std::string message;           // why it failed (converged false), or a warning
  std::vector<NonlocalCell> cells;  // every centre with a Laplacian
};

// A at fixed mu_s, b and xi_max (A_mu_error 0); bootstrap < 2: no statistical error (NaN). Never
// throws for a failed fit: converged false and message say why (too few cells, chi2 least at an
// end of the search).
NonlocalFit fit_nonlocal_amplitude(const std::vector<FluidityCells>& sets, double mu_s, double b,
                                   double xi_max, std::size_t bootstrap = 100);

// The same with mu_s (and b, unless b_fixed > 0) from a mu(I) fit, its covariance propagated.
NonlocalFit fit_nonlocal_amplitude(const std::vector<FluidityCells>& sets, const MuOfIFit& mu_fit,
                                   double b_fixed, double xi_max, std::size_t bootstrap = 100);

}  // namespace silo
