// The discharge calibration's algebra, cache and refusals (compare/calibration/
// discharge_calibration.hpp) with an analytic stand-in for the continuum: the "solve" of a point
// returns m_f = A (D - k)^(3/2) with A = 2 mu_2 / mu_s and k = 1 + mu_s, so that both parameters
// are determined by m_f over three orifices. The continuum itself is exercised by
// test_discharge_calibration_run.cpp.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <tuple>

#include "compare/calibration/calibration_consistency.hpp"
#include "compare/calibration/discharge_calibration.hpp"
#include "compare/case/case_file.hpp"
#include "compare/fits/fits.hpp"

namespace fs = std::filesystem;
using namespace silo;

namespace {

double model_rate(double D, double mu_s, double mu_2) { return 2 * mu_2 / mu_s * std::pow(D - 1 - mu_s, 1.5); }

constexpr double kTrueMuS = 0.3, kTrueMu2 = 0.7, kRelativeError = 0.01;

std::vector<DischargePoint> points(std::vector<double> orifices) {
  std::vector<DischargePoint> out;
  for (double D : orifices) {
    DischargePoint p;
    char name[16];  // (not "D" + std::to_string: g++ 12's -Wrestrict false positive)
    std::snprintf(name, sizeof name, "D%d", static_cast<int>(D));
    p.name = name;
    p.dir = p.name;
    p.c = parse_case("[silo]\nwidth = 40.0\nfill_height = 20.0\norifice = " + std::to_string(D) +
                         "\n[rheology]\nmu_s = 0.3\nmu_2 = 0.7\n",
                     p.name);
    const double m = model_rate(D, kTrueMuS, kTrueMu2);
    p.dem = {{"mass_flow_rate", m}, {"mass_flow_rate_stderr", kRelativeError * m}};
    out.push_back(p);
  }
  return out;
}

struct Counter {
  int calls = 0;      // requests solved
  int fail_after = -1;  // throw (an interruption) once this many are solved
};

BatchSolver analytic(Counter& n) {
  return [&n](const std::vector<SolveRequest>& reqs, const SolvedHook& solved) {
    std::vector<PointSolution> out;
    for (const auto& q : reqs) {
      if (n.fail_after >= 0 && n.calls >= n.fail_after) throw std::runtime_error("interrupted");
      ++n.calls;
      PointSolution s;
      s.converged = true;
      for (const auto& k : point_solution_keys()) s.value[k] = s.grid_error[k] = std::nan("");
      s.value["mass_flow_rate"] = model_rate(q.c.silo.orifice, q.c.rheology.mu_s, q.c.rheology.mu_2);
      if (solved) solved(out.size(), s);
      out.push_back(s);
    }
    return out;
  };
}

DischargeCalibrationOptions options(double start_mu_s, double start_mu_2) {
  DischargeCalibrationOptions o;
  if (std::getenv("SILOFLOW_TEST_VERBOSE")) o.progress = [](const std::string& l) { std::cerr << l << "\n"; };
  o.model = "mu_of_I";
  o.free = {{"rheology.mu_s", 0.05, 0.6, start_mu_s}, {"rheology.mu_2", 0.61, 2.0, start_mu_2}};
  return o;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("siloflow_discharge_" + name);
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(DischargeCalibration, RecoversKnownParametersWithinTheirStandardErrors) {
  Counter n;
  const auto r = calibrate_discharge(points({6, 9, 14}), options(0.2, 0.9), analytic(n));
  ASSERT_EQ(r.status, "ok") << r.message;
  ASSERT_EQ(r.value.size(), 2u);
  // Noise-free data: the fit lands on the truth to the convergence test's precision (it stops
  // when a step moves each parameter by less than 0.1 standard errors), inside 0.1 sigma.
  EXPECT_LT(std::abs(r.value[0] - kTrueMuS), 0.1 * r.error[0]) << r.value[0] << " +- " << r.error[0];
  EXPECT_LT(std::abs(r.value[1] - kTrueMu2), 0.1 * r.error[1]) << r.value[1] << " +- " << r.error[1];
  EXPECT_LT(r.final_grid.chi2, 1.0);  // the minimum is 0: within one sigma of it
  EXPECT_EQ(r.dof, 1u);
  // The start is solved once per point (GSL's first evaluation there comes from the cache).
  int start_solves = 0;
  for (const auto& s : r.solves)
    if (!s.cached && s.parameters == std::vector<double>{0.2, 0.9}) ++start_solves;
  EXPECT_EQ(start_solves, 3);
  // The errors against (J^T J)^-1 with J from the model's exact derivatives at the truth: the
  // forward differences (step 1 % of the parameter) are accurate to O(step) = a few per cent.
  Eigen::Matrix<double, 3, 2> J;
  const double Ds[3] = {6, 9, 14};
  for (int i = 0; i < 3; ++i) {
    const double m = model_rate(Ds[i], kTrueMuS, kTrueMu2), s = kRelativeError * m, x = Ds[i] - 1 - kTrueMuS;
    J(i, 0) = (-m / kTrueMuS - 1.5 * 2 * kTrueMu2 / kTrueMuS * std::sqrt(x)) / s;  // d m / d mu_s
    J(i, 1) = m / kTrueMu2 / s;                                                     // d m / d mu_2
  }
  const Eigen::Matrix2d C = (J.transpose() * J).inverse();
  EXPECT_NEAR(r.error[0], std::sqrt(C(0, 0)), 0.05 * std::sqrt(C(0, 0)));
  EXPECT_NEAR(r.error[1], std::sqrt(C(1, 1)), 0.05 * std::sqrt(C(1, 1)));
  EXPECT_NEAR(r.correlation[0][1], C(0, 1) / std::sqrt(C(0, 0) * C(1, 1)), 0.01);
  EXPECT_NEAR(r.correlation[0][1], r.correlation[1][0], 1e-12);
  EXPECT_NEAR(r.correlation[0][0], 1.0, 1e-12);
}

TEST(DischargeCalibration, BroydenUpdatesReachTheFiniteDifferenceSolutionWithFewerSolves) {
  Counter nb, nf;
  auto ob = options(0.2, 0.9), of = ob;
  of.jacobian = "fd";
  const auto rb = calibrate_discharge(points({6, 9, 14}), ob, analytic(nb));
  const auto rf = calibrate_discharge(points({6, 9, 14}), of, analytic(nf));
  ASSERT_EQ(rb.status, "ok") << rb.message;
  ASSERT_EQ(rf.status, "ok") << rf.message;
  // Both stop within the convergence test's 0.1 standard errors of the truth (noise-free data).
  for (std::size_t j = 0; j < 2; ++j) {
    const double truth = j == 0 ? kTrueMuS : kTrueMu2;
    EXPECT_LT(std::abs(rb.value[j] - truth), 0.1 * rb.error[j]) << j;
    EXPECT_LT(std::abs(rf.value[j] - truth), 0.1 * rf.error[j]) << j;
    // The errors come from a finite-difference Jacobian at each solution: equal to O(step) = 1 %.
    EXPECT_NEAR(rb.error[j], rf.error[j], 0.02 * rf.error[j]) << j;
  }
  EXPECT_GE(rb.jacobians_broyden, 1);
  EXPECT_EQ(rf.jacobians_broyden, 0);
  // One finite-difference Jacobian at the start and one at the solution (plus any restart's).
  EXPECT_EQ(rb.jacobians_fd, 2 + rb.broyden_restarts);
  EXPECT_LT(rb.solves_made, rf.solves_made) << "Broyden " << rb.solves_made << ", finite differences " << rf.solves_made;
}

TEST(DischargeCalibration, ResidualsAreWeightedByBothSidesErrors) {
  auto pts = points({6, 9, 14});
  Counter n;
  auto solve = [&n](const std::vector<SolveRequest>& reqs, const SolvedHook&) {
    auto out = analytic(n)(reqs, {});
    for (auto& s : out) s.grid_error["mass_flow_rate"] = 0.5;  // the continuum's error, absolute
    return out;
  };
  auto o = options(0.3, 0.7);
  o.free.pop_back();  // mu_s only: already at the truth, so mu_2 = 0.7 is exact too
  const auto r = calibrate_discharge(pts, o, solve);
  ASSERT_EQ(r.status, "ok") << r.message;
  ASSERT_EQ(r.final_grid.residuals.size(), 3u);
  const auto& e = r.final_grid.residuals[1];
  EXPECT_EQ(e.continuum_error_source, "2h estimate");
  EXPECT_DOUBLE_EQ(e.continuum_error, 0.5);
  EXPECT_DOUBLE_EQ(e.dem_error, kRelativeError * e.dem);
  EXPECT_NEAR(e.residual, (e.continuum - e.dem) / std::hypot(e.dem_error, 0.5), 1e-12);
}

TEST(DischargeCalibration, PointsWithoutAGridErrorBorrowTheNearestRelativeError) {
  Counter n;
  auto solve = [&n](const std::vector<SolveRequest>& reqs, const SolvedHook&) {
    auto out = analytic(n)(reqs, {});
    for (std::size_t k = 0; k < reqs.size(); ++k)  // only D = 14 has a 2h estimate: 2 % of its m_f
      if (reqs[k].c.silo.orifice == 14) out[k].grid_error["mass_flow_rate"] = 0.02 * out[k].value["mass_flow_rate"];
    return out;
  };
  auto o = options(0.3, 0.7);
  o.free.pop_back();
  const auto r = calibrate_discharge(points({9, 14}), o, solve);
  ASSERT_EQ(r.status, "ok") << r.message;
  const auto& e9 = r.final_grid.residuals[0];
  EXPECT_EQ(e9.continuum_error_source, "borrowed from D14 (relative)");
  EXPECT_NEAR(e9.continuum_error, 0.02 * model_rate(9, kTrueMuS, kTrueMu2), 1e-9);
}

TEST(DischargeCalibration, MoreFreeParametersThanResidualsIsRefusedWithTheReason) {
  Counter n;
  const auto r = calibrate_discharge(points({14}), options(0.2, 0.9), analytic(n));
  EXPECT_EQ(r.status, "too_few_residuals");
  EXPECT_NE(r.message.find("cannot fit 2 free parameter(s) to 1 residual(s)"), std::string::npos) << r.message;
  EXPECT_TRUE(r.value.empty());
}

TEST(DischargeCalibration, AParameterDrivenToItsBoundIsReported) {
  Counter n;
  auto o = options(0.3, 0.9);
  o.free.erase(o.free.begin());  // mu_2 only, bounded below the truth's need
  o.free[0].lower = 1.0;          // every mu_2 >= 1 gives a too high m_f: the fit runs into the bound
  o.free[0].start = 1.2;
  const auto r = calibrate_discharge(points({6, 9, 14}), o, analytic(n));
  EXPECT_EQ(r.status, "at_bound") << r.message;
  EXPECT_NE(r.message.find("rheology.mu_2"), std::string::npos);
  EXPECT_NEAR(r.value[0], 1.0, 1e-3 * 1.0);
}

TEST(DischargeCalibration, ASearchGridThatCannotPlaceTheOrificeLeavesThePointOnItsOwnGrid) {
  // D = 9: the orifice edges at +-4.5 lie inside cells of h = 1; D = 10 is placed.
  const auto pts = points({9, 10});
  EXPECT_FALSE(search_grid_fits(pts[0].c, 1.0));
  EXPECT_TRUE(search_grid_fits(pts[1].c, 1.0));
  EXPECT_TRUE(search_grid_fits(pts[0].c, 0.5));
  EXPECT_FALSE(search_grid_fits(pts[1].c, 3.0));  // 40 / 3 is no whole number of cells
  const std::vector<FreeParameter> free = {{"rheology.mu_2", 0.61, 2.0, 0.7}};
  EXPECT_DOUBLE_EQ(calibration_case(pts[0], "mu_of_I", free, {0.7}, 1.0).continuum.cell_size, pts[0].c.continuum.cell_size);
  EXPECT_DOUBLE_EQ(calibration_case(pts[1], "mu_of_I", free, {0.7}, 1.0).continuum.cell_size, 1.0);
}

TEST(DischargeCalibration, KIsFittedPerSourceAndOrificeInAJointCalibration) {
  // Two "sweeps" at D = 14 whose DEM stresses follow Janssen's law with K = 0.3 (source a) and
  // 0.6 (source b); the stand-in continuum's follow it with K = mu_2. One K_base and one K_t per
  // source: four residuals, each with its own source's DEM K; pooled into one series they would
  // be two.
  constexpr double W = 40, mu_w = 0.4, gamma = 0.84, y_t = 10;
  std::vector<DischargePoint> pts;
  for (const auto& [source, K, heights] : {std::tuple{"a", 0.3, std::vector<double>{50, 100, 150}},
                                          std::tuple{"b", 0.6, std::vector<double>{100, 200, 300}}})
    for (double H : heights) {
      DischargePoint p;
      p.source = source;
      p.name = std::string(source) + "/H" + std::to_string(static_cast<int>(H));
      p.dir = p.name;
      p.c = parse_case("[silo]\nwidth = 40.0\norifice = 14.0\nfill_height = " + std::to_string(H) + "\n", p.name);
      const double base = janssen_stress(H, K, gamma, W, mu_w), at_t = janssen_stress(H - y_t, K, gamma, W, mu_w);
      p.dem = {{"sigma_yy_base_mean", base},         {"sigma_yy_base_mean_stderr", 0.01 * base},
               {"sigma_yy_at_y_t_axis", at_t},       {"sigma_yy_at_y_t_axis_stderr", 0.01 * at_t},
               {"y_t_axis", y_t},                    {"phi_bulk", gamma}};
      pts.push_back(p);
    }
  const BatchSolver janssen = [&](const std::vector<SolveRequest>& reqs, const SolvedHook& solved) {
    std::vector<PointSolution> out;
    for (const auto& q : reqs) {
      PointSolution s;
      s.converged = true;
      for (const auto& k : point_solution_keys()) s.value[k] = s.grid_error[k] = std::nan("");
      const double H = q.c.silo.fill_height, K = q.c.rheology.mu_2;
      s.value["sigma_yy_base_mean"] = janssen_stress(H, K, gamma, W, mu_w);
      s.value["sigma_yy_at_y_t_axis"] = janssen_stress(H - y_t, K, gamma, W, mu_w);
      s.value["y_t_axis"] = y_t;
      s.value["bulk_density"] = gamma;
      s.value["mass_flow_rate"] = 1.0;
      if (solved) solved(out.size(), s);
      out.push_back(s);
    }
    return out;
  };
  DischargeCalibrationOptions o;
  o.model = "mu_of_I";
  o.targets = {"K"};
  o.free = {{"rheology.mu_2", 0.1, 2.0, 0.45}};
  const auto r = calibrate_discharge(pts, o, janssen);
  ASSERT_EQ(r.n_residuals, 4u) << r.message;
  std::map<std::string, double> dem_K;
  for (const auto& e : r.final_grid.residuals) dem_K[e.target + " " + e.point] = e.dem;
  ASSERT_EQ(dem_K.size(), 4u);
  // The DEM's K of each source from its own three heights (1 % errors, exact data: to round-off
  // of the fit's convergence, 1e-6 relative).
  EXPECT_NEAR(dem_K.at("K_base a D = 14"), 0.3, 1e-6);
  EXPECT_NEAR(dem_K.at("K_t a D = 14"), 0.3, 1e-6);
  EXPECT_NEAR(dem_K.at("K_base b D = 14"), 0.6, 1e-6);
  EXPECT_NEAR(dem_K.at("K_t b D = 14"), 0.6, 1e-6);
}

TEST(DischargeCalibration, ARerunSolvesNothingAndAnInterruptedOneResumes) {
  const fs::path cache = fresh_dir("cache");
  auto o = options(0.2, 0.9);
  o.cache_dir = cache;
  Counter first;
  const auto r1 = calibrate_discharge(points({6, 9, 14}), o, analytic(first));
  ASSERT_EQ(r1.status, "ok");
  EXPECT_GT(first.calls, 0);
  EXPECT_EQ(static_cast<std::size_t>(first.calls), r1.solves_made);

  Counter again;
  const auto r2 = calibrate_discharge(points({6, 9, 14}), o, analytic(again));
  EXPECT_EQ(again.calls, 0) << "every solve of the same inputs is in the cache";
  EXPECT_EQ(r2.solves_made, 0u);
  EXPECT_DOUBLE_EQ(r2.value[0], r1.value[0]);
  EXPECT_DOUBLE_EQ(r2.value[1], r1.value[1]);

  // A cache written with the older key (the hash of the whole case text) serves as well: every file
  // renamed to that key, rebuilt from the case each file names, and the rerun still solves nothing.
  const auto pts = points({6, 9, 14});
  const fs::path legacy = fresh_dir("legacy");
  fs::create_directories(legacy);
  std::size_t renamed = 0;
  for (const auto& e : fs::directory_iterator(cache)) {
    std::ifstream in(e.path());
    nlohmann::json j = nlohmann::json::parse(in);
    const DischargePoint* pt = nullptr;
    for (const auto& q : pts)
      if (q.name == j["point"].get<std::string>()) pt = &q;
    ASSERT_NE(pt, nullptr);
    std::vector<double> p;
    for (const auto& f : o.free) p.push_back(j["parameters"][f.key].get<double>());
    Case c = calibration_case(*pt, o.model, o.free, p, j["cell_size"].get<double>());
    const bool ge = j["grid_error_solved"].get<bool>();
    c.continuum.grid_error = ge;
    ASSERT_EQ(solve_cache_key(c, ge), j["key"].get<std::string>()) << "the test rebuilds the case of " << e.path();
    j["key"] = legacy_solve_cache_key(c, ge);
    ASSERT_NE(j["key"], solve_cache_key(c, ge));
    std::ofstream out(legacy / (j["key"].get<std::string>() + ".json"));
    out << j.dump(1);
    ASSERT_TRUE(out.good());
    ++renamed;
  }
  EXPECT_EQ(renamed, r1.solves_made);
  o.cache_dir = legacy;
  Counter old_keys;
  const auto r_legacy = calibrate_discharge(points({6, 9, 14}), o, analytic(old_keys));
  EXPECT_EQ(old_keys.calls, 0) << "a cache with the older keys serves the same inputs";
  EXPECT_DOUBLE_EQ(r_legacy.value[0], r1.value[0]);
  fs::remove_all(legacy);

  // Interrupted after half of the solves: the rerun makes only the other half.
  const fs::path cache2 = fresh_dir("resume");
  o.cache_dir = cache2;
  Counter cut;
  cut.fail_after = first.calls / 2;
  EXPECT_THROW(calibrate_discharge(points({6, 9, 14}), o, analytic(cut)), std::runtime_error);
  Counter rest;
  const auto r3 = calibrate_discharge(points({6, 9, 14}), o, analytic(rest));
  ASSERT_EQ(r3.status, "ok");
  // Every solve finished before the interruption is cached as it is made (the batch solver's
  // hook), the batch in flight included: the rerun makes exactly the rest.
  EXPECT_EQ(rest.calls, first.calls - first.calls / 2);
  EXPECT_DOUBLE_EQ(r3.value[0], r1.value[0]);
  fs::remove_all(cache);
  fs::remove_all(cache2);
}

TEST(DischargeCalibration, ADamagedCacheEntryNamesTheFile) {
  const fs::path cache = fresh_dir("damaged");
  fs::create_directories(cache);
  { std::ofstream(cache / "0123456789abcdef.json") << "{ not json"; }
  auto o = options(0.2, 0.9);
  o.cache_dir = cache;
  Counter n;
  try {
    calibrate_discharge(points({6, 9, 14}), o, analytic(n));
    FAIL() << "a damaged cache entry must be an error";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("0123456789abcdef.json"), std::string::npos) << e.what();
  }
  fs::remove_all(cache);
}

TEST(DischargeCalibration, InvalidOptionsNameTheOption) {
  Counter n;
  auto o = options(0.2, 0.9);
  o.targets = {"m_f", "flow"};
  EXPECT_THROW(calibrate_discharge(points({6, 9}), o, analytic(n)), CaseError);
  o = options(0.7, 0.9);  // mu_s start above its upper bound 0.6
  try {
    calibrate_discharge(points({6, 9}), o, analytic(n));
    FAIL();
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("rheology.mu_s"), std::string::npos) << e.what();
  }
  o = options(0.2, 0.9);
  o.targets = {"K"};  // needs >= 3 fill heights at one orifice
  EXPECT_THROW(calibrate_discharge(points({6, 9, 14}), o, analytic(n)), CaseError);
}

TEST(DischargeCalibration, CacheKeysAreStableAndSeeTheCase) {
  const Case a = parse_case("[silo]\norifice = 6.0\n", "a");
  const Case b = parse_case("[silo]\norifice = 6.0\n[rheology]\nmu_2 = 0.61\n", "a");
  EXPECT_EQ(solve_cache_key(a, false), solve_cache_key(a, false));
  EXPECT_NE(solve_cache_key(a, false), solve_cache_key(b, false));
  EXPECT_NE(solve_cache_key(a, false), solve_cache_key(a, true));
  EXPECT_EQ(solve_cache_key(a, false).size(), 16u);
  // Only what differs from the defaults counts: a default written out, another name or description,
  // leave the key as it is (so a key added to the schema at its default does too) ...
  const Case a_explicit = parse_case("[case]\nname = \"other\"\n[silo]\norifice = 6.0\n[coarse_graining]\n"
                                     "kernel = \"heaviside\"\n",
                                     "b");
  EXPECT_EQ(solve_cache_key(a_explicit, false), solve_cache_key(a, false));
  EXPECT_NE(legacy_solve_cache_key(a_explicit, false), legacy_solve_cache_key(a, false));
  // ... while a real that differs in its last digit does not, nor a PETSc option.
  const Case c = parse_case("[silo]\norifice = 6.0\n[rheology]\nmu_2 = 0.6100000000000001\n", "a");
  EXPECT_NE(solve_cache_key(c, false), solve_cache_key(b, false));
  Case d = a;
  d.petsc_options["steady_anderson_depth"] = "5";
  EXPECT_NE(solve_cache_key(d, false), solve_cache_key(a, false));
}

namespace {

// A discharge calibration (as discharge.json holds it) with mu_2 = value +- error and I0 0.22
// held, and a cell calibration with mu_2 0.70 +- 0.03 and I0 0.22.
nlohmann::json discharge_result(double value, double error) {
  return {{"parameters", {{{"key", "rheology.mu_2"}, {"value", value}, {"stderr", error}}}},
          {"fixed", {{"rheology.I0", 0.22}}},
          {"status", "ok"}};
}

nlohmann::json cells_json(bool ok) {
  return {{"ok", ok},
          {"message", ok ? "" : "A is barely constrained by the cells"},
          {"parameters",
           {{"rheology.mu_2", {{"value", 0.70}, {"stderr", 0.03}}}, {"rheology.I0", {{"value", 0.22}, {"stderr", 0.01}}}}}};
}

}  // namespace

TEST(CalibrationConsistency, TheDifferenceInCombinedStandardErrorsDecides) {
  // z = (0.75 - 0.70) / sqrt(0.04^2 + 0.03^2) = 0.05 / 0.05 = 1: consistent.
  auto c = cell_discharge_consistency(cells_json(true), "cells/calibration.json", discharge_result(0.75, 0.04));
  EXPECT_EQ(c["status"], "consistent");
  ASSERT_EQ(c["parameters"].size(), 1u);
  EXPECT_NEAR(c["parameters"][0]["z"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(c["parameters"][0]["relative_difference"].get<double>(), 0.05 / 0.70, 1e-12);
  EXPECT_EQ(c["held"], nlohmann::json::array({"rheology.I0"}));
  // z = (1.0 - 0.7) / 0.05 = 6: inconsistent, and by how much.
  c = cell_discharge_consistency(cells_json(true), "cells/calibration.json", discharge_result(1.0, 0.04));
  EXPECT_EQ(c["status"], "inconsistent");
  EXPECT_NEAR(c["largest_abs_z"].get<double>(), 6.0, 1e-12);
  EXPECT_FALSE(c["parameters"][0]["consistent"].get<bool>());
  // A failed cell calibration is compared all the same, and says it failed.
  c = cell_discharge_consistency(cells_json(false), "cells/calibration.json", discharge_result(0.75, 0.04));
  EXPECT_EQ(c["status"], "cell_calibration_failed");
  EXPECT_NE(c["reason"].get<std::string>().find("barely constrained"), std::string::npos);
  // The same from a discharge.json (what the verdict reads).
  const nlohmann::json dj = {{"parameters", {{{"key", "rheology.mu_2"}, {"value", 0.75}, {"stderr", 0.04}}}},
                             {"fixed", {{"rheology.I0", 0.22}}},
                             {"status", "ok"}};
  c = cell_discharge_consistency(cells_json(true), "cells/calibration.json", dj);
  EXPECT_EQ(c["status"], "consistent");
  EXPECT_NEAR(c["parameters"][0]["z"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(c["held"], nlohmann::json::array({"rheology.I0"}));
  // No cell calibration: nothing compared, with the reason.
  c = cell_discharge_consistency(nullptr, "cells/calibration.json", discharge_result(0.75, 0.04));
  EXPECT_EQ(c["status"], "not_compared");
  EXPECT_TRUE(c["largest_abs_z"].is_null());
}
