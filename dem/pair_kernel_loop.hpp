// The body of pass 1 of the pair kernel (dem/pair_kernel.hpp), included by each variant's
// translation unit, which compiles it with its own instruction set. Internal linkage, so the
// variants do not collide at link time; contact_force is always inlined for the same reason.
#pragma once

#include <cmath>
#ifdef __AVX512F__
#include <immintrin.h>  // _mm512_mask_sqrt_pd
#endif

#include "dem/pair_kernel.hpp"

namespace silo::dem {
namespace {

// One grain's state (double) or one per lane (a GCC vector of doubles).
template <class Real>
struct GrainLanes {
  Real x, y, vx, vy, omega, radius;
};

template <class Real>
struct PairForce {
  Real fx, fy, ft;  // force on the first grain (the second gets -f), and F_t
};

inline double sqrt_of(double a) { return std::sqrt(a); }
#ifdef __AVX512F__
// Eight doubles, one pair per lane (a GCC vector: its arithmetic is the scalar expression's lane by
// lane, so pair_force evaluates the same expressions for it as for double).
using Lanes8 = double __attribute__((vector_size(64)));
// IEEE, as std::sqrt per lane (the all-lanes mask: _mm512_sqrt_pd trips a GCC 12 header warning).
inline Lanes8 sqrt_of(Lanes8 a) { return _mm512_mask_sqrt_pd(a, 0xFF, a); }
#endif

// physics.md section 2 for a pair (a, b): n = (r_a - r_b)/|r_a - r_b|, t = (-n_y, n_x),
// v_t = (v_a - v_b).t - (R_a w_a + R_b w_b), force on a F_n n + F_t t. Pairs that do not touch
// get 0 (the force is computed and masked, which keeps the loop free of branches). The same
// expressions for one pair and for a vector of pairs; the compiler contracts them alike in the
// release build (the variants agree bit for bit, tests/dem/test_pair_forces.cpp), though no rule
// obliges it to.
template <class Real>
[[gnu::always_inline]] inline PairForce<Real> pair_force(const ContactLaw& law, const GrainLanes<Real>& a,
                                                         const GrainLanes<Real>& b, Real eta) {
  const Real dx = a.x - b.x, dy = a.y - b.y;
  const Real sum = a.radius + b.radius;
  const Real d2 = dx * dx + dy * dy;
  const auto touching = d2 < sum * sum;
  // Listed grains are distinct, so d2 > 0 (parked grains lie 4 d apart far outside the silo).
  const Real dist = sqrt_of(d2);
  const Real inv_dist = 1.0 / dist;
  const Real nx = dx * inv_dist, ny = dy * inv_dist;
  const Real dvx = a.vx - b.vx, dvy = a.vy - b.vy;
  const Real vn = dvx * nx + dvy * ny;
  const Real vt = -dvx * ny + dvy * nx - (a.radius * a.omega + b.radius * b.omega);
  const ContactForceOf<Real> f = contact_force(law, sum - dist, vn, vt, eta);
  const Real zero{};
  const Real fn = touching ? f.fn : zero, ft = touching ? f.ft : zero;
  return {fn * nx - ft * ny, fn * ny + ft * nx, ft};
}

// The records of grains [i0, i1), one at a time.
inline void pack_loop(const GrainArrays& a, std::size_t i0, std::size_t i1, GrainRecord* __restrict records) {
  for (std::size_t i = i0; i < i1; ++i)
    records[i] = {a.x[i], a.y[i], a.vx[i], a.vy[i], a.omega[i], a.radius[i], {0.0, 0.0}};
}

inline GrainLanes<double> grain_lanes(const GrainRecord& g) {
  return {g.x, g.y, g.vx, g.vy, g.omega, g.radius};
}

// Pairs [k0, k1) one at a time (the scalar variant, the compiler-vectorised AVX2 variant with
// gathers from the records, and the tail of the AVX-512 blocks).
inline void pair_force_loop(const PairKernelInput& in, const PairKernelOutput& out, std::size_t k0,
                            std::size_t k1) {
  const GrainRecord* __restrict g = in.grains;
  const std::uint32_t* __restrict first = in.first;
  const std::uint32_t* __restrict second = in.second;
  const double* __restrict eta = in.eta;
  double* __restrict ofx = out.fx;
  double* __restrict ofy = out.fy;
  double* __restrict oft = out.ft;
  const ContactLaw law = in.law;
#ifndef SILOFLOW_PAIR_KERNEL_SCALAR
#pragma omp simd
#endif
  for (std::size_t k = k0; k < k1; ++k) {
    const PairForce<double> f = pair_force(law, grain_lanes(g[first[k]]), grain_lanes(g[second[k]]), eta[k]);
    ofx[k] = f.fx;
    ofy[k] = f.fy;
    oft[k] = f.ft;
  }
}

}  // namespace
}  // namespace silo::dem
