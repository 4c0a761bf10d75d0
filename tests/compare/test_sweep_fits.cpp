// Sweep fits (compare/sweep/sweep_fits.hpp) on synthetic points with known Beverloo, Janssen and
// velocity-scaling laws and Gaussian noise of known size: the fits recover C', k and K within
// their reported errors (3 standard errors), fits without enough points carry a reason, the
// sqrt(g D) collapse of v^o = sqrt(g D) f(x) and the sqrt(g y_t0) collapse of
// v^t = sqrt(g y_t0) h(x) are perfect while the other scalings are not, and the comparison has the
// compare_summaries structure.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare/fits/fits.hpp"
#include "compare/sweep/sweep_fits.hpp"

namespace silo {
namespace {

constexpr double kC = 1.46, kK = 0.6, kPhi0 = 0.84, kPhiBulk = 0.82, kW = 40, kMuW = 0.4;
constexpr double kKBase = 0.57, kKTrans = 0.62;

// y_t0 grows with the orifice but is not proportional to it (the paper's y_t0 shifts with D), so
// that sqrt(g y_t0) and sqrt(g D) are different scalings: a collapse under one is not one under
// the other, and neither is the unscaled one.
double y_t0(double D) { return 8 + 1.1 * D; }

// The DEM side of point (D, H); the continuum side is the same law with C' 5 % higher and no errors.
SweepSide side(double D, double H, bool dem, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, 1);
  SweepSide s;
  s.present = true;
  const double c = dem ? kC : 1.05 * kC;
  const double m = beverloo_rate(D, c, kK, kPhi0);
  const double base = janssen_stress(H, kKBase, kPhiBulk, kW, kMuW);
  const double yt = y_t0(D);
  const double trans = janssen_stress(H - yt, kKTrans, kPhiBulk, kW, kMuW);
  const double em = 0.01 * m, eb = 0.005 * base, et = 0.005 * trans;
  s.summary = {{"mass_flow_rate", m + (dem ? em * noise(rng) : 0)}, {"y_t_axis", yt},
               {"sigma_yy_base_mean", base + (dem ? eb * noise(rng) : 0)},
               {"sigma_yy_at_y_t_axis", trans + (dem ? et * noise(rng) : 0)}};
  if (dem) {
    s.summary["mass_flow_rate_stderr"] = em;
    s.summary["sigma_yy_base_mean_stderr"] = eb;
    s.summary["sigma_yy_at_y_t_axis_stderr"] = et;
    s.summary["phi0"] = kPhi0;
    s.summary["phi_bulk"] = kPhiBulk;
  } else {
    s.summary["bulk_density"] = kPhi0;
  }
  // v^o = sqrt(g D) (1 + 0.01 x) and v^t = 0.05 sqrt(g y_t0) (1 + 0.001 x) on |x| < D/2: each
  // collapses under its own scaling only. Linear in x, so the interpolation between the curves'
  // different samples is exact.
  for (double x = -0.5 * D + 0.5; x < 0.5 * D; x += 1.0) {
    s.x.push_back(x);
    s.y_t.push_back(yt);
    s.v_y_outlet.push_back(-std::sqrt(D) * (1 + 0.01 * x));
    s.v_y_at_y_t.push_back(-0.05 * std::sqrt(yt) * (1 + 0.001 * x));
  }
  return s;
}

std::vector<SweepPointResult> synthetic_points() {
  std::mt19937 rng(42);
  std::vector<SweepPointResult> pts;
  auto add = [&](double D, double H) {
    SweepPointResult p;
    p.orifice = D;
    p.fill_height = H;
    p.width = kW;
    p.wall_friction = kMuW;
    p.dem = side(D, H, true, rng);
    p.continuum = side(D, H, false, rng);
    pts.push_back(p);
  };
  for (double D : {9.0, 10.0, 11.0, 12.0, 13.0, 14.0}) add(D, 250);
  for (double H : {50.0, 100.0, 150.0, 200.0, 300.0, 350.0}) add(14, H);
  return pts;
}

double value(const nlohmann::json& j) { return j.at("value").get<double>(); }
double err(const nlohmann::json& j) { return j.at("stderr").get<double>(); }

const nlohmann::json& entry(const nlohmann::json& list, const char* key, double v) {
  for (const auto& e : list)
    if (e.at(key).get<double>() == v) return e;
  throw std::runtime_error("no entry");
}

TEST(SweepFits, BeverlooRecoversCPrimeAndKWithinErrors) {
  const auto fits = sweep_fits(synthetic_points());
  const auto& e = entry(fits["beverloo"]["dem"], "fill_height", 250);
  EXPECT_EQ(e["n_points"], 6);
  EXPECT_TRUE(e["weighted"].get<bool>());
  EXPECT_DOUBLE_EQ(e["phi0"].get<double>(), kPhi0);
  EXPECT_NEAR(value(e["C_prime"]), kC, 3 * err(e["C_prime"]));
  EXPECT_NEAR(value(e["k"]), kK, 3 * err(e["k"]));
  EXPECT_LT(err(e["C_prime"]), 0.1);
  // The noise-free continuum: C' 5 % higher, exactly.
  const auto& c = entry(fits["beverloo"]["continuum"], "fill_height", 250);
  EXPECT_NEAR(value(c["C_prime"]), 1.05 * kC, 1e-6);
  EXPECT_NEAR(value(c["k"]), kK, 1e-5);
  EXPECT_DOUBLE_EQ(c["phi0"].get<double>(), kPhi0);  // the continuum's bulk density
}

TEST(SweepFits, FitsWithTooFewPointsCarryAReason) {
  const auto fits = sweep_fits(synthetic_points());
  const auto& e = entry(fits["beverloo"]["dem"], "fill_height", 50);  // one orifice only
  EXPECT_TRUE(e["C_prime"]["value"].is_null());
  EXPECT_NE(e["reason"].get<std::string>().find("at least 3"), std::string::npos);
  const auto& j = entry(fits["janssen"]["dem"], "orifice", 9);  // one fill height only
  EXPECT_TRUE(j["base"]["K"]["value"].is_null());
  EXPECT_TRUE(j["base"].contains("reason"));
}

TEST(SweepFits, JanssenRecoversKAtTheBaseAndAtTheTransitionPoint) {
  const auto fits = sweep_fits(synthetic_points());
  const auto& e = entry(fits["janssen"]["dem"], "orifice", 14);
  EXPECT_EQ(e["base"]["n_points"], 7);
  EXPECT_DOUBLE_EQ(e["gamma"].get<double>(), kPhiBulk);
  EXPECT_DOUBLE_EQ(e["W"].get<double>(), kW);
  EXPECT_DOUBLE_EQ(e["mu_w"].get<double>(), kMuW);
  EXPECT_DOUBLE_EQ(e["y_t0"].get<double>(), y_t0(14));
  EXPECT_NEAR(value(e["base"]["K"]), kKBase, 3 * err(e["base"]["K"]));
  EXPECT_NEAR(value(e["transition"]["K"]), kKTrans, 3 * err(e["transition"]["K"]));
  EXPECT_LT(err(e["base"]["K"]), 0.05);
}

TEST(SweepFits, VelocityScalingCollapse) {
  const auto fits = sweep_fits(synthetic_points());
  const auto& v = fits["velocity_scaling"]["dem"];
  EXPECT_DOUBLE_EQ(v["fill_height"].get<double>(), 250);
  EXPECT_EQ(v["orifices"].size(), 6u);
  auto spread = [&](const char* quantity, const char* scaling) {
    return v[quantity][scaling]["mean_relative_spread"].get<double>();
  };
  // Which scaling collapses which profile: exactly the one it was made with (spread at round-off,
  // 1e-12), while the others leave the curves apart. Over D = 9-14 the wrong factors vary by
  // sqrt(D / y_t0) 0.71-0.77, sqrt(y_t0 / D) 1.29-1.41, sqrt(D) 3.0-3.7, sqrt(y_t0) 4.2-4.8: relative
  // spreads of 3-8 %, so each is asserted above 2 %.
  EXPECT_LT(spread("v_o", "sqrt_gD"), 1e-12);
  EXPECT_GT(spread("v_o", "sqrt_gy_t"), 0.02);
  EXPECT_GT(spread("v_o", "unscaled"), 0.02);
  EXPECT_LT(spread("v_t", "sqrt_gy_t"), 1e-12);
  EXPECT_GT(spread("v_t", "sqrt_gD"), 0.02);
  EXPECT_GT(spread("v_t", "unscaled"), 0.02);
  // Delta v = v^o - v^t mixes the two laws: no scaling collapses it exactly, each gives a number.
  for (const char* scaling : {"unscaled", "sqrt_gD", "sqrt_gy_t"}) {
    EXPECT_TRUE(v["delta_v"][scaling]["mean_relative_spread"].is_number()) << scaling;
    EXPECT_GT(spread("delta_v", scaling), 1e-6) << scaling;
  }
}

TEST(SweepFits, ComparisonHasTheSideBySideStructure) {
  const auto cmp = sweep_comparison(sweep_fits(synthetic_points()));
  for (const char* q : {"C_prime", "k", "K_base", "K_transition"}) {
    ASSERT_TRUE(cmp.contains(q)) << q;
    for (const char* k : {"dem", "continuum", "ratio", "agree", "difference", "combined_error"})
      EXPECT_TRUE(cmp[q].contains(k)) << q << "." << k;
    EXPECT_TRUE(cmp[q]["dem"]["value"].is_number()) << q;
    EXPECT_TRUE(cmp[q]["continuum"]["value"].is_number()) << q;
  }
  EXPECT_DOUBLE_EQ(cmp["C_prime"]["fill_height"].get<double>(), 250);
  EXPECT_DOUBLE_EQ(cmp["K_base"]["orifice"].get<double>(), 14);
  EXPECT_NEAR(cmp["C_prime"]["ratio"].get<double>(), 1.05, 0.05);
  EXPECT_TRUE(cmp["C_prime_by_fill_height"].contains("H=250.0"));
}

// The DEM-calibrated continuum (sweep --calibrated) is a third side with its own fits, and the
// comparison can be made against it: here its C' is 10 % above the DEM's, the literature side's 5 %.
TEST(SweepFits, CalibratedContinuumIsAThirdSide) {
  auto pts = synthetic_points();
  std::mt19937 rng(1);
  for (auto& p : pts) {
    p.continuum_calibrated = side(p.orifice, p.fill_height, false, rng);
    p.continuum_calibrated.summary["mass_flow_rate"] =
        beverloo_rate(p.orifice, 1.10 * kC, kK, kPhi0);  // C' 10 % above the DEM's
  }
  const auto fits = sweep_fits(pts);
  ASSERT_TRUE(fits["beverloo"].contains("continuum_calibrated"));
  const auto& b = entry(fits["beverloo"]["continuum_calibrated"], "fill_height", 250);
  EXPECT_NEAR(value(b["C_prime"]), 1.10 * kC, 1e-6);
  EXPECT_NEAR(value(b["k"]), kK, 1e-6);
  EXPECT_TRUE(fits["janssen"].contains("continuum_calibrated"));
  const auto literature = sweep_comparison(fits);
  const auto calibrated = sweep_comparison(fits, "continuum_calibrated");
  EXPECT_NEAR(value(calibrated["C_prime"]["continuum"]), 1.10 * kC, 1e-6);
  EXPECT_NEAR(value(literature["C_prime"]["continuum"]), 1.05 * kC, 1e-6);
  EXPECT_NEAR(calibrated["C_prime"]["ratio"].get<double>(), 1.10, 0.05);
  // Without the side (no --calibrated) fits.json has no entry for it.
  EXPECT_FALSE(sweep_fits(synthetic_points())["beverloo"].contains("continuum_calibrated"));
}

// A sweep with [sweep.vary]: one Beverloo and one Janssen fit per combination of varied values.
// Group A is synthetic_points(); group B has noise-free DEM flow rates with C' = 1.2, base stresses
// with K = 0.4, and y_t0 = 20 + H / 100 at D = 14, so its fits are known by hand: C' = 1.2,
// k = kK, K_base = 0.4, y_t0 = mean(20.5, 21, ..., 23.5) = 22 with standard error
// sqrt(sum (y - 22)^2 / 6 / 7) = sqrt(7 / 42) = sqrt(1 / 6).
constexpr double kCB = 1.2, kKBaseB = 0.4;

std::vector<SweepPointResult> grouped_points() {
  std::vector<SweepPointResult> pts;
  for (auto p : synthetic_points()) {
    p.varied = {{"contact.friction", 0.5}};
    p.dir = "points/A_" + std::to_string(pts.size());
    pts.push_back(p);
  }
  for (auto p : synthetic_points()) {
    p.varied = {{"contact.friction", 0.8}};
    p.dir = "points/B_" + std::to_string(pts.size());
    p.dem.summary["mass_flow_rate"] = beverloo_rate(p.orifice, kCB, kK, kPhi0);
    p.dem.summary["sigma_yy_base_mean"] = janssen_stress(p.fill_height, kKBaseB, kPhiBulk, kW, kMuW);
    if (p.orifice == 14) p.dem.summary["y_t_axis"] = 20 + p.fill_height / 100;
    pts.push_back(p);
  }
  return pts;
}

TEST(SweepFits, VariedPointsAreFittedPerGroup) {
  const auto pts = grouped_points();
  const auto fits = sweep_fits(pts);
  EXPECT_FALSE(fits.contains("beverloo"));  // no fit over points of different cases
  ASSERT_EQ(fits["groups"].size(), 2u);
  const auto& a = fits["groups"][0];
  const auto& b = fits["groups"][1];
  EXPECT_EQ(a["varied"], (nlohmann::json{{"contact.friction", 0.5}}));
  EXPECT_EQ(b["varied"], (nlohmann::json{{"contact.friction", 0.8}}));
  EXPECT_EQ(b["points"].size(), 12u);
  EXPECT_EQ(b["points"][0], "points/B_12");
  // Group A's fits are those of its points alone: the other group's points change nothing.
  const auto alone = sweep_fits(synthetic_points());
  for (const char* kind : {"beverloo", "janssen", "velocity_scaling"}) EXPECT_EQ(a[kind], alone[kind]) << kind;
  // Group B by hand.
  const auto& bev = entry(b["beverloo"]["dem"], "fill_height", 250);
  EXPECT_NEAR(value(bev["C_prime"]), kCB, 1e-6);
  EXPECT_NEAR(value(bev["k"]), kK, 1e-5);
  const auto& jan = entry(b["janssen"]["dem"], "orifice", 14);
  EXPECT_NEAR(value(jan["base"]["K"]), kKBaseB, 1e-6);
  EXPECT_NEAR(jan["y_t0"].get<double>(), 22, 1e-12);
  EXPECT_NEAR(jan["y_t0_stderr"].get<double>(), std::sqrt(1.0 / 6), 1e-12);
  // The comparison: one entry per group with the representative fits and y_t0 at K_base's orifice.
  const auto cmp = sweep_comparison(fits);
  EXPECT_FALSE(cmp.contains("C_prime"));
  ASSERT_EQ(cmp["groups"].size(), 2u);
  const auto& cb = cmp["groups"][1];
  EXPECT_EQ(cb["varied"], b["varied"]);
  EXPECT_NEAR(value(cb["C_prime"]["dem"]), kCB, 1e-6);
  EXPECT_DOUBLE_EQ(cb["C_prime"]["fill_height"].get<double>(), 250);
  EXPECT_NEAR(value(cb["K_base"]["dem"]), kKBaseB, 1e-6);
  EXPECT_NEAR(value(cb["y_t0"]["dem"]), 22, 1e-12);
  EXPECT_NEAR(err(cb["y_t0"]["dem"]), std::sqrt(1.0 / 6), 1e-12);
  EXPECT_DOUBLE_EQ(cb["y_t0"]["orifice"].get<double>(), 14);
  // Group A's comparison is the ungrouped one of its points.
  auto ca = cmp["groups"][0];
  auto flat = sweep_comparison(alone);
  for (const char* q : {"C_prime", "k", "K_base", "K_transition", "C_prime_by_fill_height"}) EXPECT_EQ(ca[q], flat[q]) << q;
  // y_t0 is the same at every H in group A: no spread, a zero standard error.
  EXPECT_NEAR(err(ca["y_t0"]["dem"]), 0, 1e-12);
}

TEST(SweepFits, UnvariedFitsKeepTheirLayout) {
  const auto fits = sweep_fits(synthetic_points());
  EXPECT_FALSE(fits.contains("groups"));
  EXPECT_TRUE(fits["beverloo"].contains("dem"));
  const auto cmp = sweep_comparison(fits);
  EXPECT_FALSE(cmp.contains("groups"));
  EXPECT_FALSE(cmp.contains("y_t0"));
  // One fill height per orifice 9-13: no spread to estimate y_t0's error from, and a warning says so.
  const auto& j = entry(fits["janssen"]["dem"], "orifice", 9);
  EXPECT_TRUE(j["y_t0_stderr"].is_null());
  EXPECT_NE(fits["warnings"].dump().find("fewer than two points of this orifice have a y_t0"), std::string::npos);
}

}  // namespace
}  // namespace silo
