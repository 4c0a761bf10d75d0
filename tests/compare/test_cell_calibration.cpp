// Cell calibration for each model (compare/calibration/cell_calibration.hpp): the propagated
// shear-rate error against Monte Carlo, the flowing selection rejecting unresolved cells, mu(I) and
// Phi(I) recovered from synthetic fields within their standard errors, the nonlocal amplitude A
// recovered from a fluidity field that solves the model's discrete equation (exactly without
// noise, within its standard errors with noise, and with honest errors over many draws), the
// pointwise definitions against the continuum's own models, the files, and the input errors.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "compare/calibration/cell_calibration.hpp"
#include "compare/calibration/cell_errors.hpp"
#include "compare/case/case_file.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/io/null_warnings.hpp"
#include "continuum/rheology_model.hpp"
#include "synthetic_cells.hpp"

namespace silo {
namespace {

namespace fs = std::filesystem;
using namespace synthetic;

// ---- the shear rate's standard error ---------------------------------------------------------

// Monte Carlo: gammadot of velocity fields drawn with the given stderr has the propagated spread,
// in the interior (central differences) and at the grid's edge (one-sided, the centre in both
// stencils). 4000 draws: the sample sd is within 3 / sqrt(2 * 4000) = 3.4 % of the true one; the
// linearisation's error is (stderr / gammadot)^2 ~ 1e-4 here.
TEST(CellErrors, ShearRateStderrMatchesMonteCarlo) {
  FieldSet f;
  f.grid = FieldGrid{8, 8, 0, 0, 1, 1.5};
  const std::size_t n = f.grid.size();
  f.fields["vx"] = synthetic::field(f.grid);
  f.fields["vy"] = synthetic::field(f.grid);
  for (std::size_t j = 0; j < f.grid.ny; ++j)
    for (std::size_t i = 0; i < f.grid.nx; ++i) {
      const double x = f.grid.x_centre(i), y = f.grid.y_centre(j);
      f.fields["vx"].value[f.grid.index(i, j)] = 0.3 * y + 0.1 * x;   // shear and stretch
      f.fields["vy"].value[f.grid.index(i, j)] = -0.05 * x * x;
    }
  f.fields["vx"].stderr_value.assign(n, 0.002);
  f.fields["vy"].stderr_value.assign(n, 0.003);
  const std::vector<double> se = shear_rate_stderr(f);
  std::mt19937 rng(3);
  std::normal_distribution<double> z(0, 1);
  const std::vector<std::size_t> probe{f.grid.index(3, 4), f.grid.index(0, 0), f.grid.index(7, 2)};
  std::vector<double> sum(probe.size()), sum2(probe.size());
  constexpr int kDraws = 4000;
  for (int d = 0; d < kDraws; ++d) {
    FieldSet noisy = f;
    for (std::size_t k = 0; k < n; ++k) {
      noisy.fields["vx"].value[k] += 0.002 * z(rng);
      noisy.fields["vy"].value[k] += 0.003 * z(rng);
    }
    add_derived_fields(noisy);
    for (std::size_t p = 0; p < probe.size(); ++p) {
      const double g = noisy.at("shear_rate").value[probe[p]];
      sum[p] += g;
      sum2[p] += g * g;
    }
  }
  for (std::size_t p = 0; p < probe.size(); ++p) {
    const double mean = sum[p] / kDraws, sd = std::sqrt(sum2[p] / kDraws - mean * mean);
    EXPECT_NEAR(sd / se[probe[p]], 1.0, 0.034) << "cell " << probe[p];
  }
  // Pure shear v_x = a y on unit cells: d gammadot = d(dvx/dy) + d(dvy/dx), each a central
  // difference of variance 2 sigma^2 / 4, so stderr = sigma for equal sigma on vx and vy.
  FieldSet shear = f;
  for (std::size_t j = 0; j < f.grid.ny; ++j)
    for (std::size_t i = 0; i < f.grid.nx; ++i) {
      shear.fields["vx"].value[f.grid.index(i, j)] = 0.3 * f.grid.y_centre(j);
      shear.fields["vy"].value[f.grid.index(i, j)] = 0;
    }
  shear.grid.dy = 1;
  shear.fields["vy"].stderr_value.assign(n, 0.002);
  EXPECT_NEAR(shear_rate_stderr(shear)[f.grid.index(3, 4)], 0.002, 1e-15);
  // No stderr field: an error, not a silent zero.
  FieldSet bare = f;
  bare.fields["vy"].stderr_value.clear();
  EXPECT_THROW((void)shear_rate_stderr(bare), std::invalid_argument);
}

// ---- the flowing selection ------------------------------------------------------------------

// The left half of the silo is at rest (its velocity is pure noise of the stated stderr), the
// right half sheared far above it. The resolved half passes whole; of the unresolved half at most
// the Rayleigh fraction exp(-k^2 / 2) (1.1 % at k = 3, here tested at 3 % for the ~700 cells:
// 1.1 % + 3.5 binomial sigma) passes; at k = 0 every cell does.
TEST(CellSelection, ShearRateSelectionRejectsUnresolvedCells) {
  FieldSet f = cell_fields();
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, kVelocityNoise);
  const FieldGrid& g = f.grid;
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx / 2; ++i) {
      f.fields["vx"].value[g.index(i, j)] = noise(rng);
      f.fields["vy"].value[g.index(i, j)] = noise(rng);
    }
  FlowingCellOptions o;
  const CellFields c = derive_cell_fields(f, "half at rest", o);
  std::size_t rest = 0, rest_flowing = 0, moving = 0, moving_flowing = 0;
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      if (!c.candidate[k]) continue;
      if (i + 1 < g.nx / 2) {  // the stencil entirely at rest
        ++rest;
        rest_flowing += c.flowing[k];
      } else if (i > g.nx / 2) {
        ++moving;
        moving_flowing += c.flowing[k];
      }
    }
  EXPECT_GT(rest, 500u);
  EXPECT_LE(static_cast<double>(rest_flowing), 0.03 * static_cast<double>(rest));
  EXPECT_EQ(moving_flowing, moving);
  o.min_shear_significance = 0;
  EXPECT_EQ(derive_cell_fields(f, "half at rest", o).flowing_cells, c.candidates);
}

// ---- mu(I) and Phi(I) -------------------------------------------------------------------------

// Every cell of the synthetic fields is resolved and follows the laws with known noise: the
// cell calibration recovers mu(I) and Phi(I) within 3 standard errors, with chi2/dof near 1 (the
// errors at face value: 0.15 is 4 sigma of chi2/dof for ~1000 dof).
TEST(CellCalibration, RecoversMuOfIAndPhiOfIWithinErrors) {
  const FieldSet f = cell_fields();
  const CellCalibration r = calibrate_cells({{&f, "synthetic"}}, "mu_of_I_phi_of_I");
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.flowing, r.candidates);
  EXPECT_GT(r.flowing, 1000u);
  EXPECT_NEAR(r.at("rheology.mu_s").value, kMuS, 3 * r.at("rheology.mu_s").error);
  EXPECT_NEAR(r.at("rheology.mu_2").value, kMu2, 3 * r.at("rheology.mu_2").error);
  EXPECT_NEAR(r.at("rheology.I0").value, kI0, 3 * r.at("rheology.I0").error);
  EXPECT_NEAR(r.at("rheology.phi_max").value, kPhiMax, 3 * r.at("rheology.phi_max").error);
  EXPECT_NEAR(r.at("rheology.phi_min").value, kPhiMin, 3 * r.at("rheology.phi_min").error);
  EXPECT_NEAR(r.at("rheology.I_phi").value, kIPhi, 3 * r.at("rheology.I_phi").error);
  EXPECT_LT(r.at("rheology.I_phi").error, 0.2 * kIPhi);  // the law's curvature is resolved
  ASSERT_TRUE(r.dilatancy.has_value());
  EXPECT_TRUE(r.dilatancy->status.weighted);
  EXPECT_NEAR(r.dilatancy->status.chi2 / static_cast<double>(r.dilatancy->status.dof), 1.0, 0.15);
  const double slope = -(kPhiMax - kPhiMin) / kIPhi;
  EXPECT_NEAR(r.dilatancy->slope_at_0.value, slope, 3 * r.dilatancy->slope_at_0.error);
  EXPECT_LT(r.dilatancy->slope_at_0.error, 0.1 * std::abs(slope));
  EXPECT_NEAR(r.mu.status.chi2 / static_cast<double>(r.mu.status.dof), 1.0, 0.15);
  EXPECT_THROW((void)r.at("rheology.nonlocal_A"), std::out_of_range);
  // The plain mu(I) model shares the same mu(I) fit and has no Phi(I).
  const CellCalibration m = calibrate_cells({{&f, "synthetic"}}, "mu_of_I");
  EXPECT_EQ(m.parameters.size(), 3u);
  EXPECT_DOUBLE_EQ(m.at("rheology.mu_s").value, r.at("rheology.mu_s").value);
}

// ---- the nonlocal amplitude -------------------------------------------------------------------

constexpr double kA = 0.8, kNonlocalMuS = 0.3, kB = 0.9, kXiMax = 6.0;

// A 30 x 30 grid of unit cells with mu from 0.22 to 0.42 around mu_s = 0.3 (quasi-static and
// flowing cells, and ~10 % with |mu - mu_s| < (A / xi_max)^2, capped) and P = 1 + 0.5 (30 - y);
// g solves g - xi^2 lap g = g_loc on every cell with the 5-point Laplacian and zero-gradient
// edges, so the interior cells satisfy the fitted equation to the solver's tolerance. Solved by
// conjugate gradients on the symmetric form g / xi^2 + sum_neighbours (g_C - g_nb) = g_loc / xi^2
// to a residual of 1e-15 of the right-hand side.
FluidityCells nonlocal_cells() {
  FluidityCells f;
  f.grid = FieldGrid{30, 30, 0, 0, 1, 1};
  const FieldGrid& g = f.grid;
  const std::size_t n = g.size();
  f.mu.resize(n);
  f.P.resize(n);
  std::vector<double> inv_s(n), rhs(n);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      f.mu[k] = 0.22 + 0.2 * g.x_centre(i) / 30 + 0.03 * std::sin(g.y_centre(j) / 4);
      f.P[k] = 1 + 0.5 * (30 - g.y_centre(j));
      const double xi = nonlocal_cooperativity_length(f.mu[k], kNonlocalMuS, kA, kXiMax);
      inv_s[k] = 1 / (xi * xi);
      rhs[k] = inv_s[k] * nonlocal_local_fluidity(f.mu[k], f.P[k], kNonlocalMuS, kB);
    }
  const auto apply = [&](const std::vector<double>& v) {
    std::vector<double> out(n);
    for (std::size_t j = 0; j < g.ny; ++j)
      for (std::size_t i = 0; i < g.nx; ++i) {
        const std::size_t k = g.index(i, j);
        double a = inv_s[k] * v[k];
        if (i > 0) a += v[k] - v[k - 1];
        if (i + 1 < g.nx) a += v[k] - v[k + 1];
        if (j > 0) a += v[k] - v[k - g.nx];
        if (j + 1 < g.ny) a += v[k] - v[k + g.nx];
        out[k] = a;
      }
    return out;
  };
  const auto dot = [](const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0;
    for (std::size_t k = 0; k < a.size(); ++k) d += a[k] * b[k];
    return d;
  };
  std::vector<double> x(n, 0.0), r = rhs, p = rhs;
  const double stop = 1e-30 * dot(rhs, rhs);
  for (double rr = dot(r, r); rr > stop;) {
    const std::vector<double> q = apply(p);
    const double alpha = rr / dot(p, q);
    for (std::size_t k = 0; k < n; ++k) {
      x[k] += alpha * p[k];
      r[k] -= alpha * q[k];
    }
    const double next = dot(r, r);
    for (std::size_t k = 0; k < n; ++k) p[k] = r[k] + next / rr * p[k];
    rr = next;
  }
  f.gammadot.resize(n);
  for (std::size_t k = 0; k < n; ++k) f.gammadot[k] = x[k] * f.mu[k];
  f.gammadot_se.assign(n, 0.0);
  f.mu_se.assign(n, 0.0);
  f.P_se.assign(n, 0.0);
  f.centre.assign(n, 1);
  f.neighbour.assign(n, 1);
  return f;
}

// Relative noise on gammadot (hence on g), of a size where lap g is noisy (the bias the linear
// estimator would have: nonlocal_fit.hpp) but A still resolved.
constexpr double kRelativeNoise = 0.01;

// Also mu and p with these absolute and relative errors (they enter g, g_loc and xi).
FluidityCells noisy(FluidityCells f, unsigned seed, double mu_noise = 0, double p_noise = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> z(0, 1);
  for (std::size_t k = 0; k < f.gammadot.size(); ++k) {
    f.gammadot_se[k] = kRelativeNoise * f.gammadot[k] + 1e-6;
    f.gammadot[k] += f.gammadot_se[k] * z(rng);
    f.mu_se[k] = mu_noise;
    f.mu[k] += mu_noise * z(rng);
    f.P_se[k] = p_noise * f.P[k];
    f.P[k] += f.P_se[k] * z(rng);
  }
  return f;
}

// Noise-free: A back to 1e-9 (the solve leaves 1e-15 relative residuals, the golden section stops
// at 1e-13 in ln A^2), with capped cells present and left out of the fit.
TEST(NonlocalFit, RecoversAFromAnExactFluidityField) {
  FluidityCells f = nonlocal_cells();
  f.gammadot_se.assign(f.gammadot.size(), 1e-5);  // weights, no noise
  const NonlocalFit r = fit_nonlocal_amplitude({f}, kNonlocalMuS, kB, kXiMax);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(r.A.value, kA, 1e-9 * kA);
  EXPECT_EQ(r.centres, 900u);
  EXPECT_EQ(r.cells_used + r.cells_capped, 28u * 28u);  // interior cells only
  EXPECT_GT(r.cells_capped, 20u);
  EXPECT_GT(r.cells_used, 500u);
  EXPECT_LT(r.chi2, 1e-12);
  // A wrong mu_s does not give A back (here no fit at all: chi2 is least at an end): the test can tell.
  const NonlocalFit wrong = fit_nonlocal_amplitude({f}, kNonlocalMuS + 0.02, kB, kXiMax);
  EXPECT_FALSE(wrong.converged && std::abs(wrong.A.value - kA) < 0.01) << wrong.A.value;
}

// A fluidity that is noise about a constant has no resolved Laplacian: the fit says so instead of
// returning the A that fits the noise best.
TEST(NonlocalFit, RefusesAnUnresolvedLaplacian) {
  FluidityCells f = nonlocal_cells();
  std::mt19937 rng(4);
  std::normal_distribution<double> z(0, 1);
  for (std::size_t k = 0; k < f.gammadot.size(); ++k) {
    f.gammadot_se[k] = 0.05 * f.mu[k];
    f.gammadot[k] = f.mu[k] * (1 + 0.05 * z(rng));  // g = 1 +- 0.05
  }
  const NonlocalFit r = fit_nonlocal_amplitude({f}, kNonlocalMuS, kB, kXiMax, 0);
  EXPECT_FALSE(r.converged);
  EXPECT_LT(r.laplacian_resolved, 784u / 10);
}

// With noise: within 3 standard errors for one draw; over 200 draws the pulls (A - A_true) /
// stderr have mean 0 within 0.21 (3 / sqrt(200)) and standard deviation 1 within 0.15 (3 sigma of
// a sample sd of 200 pulls, 3 / sqrt(400)): the errors are honest and the estimator unbiased at
// this noise. Each error from 40 redraws is itself uncertain by 1 / sqrt(2 * 40) = 11 %, which
// widens the pulls' sd by 0.6 % only. (A first-order error formula at the measured x gave sd 0.26:
// nonlocal_fit.hpp.)
TEST(NonlocalFit, RecoversAWithHonestErrorsFromANoisyField) {
  const FluidityCells exact = nonlocal_cells();
  const NonlocalFit one = fit_nonlocal_amplitude({noisy(exact, 1)}, kNonlocalMuS, kB, kXiMax);
  ASSERT_TRUE(one.converged) << one.message;
  EXPECT_TRUE(one.weighted);
  EXPECT_NEAR(one.A.value, kA, 3 * one.A.error);
  EXPECT_LT(one.A.error, 0.1 * kA);
  constexpr int kDraws = 200;
  constexpr std::size_t kRedraws = 40;
  double sum = 0, sum2 = 0;
  for (int d = 0; d < kDraws; ++d) {
    const NonlocalFit r =
        fit_nonlocal_amplitude({noisy(exact, 100 + static_cast<unsigned>(d))}, kNonlocalMuS, kB, kXiMax, kRedraws);
    ASSERT_TRUE(r.converged) << r.message;
    const double pull = (r.A.value - kA) / r.A.error;
    sum += pull;
    sum2 += pull * pull;
  }
  const double mean = sum / kDraws, sd = std::sqrt(sum2 / kDraws - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.21);
  EXPECT_NEAR(sd, 1.0, 0.15);
}

// Errors of p (1 %) as well: they move g_loc, which only the bootstrap carries (nonlocal_fit.hpp).
// 100 draws with 40 redraws each: the pulls' mean within 0.3 and sd within 0.21 of 1 (3 sigma for
// 100 pulls). Errors of mu are not in this test because the fit is biased by them (the known
// limit, nonlocal_fit.hpp): with mu errors of 0.001 (0.003) on this field the pulls' mean is +0.8
// (+3.4); at the DEM's per-cell errors (g 20 %, mu 0.05) 93 of 100 fits fail and the others give
// A = 2.6-2.8 for the true 0.8.
TEST(NonlocalFit, HonestErrorsWithNoisyPressure) {
  const FluidityCells exact = nonlocal_cells();
  constexpr int kDraws = 100;
  double sum = 0, sum2 = 0;
  for (int d = 0; d < kDraws; ++d) {
    const NonlocalFit r =
        fit_nonlocal_amplitude({noisy(exact, 900 + static_cast<unsigned>(d), 0.0, 0.01)}, kNonlocalMuS, kB, kXiMax, 40);
    ASSERT_TRUE(r.converged) << r.message;
    const double pull = (r.A.value - kA) / r.A.error;
    sum += pull;
    sum2 += pull * pull;
  }
  const double mean = sum / kDraws, sd = std::sqrt(sum2 / kDraws - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.3);
  EXPECT_NEAR(sd, 1.0, 0.21);
}

// From a mu(I) fit: the error of A grows by the part mu_s's error contributes (b fixed here, so
// only mu_s enters), and b derived from (mu_2 - mu_s) / I0 carries its propagated error.
TEST(NonlocalFit, PropagatesTheMuOfIErrors) {
  const FluidityCells f = noisy(nonlocal_cells(), 1);
  MuOfIFit mu;
  mu.mu_s = {kNonlocalMuS, 0.002};
  mu.mu_2 = {kNonlocalMuS + kB * 0.4, 0.01};
  mu.I0 = {0.4, 0.02};
  mu.status.covariance = {0.002 * 0.002, 0, 0, 0, 0.01 * 0.01, 0, 0, 0, 0.02 * 0.02};
  const NonlocalFit fixed_b = fit_nonlocal_amplitude({f}, mu, kB, kXiMax);
  ASSERT_TRUE(fixed_b.converged) << fixed_b.message;
  EXPECT_GT(fixed_b.A_mu_error, 0);
  EXPECT_NEAR(fixed_b.A.error, std::hypot(fixed_b.A_stat_error, fixed_b.A_mu_error), 1e-15);
  EXPECT_DOUBLE_EQ(fixed_b.A.value, fit_nonlocal_amplitude({f}, kNonlocalMuS, kB, kXiMax).A.value);
  const NonlocalFit derived_b = fit_nonlocal_amplitude({f}, mu, 0, kXiMax);
  ASSERT_TRUE(derived_b.converged) << derived_b.message;
  EXPECT_NEAR(derived_b.b_derived.value, kB, 1e-12);
  // db = sqrt((mu_s err / I0)^2 + (mu_2 err / I0)^2 + ((mu_2 - mu_s) I0 err / I0^2)^2)
  EXPECT_NEAR(derived_b.b_derived.error, std::sqrt(std::pow(0.002 / 0.4, 2) + std::pow(0.01 / 0.4, 2) +
                                                   std::pow(kB * 0.02 / 0.4, 2)), 1e-12);
  EXPECT_GT(derived_b.A_mu_error, fixed_b.A_mu_error);
}

// ---- the definitions are the continuum's -----------------------------------------------------

TEST(CellCalibration, PointwiseLawsAreTheContinuumModels) {
  Case c;
  c.rheology.model = "mu_of_I_phi_of_I";
  c.rheology.phi_max = kPhiMax;
  c.rheology.phi_min = kPhiMin;
  c.rheology.I_phi = kIPhi;
  const auto phi_model = continuum::make_rheology_model(c, 0.84);
  c.rheology.model = "nonlocal";
  c.rheology.mu_s = kNonlocalMuS;
  c.rheology.nonlocal_A = kA;
  c.rheology.nonlocal_b = kB;
  c.rheology.nonlocal_xi_max = kXiMax;
  const auto nl_model = continuum::make_rheology_model(c, 0.84);
  const continuum::FluidityLaw* law = nl_model->fluidity_law();
  ASSERT_NE(law, nullptr);
  for (double I : {0.0, 1e-3, 0.1, 0.5, 2.0})
    EXPECT_NEAR(dilatancy_phi(I, kPhiMax, kPhiMin, kIPhi), phi_model->packing_fraction(I), 1e-15) << I;
  for (double mu : {0.1, 0.29, 0.3, 0.3001, 0.31, 0.5, 0.9})
    for (double p : {0.5, 1.0, 30.0}) {
      EXPECT_NEAR(nonlocal_local_fluidity(mu, p, kNonlocalMuS, kB), law->local_fluidity(mu, p), 1e-14) << mu;
      EXPECT_NEAR(nonlocal_cooperativity_length(mu, kNonlocalMuS, kA, kXiMax), law->cooperativity_length(mu), 1e-14)
          << mu;
    }
}

// ---- files and errors -------------------------------------------------------------------------

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CellCalibration, WritesTheModelsDirectory) {
  const fs::path dir = fs::temp_directory_path() / "siloflow_cell_calibration_test";
  fs::remove_all(dir);
  write_fields_h5(dir / "dem" / "fields.h5", cell_fields(), {{"source", "synthetic"}});
  const CellCalibration r = calibrate_cells_result_dirs({dir}, dir, "mu_of_I_phi_of_I");
  const fs::path out = dir / "calibration" / "mu_of_I_phi_of_I" / "cells";
  EXPECT_EQ(cell_calibration_dir(dir, "mu_of_I_phi_of_I"), out);
  const Case c = parse_case(slurp(out / "rheology.toml"), "rheology.toml");  // a valid [rheology] block
  EXPECT_EQ(c.rheology.model, "mu_of_I_phi_of_I");
  EXPECT_NEAR(c.rheology.I_phi, r.at("rheology.I_phi").value, 1e-12 * r.at("rheology.I_phi").value);
  EXPECT_NEAR(c.rheology.mu_s, r.at("rheology.mu_s").value, 1e-12);
  const auto j = nlohmann::json::parse(slurp(out / "calibration.json"));
  for (const char* k : {"rheology.mu_s", "rheology.mu_2", "rheology.I0", "rheology.phi_max", "rheology.phi_min",
                        "rheology.I_phi"}) {
    EXPECT_TRUE(j["parameters"][k]["value"].is_number()) << k;
    EXPECT_TRUE(j["parameters"][k]["stderr"].is_number()) << k;
  }
  EXPECT_EQ(j["cells"]["flowing"].get<std::size_t>(), r.flowing);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_EQ(j["selection"]["min_shear_significance"].get<double>(), 3.0);
  for (const auto& w : j["warnings"]) EXPECT_EQ(w.get<std::string>().find(kUnexplainedNull), std::string::npos) << w;
  std::istringstream csv(slurp(out / "cells.csv"));
  std::string line;
  std::size_t lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 1 + r.flowing);
}

TEST(CellCalibration, MissingFieldsAndUnknownModelsAreInputErrors) {
  const FieldSet no_stderr = synthetic_fields();  // velocities without their stderr
  try {
    (void)calibrate_cells({{&no_stderr, "f.h5"}}, "mu_of_I");
    ADD_FAILURE() << "no error for a missing vx_stderr";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.file(), "f.h5");
    EXPECT_EQ(e.key(), "fields/vx_stderr");
  }
  FieldSet no_shear = cell_fields();
  no_shear.fields.erase("sigma_xy");
  try {
    (void)calibrate_cells({{&no_shear, "f.h5"}}, "nonlocal");
    ADD_FAILURE() << "no error for a missing sigma_xy";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.key(), "fields/sigma_xy");
  }
  const FieldSet f = cell_fields();
  EXPECT_THROW((void)calibrate_cells({{&f, "f.h5"}}, "bingham"), std::invalid_argument);
  FieldSet dilute = cell_fields();
  for (double& v : dilute.fields["phi"].value) v = 0.1;
  EXPECT_THROW((void)calibrate_cells({{&dilute, "f.h5"}}, "mu_of_I"), std::runtime_error);
  EXPECT_THROW((void)calibrate_cells_result_dirs({fs::temp_directory_path() / "siloflow_no_such_dir"},
                                                 fs::temp_directory_path(), "mu_of_I"),
               CaseError);
}

// The command line: exit 2 naming the option for an unknown model or target, exit 0 and the
// model's directory for a good one.
TEST(CellCalibration, CommandLine) {
  const fs::path dir = fs::temp_directory_path() / "siloflow_cell_calibration_cli_test";
  fs::remove_all(dir);
  write_fields_h5(dir / "dem" / "fields.h5", cell_fields(), {{"source", "synthetic"}});
  const std::string exe = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow calibrate '" + dir.string() + "'";
  const auto run = [](const std::string& cmd) {
    const int status = std::system((cmd + " > /dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run(exe + " --model bingham"), 2);
  EXPECT_EQ(run(exe + " --model mu_of_I --target discharge"), 2);
  EXPECT_EQ(run(exe + " --target cells"), 2);
  EXPECT_EQ(run(exe + " --min-shear-significance 2"), 2);
  EXPECT_EQ(run(exe + " --model mu_of_I --min-shear-significance 0"), 2);
  EXPECT_FALSE(fs::exists(dir / "calibration"));
  EXPECT_EQ(run(exe + " --model mu_of_I --target cells"), 0);
  EXPECT_TRUE(fs::exists(dir / "calibration" / "mu_of_I" / "cells" / "calibration.json"));
  EXPECT_EQ(run(exe), 0);  // the mu(I) calibration of before
  EXPECT_TRUE(fs::exists(dir / "calibration" / "calibration.json"));
}

}  // namespace
}  // namespace silo
