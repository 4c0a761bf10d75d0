// Benchmark (label slow): the demo silo W = 40, D = 14, H = 50 at cell size d/2 to its steady state,
// with the default solver options (docs/continuum-numerics.md). The issue asks for under a minute on
// one core; the numbers are printed for docs/performance.md. SILOFLOW_CONTINUUM_CELL overrides the
// cell size (grid-convergence runs), SILOFLOW_CONTINUUM_ORIFICE the orifice, SILOFLOW_CONTINUUM_TMAX
// the integration time (profiling).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "continuum/continuum_run.hpp"

namespace sc = silo::continuum;

TEST(ContinuumBenchmark, DemoSiloSteadyUnderAMinute) {
  silo::Case c;
  c.name = "demo";
  c.source_path = "cases/demo.toml";
  c.silo.width = 40;
  c.silo.orifice = 14;
  c.silo.fill_height = 50;
  c.continuum.cell_size = 0.5;
  if (const char* h = std::getenv("SILOFLOW_CONTINUUM_CELL")) c.continuum.cell_size = std::stod(h);
  if (const char* d = std::getenv("SILOFLOW_CONTINUUM_ORIFICE")) c.silo.orifice = std::stod(d);
  if (const char* t = std::getenv("SILOFLOW_CONTINUUM_TMAX")) c.continuum.t_max = std::stod(t);
  const sc::ContinuumResult r = sc::run(c, std::cout);
  const auto& s = r.summary;
  std::printf("demo silo h=%g D=%g: m_f %.4f steadiness %.2e converged %d steps %lld t %.2f wall %.2f s "
              "(%.2f ms/step) y_t0 %s sigma_yy_base_mean %s sigma_yy(y_t0) %s div %.1e visc_its %lld proj_its %lld\n",
              c.continuum.cell_size, c.silo.orifice, s["mass_flow_rate"].get<double>(),
              s["mass_flow_rate_steadiness"].get<double>(), s["converged"].get<bool>() ? 1 : 0,
              static_cast<long long>(s["steps"].get<std::int64_t>()), s["t_end"].get<double>(),
              s["wall_seconds"].get<double>(),
              1e3 * s["wall_seconds"].get<double>() / static_cast<double>(s["steps"].get<std::int64_t>()),
              s["y_t_axis"].dump().c_str(), s["sigma_yy_base_mean"].dump().c_str(),
              s["sigma_yy_at_y_t_axis"].dump().c_str(), s["residuals"]["div_u_max_relative"].get<double>(),
              static_cast<long long>(s["residuals"]["viscous_ksp_iterations_total"].get<std::int64_t>()),
              static_cast<long long>(s["residuals"]["projection_ksp_iterations_total"].get<std::int64_t>()));
  EXPECT_TRUE(s["converged"].get<bool>());
  EXPECT_GT(s["mass_flow_rate"].get<double>(), 0.0);
  if (c.continuum.cell_size == 0.5 && !std::getenv("SILOFLOW_CONTINUUM_TMAX")) {
    EXPECT_LT(s["wall_seconds"].get<double>(), 60.0);
  }
}
