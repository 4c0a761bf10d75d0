// Coarse graining with a smooth kernel W (dem/cg_kernel.hpp, physics.md section 6.1), evaluated
// at the cell centres r_c of the same grid as the Heaviside cells. Per snapshot, over grains i
// with |r_c - r_i| < c and contacts whose branch comes within c of r_c (Weinhart et al. 2012):
//   rho(r_c)     += sum m_i W(r_c - r_i)               (and the same for phi: rho = 1)
//   p(r_c)       += sum m_i v_i W,   K(r_c) += sum m_i v_i (x) v_i W
//   grad rho     += sum m_i grad W,  grad p_a += sum m_i v_ia grad W   (grad with respect to r_c)
//   sigma^c(r_c) += sum_contacts f (x) r psi(r_c),  psi = int_0^1 W(r_c - r_p - s r) ds,
// r = r_i - r_p the branch from the partner's centre (or the wall contact point) r_p to the grain
// centre r_i, f the force on grain i. psi is Gauss-Legendre quadrature over the part of the
// branch inside the support, split at the point closest to r_c (where the integrand is least
// smooth): 2 x 8 points, error against adaptive Simpson 1e-11 of the peak psi for the Gaussian
// and 2e-7 for Lucy, whose r^3 term is nearly |t - t0|^3 on a branch passing close to r_c
// (tests/dem/test_cg_kernels.cpp). The sums are already per unit area; the fields divide
// by the number of snapshots only. The base and side-wall records are binned as with the
// Heaviside cells (accumulate_wall_records).
#pragma once

#include "compare/fields/field_set.hpp"
#include "dem/cg_kernel.hpp"
#include "dem/coarse_graining.hpp"

namespace silo::dem {

// Adds one snapshot of `s` to kernel-layout sums (SumsLayout::kernel; throws otherwise).
void accumulate_kernel_snapshot(const SiloSystem& s, const CgKernel& kernel, CoarseSums& sums);

// psi(r_c) of the branch p -> q: int_0^1 W(|r_c - p - s (q - p)|) ds (the quadrature above).
double branch_weight(const CgKernel& kernel, double cx, double cy, double px, double py, double qx,
                     double qy);

// The velocity gradient of kernel sums by the product rule, V = p / rho:
//   d V_a / d x_b = (d p_a / d x_b - V_a d rho / d x_b) / rho,
// as the fields dvx_dx, dvx_dy, dvy_dx, dvy_dy (NaN where rho = 0); velocity_gradient()
// (compare/fields/derived_fields.hpp) takes them instead of finite differences.
void add_kernel_velocity_gradient(const CoarseSums& sums, FieldSet& fs);

}  // namespace silo::dem
