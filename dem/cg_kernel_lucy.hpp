// The Lucy kernel in 2D (Lucy 1977; Weinhart et al. 2012, eq. 3.6 with the 2D normalisation):
//   W(r) = 5/(pi c^2) (1 + 3 r/c) (1 - r/c)^3   for r < c, 0 beyond,
// a quartic in r/c with W(c) = W'(c) = W''(c) = 0 and W'(0) = 0. Normalisation:
//   2 pi int_0^c W r dr = 10 int_0^1 x (1 - 6x^2 + 8x^3 - 3x^4) dx = 10 (1/2 - 3/2 + 8/5 - 1/2) = 1.
// Per-axis standard deviation: sqrt(<r^2>/2) = sqrt(10/112) c = 0.299 c.
#pragma once

#include "dem/cg_kernel.hpp"

namespace silo::dem {

class LucyKernel final : public CgKernel {
 public:
  explicit LucyKernel(double cutoff);  // c > 0 [d]
  double cutoff() const override { return c_; }
  double value(double r) const override;
  double derivative_over_r(double r) const override;

 private:
  double c_, norm_;  // norm_ = 5 / (pi c^2)
};

}  // namespace silo::dem
