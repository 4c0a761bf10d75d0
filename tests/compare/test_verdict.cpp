// The verdict (compare/calibration/verdict.hpp) against numbers computed by hand: two points, two
// runs, every per-point quantity's agreement, chi2, the goal and the ranking.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "compare/calibration/verdict.hpp"

namespace fs = std::filesystem;
using namespace silo;

namespace {

fs::path point(const fs::path& root, double D, double m_f, double m_f_err, double y_t) {
  const fs::path p = root / (D < 10 ? "D9" : "D14");  // the two orifices of the test
  fs::create_directories(p / "dem");
  std::ofstream(p / "case.toml") << "[silo]\nwidth = 40.0\nfill_height = 250.0\norifice = " << D << "\n";
  nlohmann::json dem = {{"mass_flow_rate", m_f}, {"mass_flow_rate_stderr", m_f_err}, {"y_t_axis", y_t},
                        {"y_t_axis_stderr", 0.5}, {"sigma_yy_at_y_t_axis", nullptr},
                        {"sigma_yy_base_mean", nullptr}, {"phi0", 0.84}, {"phi_bulk", 0.82}};
  std::ofstream(p / "dem" / "summary.json") << dem.dump();
  return p;
}

nlohmann::json cont(double m_f, double m_f_err, double y_t, double y_t_err) {
  nlohmann::json s = {{"mass_flow_rate", m_f}, {"y_t_axis", y_t}, {"bulk_density", 0.82}};
  s["grid_error"]["quantities"]["mass_flow_rate"]["error"] = m_f_err;
  s["grid_error"]["quantities"]["y_t_axis"]["error"] = y_t_err;
  return s;
}

}  // namespace

TEST(Verdict, MatchesHandComputedAgreementChi2GoalAndRanking) {
  const fs::path root = fs::temp_directory_path() / "siloflow_verdict_test";
  fs::remove_all(root);
  const std::vector<fs::path> pts = {point(root, 9, 27.0, 0.3, 19.0), point(root, 14, 56.0, 0.4, 22.0)};
  VerdictRun far{"far", "mu_of_I", "case", nlohmann::json::object(), "test",
                 {cont(31.0, 0.4, 25.0, 1.2), cont(64.0, 0.3, 26.0, 0.5)}};
  VerdictRun near{"near", "nonlocal", "discharge", nlohmann::json::object(), "test",
                  {cont(27.5, 0.4, 20.0, 1.2), cont(56.9, 0.3, 23.0, 0.5)}};
  const auto v = verdict_json(pts, {far, near});
  ASSERT_EQ(v["runs"].size(), 2u);
  const auto& f = v["runs"][0];
  // D = 9, m_f: combined error sqrt(0.3^2 + 0.4^2) = 0.5, difference 4 -> z = 8, no agreement.
  EXPECT_DOUBLE_EQ(f["points"][0]["mass_flow_rate"]["combined_error"].get<double>(), 0.5);
  EXPECT_FALSE(f["points"][0]["mass_flow_rate"]["agree"].get<bool>());
  // chi2 of far: m_f (4/0.5)^2 + (8/0.5)^2 = 64 + 256; y_t (6/1.3)^2 + (4/sqrt(0.5))^2 = 21.30 + 32.
  const double yt9 = 6 / std::hypot(0.5, 1.2), yt14 = 4 / std::hypot(0.5, 0.5);
  EXPECT_NEAR(f["chi2_mass_flow_rate"].get<double>(), 64 + 256, 1e-9);
  EXPECT_NEAR(f["chi2"].get<double>(), 64 + 256 + yt9 * yt9 + yt14 * yt14, 1e-9);
  EXPECT_EQ(f["chi2_terms"].get<int>(), 4);  // the stresses have no DEM value
  EXPECT_FALSE(f["goal"]["m_f_within_3_percent"].get<bool>());
  EXPECT_FALSE(f["goal"]["y_t0_within_2_d"].get<bool>());
  const auto& n = v["runs"][1];
  // near: m_f within 3 % at both (0.5 / 27 = 1.9 %, 0.9 / 56 = 1.6 %), y_t within 2 d (1 and 1).
  EXPECT_TRUE(n["goal"]["m_f_within_3_percent"].get<bool>());
  EXPECT_TRUE(n["goal"]["y_t0_within_2_d"].get<bool>());
  // D = 9, m_f: |0.5| <= 2 x 0.5: agrees; D = 14: |0.9| <= 2 x 0.5: agrees.
  EXPECT_TRUE(n["points"][0]["mass_flow_rate"]["agree"].get<bool>());
  EXPECT_TRUE(n["points"][1]["mass_flow_rate"]["agree"].get<bool>());
  EXPECT_EQ(n["agreeing"].get<int>(), 4);
  ASSERT_EQ(v["ranking"].size(), 2u);
  EXPECT_EQ(v["ranking"][0], "near");
  EXPECT_EQ(v["ranking"][1], "far");
  // Two orifices only: no Beverloo fit (needs 3), said by a warning, not a crash.
  EXPECT_TRUE(v.contains("warnings"));
  fs::remove_all(root);
}

// The model curves come from the function passed in (the app passes the continuum's sampler): each
// run gets what it returns, a throwing one gives null and the reason, none gives null; a discharge
// calibration's held keys reach the run as `fixed`.
TEST(Verdict, RunsCarryTheirModelCurvesAndFixedKeys) {
  const fs::path root = fs::temp_directory_path() / "siloflow_verdict_curves_test";
  fs::remove_all(root);
  const std::vector<fs::path> pts = {point(root, 9, 27.0, 0.3, 19.0)};
  fs::create_directories(root / "calibration" / "mu_of_I");
  nlohmann::json dj = {{"model", "mu_of_I"}, {"start_from", "the cell calibration x/rheology.toml"},
                       {"fixed", {{"rheology.I0", 0.22}}},
                       {"parameters", {{{"key", "rheology.mu_2"}, {"value", 1.4}, {"start", 0.8}}}},
                       {"start", {{"points", {{{"point", "D9"}, {"value", {{"mass_flow_rate", 28.0}}}}}}}},
                       {"final", {{"points", {{{"point", "D9"}, {"value", {{"mass_flow_rate", 27.1}}}}}}}}};
  std::ofstream(root / "calibration" / "mu_of_I" / "discharge.json") << dj.dump();
  const auto runs = find_verdict_runs(root, pts);
  ASSERT_EQ(runs.size(), 2u);  // the start (cells) and the final solves
  for (const auto& r : runs) EXPECT_DOUBLE_EQ(r.fixed.at("rheology.I0").get<double>(), 0.22) << r.label;
  EXPECT_DOUBLE_EQ(runs[0].parameters.at("rheology.mu_2").get<double>(), 0.8);
  EXPECT_DOUBLE_EQ(runs[1].parameters.at("rheology.mu_2").get<double>(), 1.4);
  fs::path seen;
  const VerdictCurves sampler = [&](const fs::path& case_file, const VerdictRun& r) -> nlohmann::json {
    seen = case_file;
    if (r.kind == "cells") throw std::runtime_error("refused");
    const double mu_2 = r.parameters.at("rheology.mu_2").get<double>();
    return {{"I", {0.22}}, {"mu", {(0.32 + mu_2) / 2}}, {"phi", {0.84}}};
  };
  const auto v = verdict_json(pts, runs, sampler);
  EXPECT_EQ(seen, pts.front() / "case.toml");
  const auto& cells = v["runs"][0];
  EXPECT_TRUE(cells["curves"].is_null());
  EXPECT_EQ(cells["curves_error"], "refused");
  EXPECT_DOUBLE_EQ(cells["fixed"]["rheology.I0"].get<double>(), 0.22);
  EXPECT_NEAR(v["runs"][1]["curves"]["mu"][0].get<double>(), (0.32 + 1.4) / 2, 1e-12);
  // The null is explained.
  bool explained = false;
  for (const auto& w : v["warnings"]) explained = explained || w.get<std::string>().find("runs[*].curves (1 values): the model curves were not sampled") != std::string::npos;
  EXPECT_TRUE(explained) << v["warnings"].dump();
  // Without a sampler: null curves.
  EXPECT_TRUE(verdict_json(pts, runs)["runs"][1]["curves"].is_null());
  fs::remove_all(root);
}

// A discharge calibration that started from the case's parameters: its start is the model's
// case-parameter run when the points have no continuum/ of that model (a sweep made with
// continuum = false), and is not listed twice when they have one.
TEST(Verdict, ACalibrationStartedFromTheCaseGivesTheModelsCaseRunOnce) {
  const fs::path root = fs::temp_directory_path() / "siloflow_verdict_case_start_test";
  fs::remove_all(root);
  const std::vector<fs::path> pts = {point(root, 9, 27.0, 0.3, 19.0)};
  fs::create_directories(root / "calibration" / "nonlocal");
  nlohmann::json dj = {{"model", "nonlocal"}, {"start_from", "the case's [rheology] (D9)"},
                       {"parameters", {{{"key", "rheology.nonlocal_A"}, {"value", 0.13}, {"start", 0.48}}}},
                       {"start", {{"points", {{{"point", "D9"}, {"value", {{"mass_flow_rate", 26.2}}}}}}}},
                       {"final", {{"points", {{{"point", "D9"}, {"value", {{"mass_flow_rate", 27.1}}}}}}}}};
  std::ofstream(root / "calibration" / "nonlocal" / "discharge.json") << dj.dump();
  auto runs = find_verdict_runs(root, pts);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].kind, "case");
  EXPECT_EQ(runs[0].model, "nonlocal");
  EXPECT_NE(runs[0].label.find("case parameters"), std::string::npos) << runs[0].label;
  EXPECT_DOUBLE_EQ(runs[0].parameters.at("rheology.nonlocal_A").get<double>(), 0.48);
  EXPECT_DOUBLE_EQ(runs[0].point_summaries[0].at("mass_flow_rate").get<double>(), 26.2);
  EXPECT_EQ(runs[1].kind, "discharge");
  EXPECT_DOUBLE_EQ(runs[1].point_summaries[0].at("mass_flow_rate").get<double>(), 27.1);
  // The point's own nonlocal continuum/ is the case run: the calibration's start is not added.
  std::ofstream(pts[0] / "case.toml", std::ios::app) << "\n[rheology]\nmodel = \"nonlocal\"\n";
  fs::create_directories(pts[0] / "continuum");
  std::ofstream(pts[0] / "continuum" / "summary.json") << cont(26.3, 0.5, 23.0, 0.2).dump();
  runs = find_verdict_runs(root, pts);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].kind, "case");
  EXPECT_EQ(runs[0].source, "POINT/continuum/summary.json");
  EXPECT_EQ(runs[1].kind, "discharge");
  fs::remove_all(root);
}
