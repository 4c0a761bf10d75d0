// One wrapper around GSL's nonlinear least squares (gsl_multifit_nlinear, trust region with
// Levenberg-Marquardt steps) shared by the Beverloo, Janssen and mu(I) fits.
//
// Minimises chi2 = sum_i w_i (model(x_i; p) - y_i)^2 with
//  * measurement errors sigma_i given: w_i = 1 / sigma_i^2, and the covariance is (J^T W J)^-1,
//    NOT rescaled (the errors are taken at face value; chi2/dof then tells whether they are right);
//  * no errors given: w_i = 1, and the covariance (J^T J)^-1 is scaled by chi2 / dof, i.e. the
//    scatter of the residuals estimates the measurement error.
// The standard error of p_j is sqrt(C_jj). Points where x, y or sigma is not finite are dropped.
// GSL's abort-on-error handler is switched off during the fit (and restored after).
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace silo {

struct FitParameter {
  double value = std::numeric_limits<double>::quiet_NaN();
  double error = std::numeric_limits<double>::quiet_NaN();  // one standard error
};

struct FitStatus {
  double chi2 = std::numeric_limits<double>::quiet_NaN();  // weighted if sigma given
  std::size_t n_points = 0;                                // points used (finite)
  std::size_t dof = 0;                                     // n_points - parameters
  bool weighted = false;                                   // sigma given: errors not rescaled
  bool converged = false;                                  // GSL reported convergence
  std::size_t iterations = 0;
  std::string message;                                     // GSL's reason, on failure
  std::vector<double> covariance;                          // p x p, row major, as used for errors
};

// model(x, p, grad) returns the model at x and writes d model / d p_j into grad (size p).
using FitModel = std::function<double(double x, std::span<const double> p, std::span<double> grad)>;

struct LeastSquaresResult {
  std::vector<double> value, error;  // parameters and their standard errors
  FitStatus status;
};

// Throws std::invalid_argument if the spans differ in length (sigma may be empty), if a given
// sigma is <= 0, or if fewer finite points than parameters + 1 remain.
LeastSquaresResult least_squares_fit(const FitModel& model, std::span<const double> x,
                                     std::span<const double> y, std::span<const double> sigma,
                                     std::vector<double> start);

}  // namespace silo
