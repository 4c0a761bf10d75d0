// The fluidity solve (continuum/fluidity.cpp) against closed forms: Kamrin & Koval's (2012) layer
// of uniform mu < mu_s next to a region driven above mu_s, where g decays as exp(-y / xi(mu)), with
// the observed order under refinement; uniform mu > mu_s gives g = g_loc; reuse of the solver.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <vector>

#include <petscsys.h>

#include "compare/case/case_file.hpp"
#include "continuum/fluidity.hpp"
#include "continuum/rheology_model.hpp"

namespace sc = silo::continuum;

namespace {

std::unique_ptr<sc::RheologyModel> nonlocal_model(const std::string& boundary = "neumann") {
  const silo::Case c = silo::parse_case("", "fluidity.toml",
                                        {"rheology.model=\"nonlocal\"",
                                         "rheology.fluidity_boundary=\"" + boundary + "\""});
  return sc::make_rheology_model(c, 0.84);
}

// Two layers between walls at y = -L1 and y = L2 (dg/dy = 0): g_loc = G, xi = xi1 below y = 0 and
// g_loc = 0, xi = xi2 above. With g and dg/dy continuous at y = 0 (g'' is bounded):
//   y > 0: g = C cosh((L2 - y) / xi2),   y < 0: g = G - D cosh((y + L1) / xi1),
//   D = C xi1 sinh(L2 / xi2) / (xi2 sinh(L1 / xi1)),
//   C = G / (cosh(L2 / xi2) + (xi1 / xi2) sinh(L2 / xi2) coth(L1 / xi1)).
// Far from the top wall g ~ exp(-y / xi2): the creep into the quasi-static layer.
struct Layers {
  double G, xi1, xi2, L1, L2;
  double C() const {
    return G / (std::cosh(L2 / xi2) + xi1 / xi2 * std::sinh(L2 / xi2) / std::tanh(L1 / xi1));
  }
  double g(double y) const {
    const double c = C();
    if (y > 0) return c * std::cosh((L2 - y) / xi2);
    const double d = c * xi1 * std::sinh(L2 / xi2) / (xi2 * std::sinh(L1 / xi1));
    return G - d * std::cosh((y + L1) / xi1);
  }
};

}  // namespace

TEST(Fluidity, CreepIntoQuasiStaticLayerConvergesAtSecondOrder) {
  const auto m = nonlocal_model();
  const sc::FluidityLaw& law = *m->fluidity_law();
  const double mu_hi = 0.45, mu_lo = 0.30, p = 1.0;  // mu_s = 0.32
  const Layers ex{law.local_fluidity(mu_hi, p), law.cooperativity_length(mu_hi),
                  law.cooperativity_length(mu_lo), 8.0, 24.0};
  ASSERT_EQ(law.local_fluidity(mu_lo, p), 0.0);
  ASSERT_NEAR(ex.xi2, 0.48 / std::sqrt(0.02), 1e-12);
  std::vector<double> err, hs;
  double decay_rel = 0;
  for (int ny : {32, 64, 128, 256}) {
    sc::FluidityGrid grid;
    grid.nx = 3;  // periodic in x: the solution does not depend on x
    grid.ny = ny;
    grid.h = (ex.L1 + ex.L2) / ny;
    grid.x0 = -1.5 * grid.h;
    grid.y0 = -ex.L1;
    grid.periodic_x = true;
    grid.open_top = false;  // walls at both ends
    sc::FluiditySolver solver(grid);
    std::vector<double> mu(static_cast<std::size_t>(3 * ny)), pr(mu.size(), p);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < 3; ++i) mu[static_cast<std::size_t>(j * 3 + i)] = grid.y0 + (j + 0.5) * grid.h < 0 ? mu_hi : mu_lo;
    const std::vector<double> g = solver.solve(*m, mu, pr);
    EXPECT_LT(solver.stats().residual, 1e-12);
    double e = 0;
    for (int j = 0; j < ny; ++j) {
      const double y = grid.y0 + (j + 0.5) * grid.h;
      for (int i = 0; i < 3; ++i) {
        const double gi = g[static_cast<std::size_t>(j * 3 + i)];
        e = std::max(e, std::abs(gi - ex.g(y)));
        EXPECT_GE(gi, 0.0);
      }
    }
    err.push_back(e / ex.G);
    hs.push_back(grid.h);
    // Decay length of the creep between y ~ 2 and y ~ 8 (top wall reflection exp(-2 (L2 - y) /
    // xi2) < 1e-4 there): the log slope of g against -1 / xi2.
    const int j1 = static_cast<int>(std::floor((2.0 - grid.y0) / grid.h));
    const int j2 = static_cast<int>(std::floor((8.0 - grid.y0) / grid.h));
    const double y1 = grid.y0 + (j1 + 0.5) * grid.h, y2 = grid.y0 + (j2 + 0.5) * grid.h;
    const double slope = std::log(g[static_cast<std::size_t>(j2 * 3)] / g[static_cast<std::size_t>(j1 * 3)]) / (y2 - y1);
    decay_rel = std::abs(-1.0 / slope - ex.xi2) / ex.xi2;
  }
  for (std::size_t k = 1; k < err.size(); ++k) {
    const double order = std::log(err[k - 1] / err[k]) / std::log(hs[k - 1] / hs[k]);
    std::cout << "  h " << hs[k] << ": max |g - g_exact| / G = " << err[k] << ", order " << order << "\n";
    // Second-order cell-centred scheme (interface on a face, walls by zero flux): observed > 1.7.
    EXPECT_GT(order, 1.7) << "h " << hs[k];
  }
  std::cout << "  h " << hs[0] << ": " << err[0] << "; decay length error at h " << hs.back() << ": " << decay_rel << "\n";
  EXPECT_LT(err.back(), 1e-3);
  // The exact profile's own log slope differs from 1/xi2 by the top-wall reflection (< 1e-4) and
  // the discrete one by O(h^2 / xi2^2) ~ 1e-4 at h = 0.125.
  EXPECT_LT(decay_rel, 2e-3);
}

TEST(Fluidity, UniformStressRatioAboveYieldGivesLocalFluidity) {
  // A silo-shaped grid (walls, orifice, open top): g = g_loc solves the equation and every
  // boundary condition, for both open-boundary choices.
  for (const char* bc : {"neumann", "local"}) {
    const auto m = nonlocal_model(bc);
    sc::FluidityGrid grid{20, 25, 2.0, -20.0, 0.0, false, 7.0, true};
    sc::FluiditySolver solver(grid);
    const std::size_t n = 20 * 25;
    const std::vector<double> mu(n, 0.5), p(n, 3.0);
    const double gl = m->fluidity_law()->local_fluidity(0.5, 3.0);
    const std::vector<double> g = solver.solve(*m, mu, p);
    double e = 0;
    for (double v : g) e = std::max(e, std::abs(v - gl));
    EXPECT_LT(e, 1e-12 * gl) << bc;
  }
}

TEST(Fluidity, LocalBoundaryPinsOpenFacesAndNeumannDoesNot) {
  // A column with g_loc = 0 inside and G in the top row: with "local" the open top holds g = G on
  // its face; with "neumann" the top row's fluidity diffuses down and its own value drops below G.
  sc::FluidityGrid grid{1, 40, 0.5, -0.25, 0.0, false, 0.0, true};
  sc::FluiditySolver solver(grid);
  std::vector<double> gl(40, 0.0), xi(40, 2.0);
  gl[39] = 1.0;
  const auto gn = solver.solve(gl, xi, sc::FluidityBoundary::neumann);
  const auto gd = solver.solve(gl, xi, sc::FluidityBoundary::local);
  EXPECT_LT(gn[39], 1.0);
  EXPECT_GT(gd[39], gn[39]);
  // Local: the face value 1.5 g_39 - 0.5 g_38 (linear extrapolation) sits near g_b = 1.
  EXPECT_NEAR(1.5 * gd[39] - 0.5 * gd[38], 1.0, 0.05);
  for (std::size_t j = 1; j < 40; ++j) EXPECT_GT(gd[j], gd[j - 1]);  // monotone decay downward
  // Fluidity is conserved by the Neumann operator: sum (g - g_loc) / xi^2 = 0 (the row sums of
  // -lap vanish), so sum g = sum g_loc with uniform xi.
  double s = 0;
  for (double v : gn) s += v;
  EXPECT_NEAR(s, 1.0, 1e-10);
}

TEST(Fluidity, ReusedSolverRefillsValues) {
  sc::FluidityGrid grid{80, 100, 0.5, -20.0, 0.0, false, 7.0, true};  // the demo silo at d/2
  sc::FluiditySolver solver(grid);
  const std::size_t n = 80 * 100;
  std::vector<double> gl1(n), xi1(n), gl2(n), xi2(n);
  for (std::size_t c = 0; c < n; ++c) {
    gl1[c] = 0.5 + 0.5 * std::sin(0.01 * static_cast<double>(c));
    xi1[c] = 1.0 + 0.5 * std::cos(0.013 * static_cast<double>(c));
    gl2[c] = 2.0 * gl1[c];
    xi2[c] = xi1[c];
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto a = solver.solve(gl1, xi1, sc::FluidityBoundary::neumann);
  const auto t1 = std::chrono::steady_clock::now();
  const auto b = solver.solve(gl2, xi2, sc::FluidityBoundary::neumann);
  const auto c = solver.solve(gl1, xi1, sc::FluidityBoundary::neumann);
  const auto t2 = std::chrono::steady_clock::now();
  EXPECT_EQ(solver.stats().solves, 3);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_NEAR(b[k], 2.0 * a[k], 1e-12 * (1 + std::abs(a[k])));  // linear in g_loc
    EXPECT_NEAR(c[k], a[k], 1e-13 * (1 + std::abs(a[k])));
  }
  std::cout << "  80 x 100 cells: first solve (symbolic + numeric factorisation) "
            << std::chrono::duration<double, std::milli>(t1 - t0).count() << " ms, later solves "
            << 0.5 * std::chrono::duration<double, std::milli>(t2 - t1).count() << " ms\n";
}

TEST(Fluidity, RejectsLocalModelsAndBadInput) {
  sc::FluidityGrid grid{4, 4, 1.0, -2.0, 0.0, false, 1.0, true};
  sc::FluiditySolver solver(grid);
  const silo::Case c = silo::parse_case("", "local.toml");
  const auto local = sc::make_rheology_model(c, 0.84);
  EXPECT_THROW((void)solver.solve(*local, std::vector<double>(16, 0.4), std::vector<double>(16, 1.0)),
               std::invalid_argument);
  EXPECT_THROW((void)solver.solve(std::vector<double>(15, 0.0), std::vector<double>(16, 1.0),
                                  sc::FluidityBoundary::neumann),
               std::invalid_argument);
  EXPECT_THROW((void)solver.solve(std::vector<double>(16, 0.0), std::vector<double>(16, 0.0),
                                  sc::FluidityBoundary::neumann),
               std::invalid_argument);
  EXPECT_THROW(sc::FluiditySolver(sc::FluidityGrid{0, 4, 1.0, 0, 0, false, 0, true}), std::invalid_argument);
}

TEST(Fluidity, IterativeSolverThroughTheFluidOptionsPrefix) {
  // -fluid_ksp_type cg -fluid_pc_type icc from the options database (as [continuum.petsc] or the
  // command line would set them) gives the direct solution to the Krylov tolerance (rtol 1e-12).
  sc::FluidityGrid grid{40, 50, 1.0, -20.0, 0.0, false, 7.0, true};
  const std::size_t n = 40 * 50;
  std::vector<double> gl(n), xi(n);
  for (std::size_t c = 0; c < n; ++c) {
    gl[c] = c % 7 == 0 ? 1.0 : 0.0;
    xi[c] = 0.5 + 0.02 * static_cast<double>(c % 50);
  }
  std::vector<double> direct;
  {
    sc::FluiditySolver solver(grid);
    direct = solver.solve(gl, xi, sc::FluidityBoundary::local);
    EXPECT_EQ(solver.stats().iterations, 1);
  }
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-fluid_ksp_type", "cg"), 0);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-fluid_pc_type", "icc"), 0);
  sc::FluiditySolver solver(grid);
  const auto iterative = solver.solve(gl, xi, sc::FluidityBoundary::local);
  ASSERT_EQ(PetscOptionsClearValue(nullptr, "-fluid_ksp_type"), 0);
  ASSERT_EQ(PetscOptionsClearValue(nullptr, "-fluid_pc_type"), 0);
  EXPECT_GT(solver.stats().iterations, 1);
  double e = 0, m = 0;
  for (std::size_t c = 0; c < n; ++c) {
    e = std::max(e, std::abs(iterative[c] - direct[c]));
    m = std::max(m, std::abs(direct[c]));
  }
  EXPECT_LT(e, 1e-9 * m);
}

TEST(Fluidity, AtUniformShearRateTheLocalLawIsSolvedForTheFluidity) {
  // Uniform gammadot and p with Neumann faces: lap g = 0, so g = g_loc(gammadot / g, p), which with
  // the linear local law mu = mu_s + b I, I = gammadot / sqrt(p) (d = rho = 1) is
  // g = gammadot / (mu_s + b gammadot / sqrt(p)): the local model's fluidity at that shear rate.
  const auto m = nonlocal_model();
  sc::FluidityGrid grid{20, 25, 2.0, -20.0, 0.0, false, 7.0, true};
  sc::FluiditySolver solver(grid);
  const std::size_t n = 20 * 25;
  const double gd = 0.3, p = 3.0, mu_s = 0.32, b = 0.7;  // the nonlocal defaults (mu_s, b)
  const std::vector<double> g =
      solver.solve_at_shear_rate(*m, std::vector<double>(n, gd), std::vector<double>(n, p),
                                 std::vector<double>(n, 0.0), 1e-12, 30);
  const double exact = gd / (mu_s + b * gd / std::sqrt(p));
  double e = 0;
  for (double v : g) e = std::max(e, std::abs(v - exact));
  EXPECT_LT(e, 1e-10 * exact);
  EXPECT_TRUE(solver.stats().newton_converged);
  // From g = 0 each cell starts at its local solution (bisection), which is the solution here:
  // one Newton step confirms it.
  EXPECT_EQ(solver.stats().newton_iterations, 1);
}

TEST(Fluidity, TheShearRateSolveIsAFixedPointOfTheStressRatioSolve) {
  // A shear rate falling from the orifice up a silo grid, with a creeping region (mu < mu_s) above:
  // the g returned at these shear rates, turned into the stress ratio mu = eta(g) gammadot / p, must
  // be reproduced by the fixed-mu solve (g - xi(mu)^2 lap g = g_loc(mu, p)) to the Newton tolerance.
  for (const char* bc : {"neumann", "local"}) {
    const auto m = nonlocal_model(bc);
    const int nx = 40, ny = 50;
    sc::FluidityGrid grid{nx, ny, 1.0, -20.0, 0.0, false, 7.0, true};
    sc::FluiditySolver solver(grid);
    const std::size_t n = static_cast<std::size_t>(nx * ny);
    std::vector<double> gd(n), p(n);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = -20.0 + (i + 0.5), y = j + 0.5;
        const std::size_t c = static_cast<std::size_t>(j * nx + i);
        gd[c] = 0.8 * std::exp(-(x * x) / 50.0 - y / 12.0);
        p[c] = 0.5 + 0.84 * (ny - y);
      }
    const std::vector<double> g = solver.solve_at_shear_rate(*m, gd, p, std::vector<double>(n, 0.0), 1e-11, 400);
    ASSERT_TRUE(solver.stats().newton_converged) << bc << ": change " << solver.stats().newton_change;
    std::vector<double> mu(n);
    int creeping = 0;
    for (std::size_t c = 0; c < n; ++c) {
      mu[c] = m->viscosity(gd[c], p[c], g[c]) * gd[c] / p[c];
      if (mu[c] < 0.32) ++creeping;
    }
    EXPECT_GT(creeping, static_cast<int>(n / 4)) << bc;  // the test has a quasi-static region
    EXPECT_LT(creeping, static_cast<int>(3 * n / 4)) << bc;  // and a flowing one
    const std::vector<double> again = solver.solve(*m, mu, p);
    double e = 0, gmax = 0;
    for (std::size_t c = 0; c < n; ++c) {
      e = std::max(e, std::abs(again[c] - g[c]));
      gmax = std::max(gmax, g[c]);
    }
    // Newton stopped at max |dg| <= 1e-11 max g; near-quadratic convergence leaves far less, and
    // the fixed-mu solve's own error is at round-off (1e-13).
    EXPECT_LT(e, 1e-9 * gmax) << bc;
    EXPECT_THROW((void)solver.solve_at_shear_rate(*m, gd, p, std::vector<double>(n - 1, 0.0), 1e-8, 5),
                 std::invalid_argument);
  }
}
