// Smooth coarse-graining kernels (physics.md section 6.1; Weinhart et al. 2012, Goldhirsch 2010):
// a radially symmetric W(r) >= 0 on the plane with compact support r < cutoff, normalised so that
// its integral over the plane is 1 [1/d^2]. The coarse-grained density of point masses m_i at r_i
// is then rho(r) = sum_i m_i W(|r - r_i|), and its gradient needs only W'(r): grad_r W(|r - r_i|)
// = W'(s)/s (r - r_i), s = |r - r_i|. Each kernel is its own class (cg_kernel_lucy.cpp,
// cg_kernel_gaussian.cpp); the Heaviside cells of the paper are not one of them (coarse_graining.cpp).
#pragma once

#include <memory>

#include "compare/case/case.hpp"

namespace silo::dem {

class CgKernel {
 public:
  virtual ~CgKernel() = default;
  virtual double cutoff() const = 0;  // support radius c [d]: W = W' = 0 for r >= c
  virtual double value(double r) const = 0;  // W(r) [1/d^2], r >= 0
  // W'(r) / r [1/d^4], finite as r -> 0 (both kernels have W'(0) = 0), so that
  // grad W = derivative_over_r(|s|) s without a division by |s|.
  virtual double derivative_over_r(double r) const = 0;
};

// The case's smooth kernel; nullptr for "heaviside" (the square cells). Throws
// std::invalid_argument for an unknown name (the case schema only lets the three through).
std::unique_ptr<const CgKernel> make_cg_kernel(const CoarseGrainingSpec& spec);

}  // namespace silo::dem
