// The steady packing-fraction transport of mu_of_I_dilatancy (continuum/dilatancy_transport.hpp):
//  * a column with uniform downward velocity V, shear rate G and a linear critical state
//    Phi(y) = a + b y has the closed form of the 1D relaxation V dphi/ds = -lambda (phi - Phi),
//    lambda = K G phi_lag, s the depth below the inflow: first-order upwind converges at order 1;
//  * on any flow field the upwind M-matrix keeps phi between the smallest and the largest Phi it
//    relaxes to and carries in (a discrete maximum principle), periodic or walled;
//  * K -> infinity gives phi = Phi, the mu_of_I_phi_of_I limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "continuum/dilatancy_transport.hpp"

namespace sc = silo::continuum;

namespace {

struct Column {
  double H = 4, V = 2, G = 1.5, K = 2, lag = 0.8, a = 0.7, b = 0.03;
  double lambda() const { return K * G * lag; }
  double phi_eq(double y) const { return a + b * y; }
  // psi = phi - Phi obeys psi' = -(lambda / V) psi + b in s = H - y, psi(0) = 0.
  double exact(double y) const {
    const double s = H - y, r = lambda() / V;
    return phi_eq(y) + (b / r) * (1 - std::exp(-r * s));
  }
};

sc::DilatancyInput column_input(const Column& col, int n) {
  const double h = col.H / n;
  sc::DilatancyInput in;
  in.u_faces.assign(2 * static_cast<std::size_t>(n), 0.0);       // side walls
  in.v_faces.assign(static_cast<std::size_t>(n) + 1, -col.V);     // down through every face
  in.shear_rate.assign(static_cast<std::size_t>(n), col.G);
  in.phi_lag.assign(static_cast<std::size_t>(n), col.lag);
  for (int j = 0; j < n; ++j) in.phi_eq.push_back(col.phi_eq((j + 0.5) * h));
  in.K = col.K;
  return in;
}

}  // namespace

TEST(DilatancyTransport, ColumnRelaxesAsTheClosedFormAtFirstOrder) {
  const Column col;
  std::vector<double> err;
  for (int n : {16, 32, 64, 128}) {
    const double h = col.H / n;
    const sc::DilatancyTransport t = sc::transport_packing({1, n, h, false}, column_input(col, n));
    ASSERT_TRUE(t.converged);
    // Down the silo the first sweep solves a downward flow exactly; the second confirms it.
    EXPECT_LE(t.sweeps, 2);
    double e = 0;
    for (int j = 0; j < n; ++j) e = std::max(e, std::abs(t.phi[static_cast<std::size_t>(j)] - col.exact((j + 0.5) * h)));
    err.push_back(e);
    // The error is the inflow's: the top cell, fed only through the surface, sits at Phi of its
    // centre, b h / 2 from the closed form's surface value, and the offset decays with depth; the
    // interior upwind error stays below it.
    EXPECT_LE(e, 0.5 * col.b * h) << n;
  }
  std::printf("dilatancy column: Linf errors %.3e %.3e %.3e %.3e, orders %.3f %.3f %.3f\n", err[0], err[1], err[2],
              err[3], std::log2(err[0] / err[1]), std::log2(err[1] / err[2]), std::log2(err[2] / err[3]));
  // First-order upwind (and the inflow at Phi of the top cell, an O(h) boundary value): order 1.
  for (std::size_t k = 1; k < err.size(); ++k) {
    const double p = std::log2(err[k - 1] / err[k]);
    EXPECT_GT(p, 0.85);
    EXPECT_LT(p, 1.15);
  }
}

TEST(DilatancyTransport, StaysBetweenTheCriticalStatesItRelaxesToOnAnyFlow) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> vel(-3, 3), rate(0, 2), pack(0.6, 0.84);
  for (bool periodic : {false, true}) {
    const int nx = 17, ny = 23;
    const std::size_t snx = nx, sny = ny;
    sc::DilatancyInput in;
    in.u_faces.resize((snx + 1) * sny);
    for (std::size_t j = 0; j < sny; ++j)
      for (std::size_t i = 0; i <= snx; ++i)
        in.u_faces[j * (snx + 1) + i] = (!periodic && (i == 0 || i == snx)) ? 0.0 : vel(rng);
    if (periodic)
      for (std::size_t j = 0; j < sny; ++j) in.u_faces[j * (snx + 1) + snx] = in.u_faces[j * (snx + 1)];
    in.v_faces.resize(snx * (sny + 1));
    for (double& v : in.v_faces) v = vel(rng);
    in.shear_rate.resize(snx * sny);
    in.phi_lag.resize(snx * sny);
    in.phi_eq.resize(snx * sny);
    for (std::size_t q = 0; q < snx * sny; ++q) {
      in.shear_rate[q] = rate(rng);
      in.phi_lag[q] = pack(rng);
      in.phi_eq[q] = pack(rng);
    }
    for (double K : {0.01, 1.0, 100.0}) {
      in.K = K;
      const sc::DilatancyTransport t = sc::transport_packing({nx, ny, 0.5, periodic}, in);
      ASSERT_TRUE(t.converged) << "K " << K << " periodic " << periodic << " sweeps " << t.sweeps;
      const auto [lo, hi] = std::minmax_element(in.phi_eq.begin(), in.phi_eq.end());
      for (double p : t.phi) {
        // Convex combinations of the neighbours and Phi: bounds to round-off.
        EXPECT_GE(p, *lo - 1e-12);
        EXPECT_LE(p, *hi + 1e-12);
      }
    }
  }
}

TEST(DilatancyTransport, LargeKGivesTheCriticalState) {
  // The column of the first test: phi - Phi ~ b V / lambda falls as 1 / K.
  Column col;
  const int n = 64;
  double prev = 0;
  for (double K : {10.0, 100.0, 1000.0}) {
    col.K = K;
    const sc::DilatancyInput in = column_input(col, n);
    const sc::DilatancyTransport t = sc::transport_packing({1, n, col.H / n, false}, in);
    double d = 0;
    for (std::size_t q = 0; q < in.phi_eq.size(); ++q) d = std::max(d, std::abs(t.phi[q] - in.phi_eq[q]));
    // The discrete rows, psi = phi - Phi: (V / h + lambda) psi_c = V psi_above / h + V b, psi = 0
    // in the top cell (its inflow is at Phi), so psi rises monotonically to b V / lambda, the
    // continuous far field too: a tenth per decade of K once V / lambda << H.
    if (prev > 0) {
      EXPECT_NEAR(d / prev, 0.1, 0.02) << K;
    }
    prev = d;
    EXPECT_LE(d, col.b * col.V / col.lambda() * (1 + 1e-9)) << K;  // to round-off
  }
}

TEST(DilatancyTransport, RefusesInputsThatDoNotMatchTheGrid) {
  const Column col;
  sc::DilatancyInput in = column_input(col, 8);
  EXPECT_THROW(sc::transport_packing({2, 8, 0.5, false}, in), std::invalid_argument);
  in.K = 0;
  EXPECT_THROW(sc::transport_packing({1, 8, 0.5, false}, in), std::invalid_argument);
}
