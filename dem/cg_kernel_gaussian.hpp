// The truncated Gaussian in 2D (as in MercuryCG, Weinhart et al. 2012), shifted to vanish at the
// cutoff c = n sigma and renormalised:
//   W(r) = A (exp(-r^2 / (2 sigma^2)) - e_c)   for r < c, 0 beyond,   e_c = exp(-c^2 / (2 sigma^2)),
//   1/A = 2 pi int_0^c (exp(-r^2/2sigma^2) - e_c) r dr = 2 pi sigma^2 (1 - e_c) - pi c^2 e_c.
// Why shifted: a kernel that jumps by W(c) at its cutoff has a ring of delta functions in its
// derivative that a pointwise derivative of the field misses, which biases a velocity gradient by
// the factor 1 - pi c^2 W(c) (integration by parts of int s_y dW/ds_y): 5.0 % for the plain
// Gaussian cut at 3 sigma. Shifted, W is continuous and int s_y dW/ds_y dA = -1 holds exactly.
// The shift lowers the per-axis standard deviation to 0.94 sigma at n = 3.
#pragma once

#include "dem/cg_kernel.hpp"

namespace silo::dem {

class GaussianKernel final : public CgKernel {
 public:
  GaussianKernel(double sigma, double cutoff_in_sigma);  // sigma > 0 [d], n >= 1
  double cutoff() const override { return c_; }
  double value(double r) const override;
  double derivative_over_r(double r) const override;

 private:
  double inv_two_var_, c_, e_c_, norm_;
};

}  // namespace silo::dem
