#include "dem/cg_kernel_lucy.hpp"

#include <numbers>
#include <stdexcept>

namespace silo::dem {

LucyKernel::LucyKernel(double cutoff) : c_(cutoff), norm_(5.0 / (std::numbers::pi * cutoff * cutoff)) {
  if (!(cutoff > 0)) throw std::invalid_argument("Lucy kernel: the cutoff must be positive");
}

double LucyKernel::value(double r) const {
  if (r >= c_) return 0;
  const double x = r / c_, u = 1 - x;
  return norm_ * (1 + 3 * x) * u * u * u;
}

// d/dr [(1 + 3x)(1 - x)^3] = (3 (1 - x)^3 - 3 (1 + 3x)(1 - x)^2) / c = -12 x (1 - x)^2 / c,
// so W'(r) / r = -12 norm (1 - x)^2 / c^2.
double LucyKernel::derivative_over_r(double r) const {
  if (r >= c_) return 0;
  const double u = 1 - r / c_;
  return -12 * norm_ * u * u / (c_ * c_);
}

}  // namespace silo::dem
