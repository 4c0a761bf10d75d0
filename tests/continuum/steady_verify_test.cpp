// Verification of the steady Picard solver (continuum/steady_solver.hpp) against the closed forms
// the transient solver is verified with (verify_test.cpp), and against the transient solver itself
// (docs/continuum-numerics.md section 8):
//  * plane Poiseuille with constant viscosity: observed order of the velocity error;
//  * the Bagnold mu(I) profile on an inclined plane: observed order;
//  * the smoke silo (W = 20, D = 8, H = 15, h = 1) through continuum::run with solver "steady";
//  * steady and transient solvers reach the same discrete steady state on that silo;
//  * a stop request (SolverConfig::stop) ends both with silo::Interrupted, leaving nothing behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <petscsys.h>

#include "compare/case/case_file.hpp"
#include "compare/io/interrupted.hpp"
#include "continuum/continuum_run.hpp"
#include "continuum/solver.hpp"
#include "continuum/steady_solver.hpp"
#include "verify_cases.hpp"

namespace sc = silo::continuum;
namespace sv = silo::continuum::verify;

namespace {

double order(double e_coarse, double e_fine) { return std::log2(e_coarse / e_fine); }

// The Picard iteration stops when max|du| / max|u| < picard_tolerance: 1e-10 puts the iteration
// error far below the discretisation errors measured here (>= 1e-5 relative).
constexpr double kPicard = 1e-10;

// Vertical channel of width 2 between no-slip walls, open at the top and over the whole base:
// v(x) = -(rho g / 2 eta) (1 - x^2), Q = 2 rho g / (3 eta) (as in verify_test.cpp).
struct PoiseuilleError {
  double linf = 0, q_rel = 0;
};
PoiseuilleError poiseuille(int n) {
  sc::SolverConfig c;
  c.nx = n;
  c.ny = 4;
  c.h = 2.0 / n;
  c.x0 = -1.0;
  c.orifice_half = 1.0;
  c.rho_b = 1.0;
  silo::RheologySpec s;
  s.eta_min = s.eta_max = 1.0;
  c.rheology = sc::make_rheology(s);
  c.picard_tolerance = kPicard;
  c.progress_every = 0;
  std::ostringstream log;
  const sc::SolverOutput o = sc::solve_steady(c, log);
  EXPECT_TRUE(o.converged) << "N = " << n << "\n" << log.str();
  PoiseuilleError e;
  for (int j = 1; j < c.ny; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = c.x0 + (i + 0.5) * c.h;
      e.linf = std::max(e.linf, std::abs(o.v_faces[static_cast<std::size_t>(j * n + i)] + 0.5 * (1 - x * x)));
    }
  e.q_rel = std::abs(o.q_out - 2.0 / 3.0) / (2.0 / 3.0);
  return e;
}

// Inclined layer of depth 4 at tan(theta) = 0.45, periodic in x: the Bagnold profile
// u(y) = (2/3) I_theta sqrt(rho_b g cos(theta)) (Hl^{3/2} - (Hl - y)^{3/2}) (verify_test.cpp).
double bagnold_error(int n, double* u_surface = nullptr, long long* iterations = nullptr) {
  const double Hl = 4.0, tan_t = sv::kLayerTan, th = std::atan(tan_t), rho_b = 0.84;
  silo::RheologySpec s;
  sv::set_layer_bounds(s);
  sc::SolverConfig c = sv::inclined_layer(n, Hl, rho_b);
  c.rheology = sc::make_rheology(s);
  const double I_t = c.rheology.I0 * (tan_t - c.rheology.mu_s) / (c.rheology.mu_2 - tan_t);
  c.picard_tolerance = kPicard;
  std::ostringstream log;
  const sc::SolverOutput o = sc::solve_steady(c, log);
  EXPECT_TRUE(o.converged) << "N = " << n << "\n" << log.str();
  const double k = (2.0 / 3.0) * I_t * std::sqrt(rho_b * std::cos(th));
  double e = 0;
  for (int j = 0; j < n; ++j) {
    const double y = (j + 0.5) * c.h;
    const double exact = k * (std::pow(Hl, 1.5) - std::pow(Hl - y, 1.5));
    for (int i = 0; i < c.nx; ++i)
      e = std::max(e, std::abs(o.u_faces[static_cast<std::size_t>(j * o.nux + i)] - exact));
  }
  if (u_surface) *u_surface = k * std::pow(Hl, 1.5);
  if (iterations) *iterations = static_cast<long long>(o.steps);
  return e;
}

// The SolverConfig continuum::run builds for the smoke case (continuum_run.cpp), so that both
// solvers can be called directly with test tolerances.
sc::SolverConfig smoke_config(const silo::Case& k) {
  sc::SolverConfig cfg;
  cfg.h = k.continuum.cell_size;
  cfg.nx = static_cast<int>(std::lround(k.silo.width / cfg.h));
  cfg.ny = static_cast<int>(std::lround(k.silo.fill_height / cfg.h));
  cfg.x0 = -0.5 * k.silo.width;
  cfg.orifice_half = 0.5 * k.silo.orifice;
  cfg.wall = sc::make_wall_law(k);
  cfg.rho_b = 0.84;
  cfg.rheology = sc::make_rheology(k.rheology);
  cfg.model = sc::make_rheology_model(k, cfg.rho_b);
  cfg.cfl = k.continuum.cfl;
  cfg.dt_max = k.continuum.cfl * cfg.h;
  cfg.progress_every = 0;
  return cfg;
}

}  // namespace

TEST(SteadyVerify, PoiseuilleSecondOrder) {
  const PoiseuilleError e8 = poiseuille(8), e16 = poiseuille(16), e32 = poiseuille(32);
  const double p1 = order(e8.linf, e16.linf), p2 = order(e16.linf, e32.linf);
  std::printf("steady Poiseuille Linf errors %.3e %.3e %.3e, orders %.3f %.3f; Q errors %.2e %.2e %.2e\n",
              e8.linf, e16.linf, e32.linf, p1, p2, e8.q_rel, e16.q_rel, e32.q_rel);
  // The same discrete equations as the transient solver (verify_test: orders 2.000, Q error below
  // 2e-3 at 32 cells): the 5-point viscous operator is second order for a quadratic profile.
  EXPECT_GT(p1, 1.7);
  EXPECT_GT(p2, 1.7);
  EXPECT_LT(e32.q_rel, 2e-3);
}

TEST(SteadyVerify, BagnoldProfileConverges) {
  double us = 0;
  long long it8 = 0, it16 = 0, it32 = 0;
  const double e8 = bagnold_error(8, nullptr, &it8), e16 = bagnold_error(16, nullptr, &it16),
               e32 = bagnold_error(32, &us, &it32);
  const double p1 = order(e8, e16), p2 = order(e16, e32);
  std::printf("steady Bagnold Linf errors %.3e %.3e %.3e (surface velocity %.3f), orders %.3f %.3f, "
              "Picard iterations %lld %lld %lld\n",
              e8, e16, e32, us, p1, p2, it8, it16, it32);
  // Second order as for the transient solver (verify_test: 2.17, 2.05; error < 0.5 % of u_s).
  EXPECT_GT(p1, 1.7);
  EXPECT_GT(p2, 1.7);
  EXPECT_LT(e32 / us, 5e-3);
}

TEST(SteadyVerify, SmokeSiloThroughRun) {
  silo::Case c = sv::smoke_silo("smoke");
  c.continuum.solver = "steady";
  std::ostringstream log;
  const sc::ContinuumResult r = sc::run(c, log);
  const auto& s = r.summary;
  const double mf = s["mass_flow_rate"].get<double>();
  std::printf("steady smoke silo: m_f %.5f, iterations %lld, wall %.2f s, div %.2e, in %.6f out %.6f\n", mf,
              static_cast<long long>(s["steps"].get<std::int64_t>()), s["wall_seconds"].get<double>(),
              s["residuals"]["div_u_max_relative"].get<double>(), s["area_flux_in"].get<double>(),
              s["area_flux_out"].get<double>());
  EXPECT_TRUE(s["converged"].get<bool>()) << log.str();
  EXPECT_GT(mf, 0.0);
  // The continuity rows are solved with the coupled system (GMRES preconditioned by a direct
  // factorisation of it): div u is at round-off relative to max |u| / h.
  EXPECT_LT(s["residuals"]["div_u_max_relative"].get<double>(), 1e-8);
  // Summing the continuity rows over the cells gives inflow - outflow: equal to the same level.
  EXPECT_NEAR(s["area_flux_in"].get<double>(), s["area_flux_out"].get<double>(),
              1e-8 * s["area_flux_out"].get<double>());
  EXPECT_NEAR(s["mass_flow_rate_in"].get<double>(), mf, 1e-8 * mf);
}

// Grid sequencing where the 2h grid cannot carry the orifice (D = 6 at h = 1: its edges fall at
// cell centres of the h = 2 grid): the steady solver starts from a 2h solve with the nearest orifice
// the 2h grid allows (D' = 8) and reaches the steady state it reaches from rest. Both stop at
// du/u < 1e-5 (continuum.picard_tolerance) with Picard's linear rate of ~0.9 per iteration, an
// iteration error of ~1e-4 in u: m_f agrees to 1e-3. The start must save iterations.
TEST(SteadyVerify, OddOrificeStartsFromTheNearestCoarseOrifice) {
  silo::Case c = sv::smoke_silo("smoke_d6");
  c.silo.orifice = 6;
  c.silo.fill_height = 16;  // the h = 2 grid needs an even H
  c.continuum.solver = "steady";
  std::ostringstream log1, log2;
  const sc::ContinuumResult seq = sc::run(c, log1);
  silo::Case rest_case = c;
  rest_case.continuum.grid_error = false;
  const sc::ContinuumResult rest = sc::run(rest_case, log2);
  const auto& s = seq.summary;
  ASSERT_TRUE(s["converged"].get<bool>()) << log1.str();
  ASSERT_TRUE(rest.summary["converged"].get<bool>()) << log2.str();
  const std::string from = s["grid_error"]["fine_solve_started_from"].get<std::string>();
  EXPECT_EQ(from.rfind("a solve at cell size 2 with orifice 8", 0), 0u) << from;
  EXPECT_TRUE(s["grid_error"]["quantities"]["mass_flow_rate"]["error"].is_null());  // still no estimate
  const double mf = s["mass_flow_rate"].get<double>(), mf0 = rest.summary["mass_flow_rate"].get<double>();
  std::printf("D = 6 smoke silo: m_f %.6f from the D' = 8 start (%lld iterations), %.6f from rest (%lld)\n", mf,
              static_cast<long long>(s["steps"].get<std::int64_t>()), mf0,
              static_cast<long long>(rest.summary["steps"].get<std::int64_t>()));
  EXPECT_NEAR(mf, mf0, 1e-3 * mf0);
  EXPECT_LT(s["steps"].get<std::int64_t>(), rest.summary["steps"].get<std::int64_t>());
}

TEST(SteadyVerify, SameDiscreteSteadyStateAsTransient) {
  const silo::Case k = sv::smoke_silo("smoke");
  sc::SolverConfig ct = smoke_config(k);
  // The transient solver stops at |du/dt| / max|u| < velocity_tolerance; its distance to the fixed
  // point is then about velocity_tolerance tau, tau the slowest relaxation time of the discharge,
  // bounded by the time it took to get there (t_end). Tightened here from the defaults (1e-3 on Q).
  ct.steady_tolerance = 1e-9;
  ct.velocity_tolerance = 1e-8;
  ct.t_max = 400;
  sc::SolverConfig cs = ct;
  cs.picard_tolerance = kPicard;
  std::ostringstream log;
  const sc::SolverOutput ot = sc::solve(ct, log);
  const sc::SolverOutput os = sc::solve_steady(cs, log);
  ASSERT_TRUE(ot.converged) << log.str();
  ASSERT_TRUE(os.converged) << log.str();
  double umax = 0, du = 0, pmax = 0, dp = 0;
  for (std::size_t q = 0; q < ot.u_faces.size(); ++q) {
    umax = std::max(umax, std::abs(os.u_faces[q]));
    du = std::max(du, std::abs(os.u_faces[q] - ot.u_faces[q]));
  }
  for (std::size_t q = 0; q < ot.v_faces.size(); ++q) {
    umax = std::max(umax, std::abs(os.v_faces[q]));
    du = std::max(du, std::abs(os.v_faces[q] - ot.v_faces[q]));
  }
  for (std::size_t q = 0; q < ot.p.size(); ++q) {
    pmax = std::max(pmax, std::abs(os.p[q]));
    dp = std::max(dp, std::abs(os.p[q] - ot.p[q]));
  }
  const double dq = std::abs(os.q_out - ot.q_out) / os.q_out;
  const double tol = ct.velocity_tolerance * ot.t + cs.picard_tolerance;
  std::printf("steady vs transient smoke silo: max|du|/max|u| %.2e, max|dp|/max|p| %.2e, dQ/Q %.2e "
              "(tolerance %.2e; transient t %.1f, %lld steps; steady %lld iterations)\n",
              du / umax, dp / pmax, dq, tol, ot.t, static_cast<long long>(ot.steps),
              static_cast<long long>(os.steps));
  EXPECT_LT(du / umax, tol);
  EXPECT_LT(dq, tol);
  EXPECT_LT(dp / pmax, tol);
}

// A stop request (SolverConfig::stop, siloflow's SIGINT/SIGTERM flag) ends either solver with
// silo::Interrupted at its first iteration or step, leaves none of its default PETSc options in the
// database, and the same configuration then solves as before.
TEST(SteadyVerify, AStopEndsBothSolversWithInterruptedAndLeavesNothingBehind) {
  const silo::Case k = sv::smoke_silo("smoke");
  sc::SolverConfig cfg = smoke_config(k);
  std::atomic<bool> stop{true};
  cfg.stop = &stop;
  std::ostringstream log;
  try {
    (void)sc::solve_steady(cfg, log);
    ADD_FAILURE() << "the steady solver did not stop";
  } catch (const silo::Interrupted& e) {
    EXPECT_NE(std::string(e.what()).find("was stopped at steady iteration 1"), std::string::npos) << e.what();
  }
  try {
    (void)sc::solve(cfg, log);
    ADD_FAILURE() << "the transient solver did not stop";
  } catch (const silo::Interrupted& e) {
    EXPECT_NE(std::string(e.what()).find("was stopped at time step 1 (t = 0)"), std::string::npos) << e.what();
  }
  for (const char* name : {"-steady_pc_type", "-steady_ksp_type", "-visc_pc_type", "-proj_pc_type"}) {
    PetscBool has = PETSC_FALSE;
    ASSERT_EQ(PetscOptionsHasName(nullptr, nullptr, name, &has), 0);
    EXPECT_FALSE(has) << name;
  }
  stop = false;
  cfg.picard_tolerance = kPicard;
  const sc::SolverOutput o = sc::solve_steady(cfg, log);
  EXPECT_TRUE(o.converged) << log.str();
  EXPECT_GT(o.q_out, 0);
}
