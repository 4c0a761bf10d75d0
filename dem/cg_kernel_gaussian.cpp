#include "dem/cg_kernel_gaussian.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace silo::dem {

GaussianKernel::GaussianKernel(double sigma, double cutoff_in_sigma)
    : inv_two_var_(1 / (2 * sigma * sigma)), c_(cutoff_in_sigma * sigma) {
  if (!(sigma > 0) || !(cutoff_in_sigma >= 1))
    throw std::invalid_argument("Gaussian kernel: sigma must be positive and the cutoff at least 1 sigma");
  e_c_ = std::exp(-c_ * c_ * inv_two_var_);
  const double pi = std::numbers::pi;
  norm_ = 1 / (2 * pi * sigma * sigma * (1 - e_c_) - pi * c_ * c_ * e_c_);
}

double GaussianKernel::value(double r) const {
  if (r >= c_) return 0;
  return norm_ * (std::exp(-r * r * inv_two_var_) - e_c_);
}

// W'(r) = -A r / sigma^2 exp(-r^2 / 2 sigma^2): the shift is a constant.
double GaussianKernel::derivative_over_r(double r) const {
  if (r >= c_) return 0;
  return -2 * norm_ * inv_two_var_ * std::exp(-r * r * inv_two_var_);
}

}  // namespace silo::dem
