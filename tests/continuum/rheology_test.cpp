// The pointwise rheology alone: mu(I), I, eta and the regularisation limits.
#include <gtest/gtest.h>

#include <cmath>

#include "continuum/rheology.hpp"

namespace sc = silo::continuum;

namespace {
sc::Rheology law(double eta_min = 1e-3, double eta_max = 1e4) {
  silo::RheologySpec s;
  s.eta_min = eta_min;
  s.eta_max = eta_max;
  return sc::make_rheology(s);
}
}  // namespace

TEST(ContinuumRheology, MuOfIJopLaw) {
  const sc::Rheology r = law();
  EXPECT_DOUBLE_EQ(sc::mu_of_I(r, 0.0), 0.32);
  EXPECT_DOUBLE_EQ(sc::mu_of_I(r, 0.4), 0.46);  // I = I0: halfway between mu_s and mu_2
  EXPECT_NEAR(sc::mu_of_I(r, 1e12), 0.60, 1e-12);
  double prev = 0;
  for (double I = 1e-6; I < 1e3; I *= 1.5) {
    const double m = sc::mu_of_I(r, I);
    EXPECT_GT(m, prev);
    prev = m;
  }
}

TEST(ContinuumRheology, InertialNumberUsesGrainDensityAndPressureFloor) {
  const sc::Rheology r = law();
  EXPECT_DOUBLE_EQ(sc::inertial_number(r, 2.0, 4.0), 1.0);  // gammadot d / sqrt(p / rho)
  EXPECT_DOUBLE_EQ(sc::inertial_number(r, 1.0, 1e-9), 1.0 / std::sqrt(1e-3));  // p clipped at p_min
  EXPECT_TRUE(std::isinf(sc::inertial_number(r, 1.0, 0.0)));
}

TEST(ContinuumRheology, EtaEqualsMuPOverShearRateBetweenTheClamps) {
  const sc::Rheology r = law();
  // gammadot = 1, p = 1: I = 1, mu = 0.32 + 0.28 / 1.4 = 0.52, eta = mu p / gammadot.
  EXPECT_NEAR(sc::eta_eff(r, 1.0, 1.0), 0.52, 1e-14);
  EXPECT_NEAR(sc::eta_eff(r, 0.5, 4.0), sc::mu_of_I(r, 0.25) * 4.0 / 0.5, 1e-12);
}

TEST(ContinuumRheology, RegularisationLimits) {
  const sc::Rheology r = law(1.0, 1e4);
  EXPECT_DOUBLE_EQ(sc::eta_eff(r, 0.0, 10.0), 1e4);    // at rest: eta_max
  EXPECT_DOUBLE_EQ(sc::eta_eff(r, 1e-9, 10.0), 1e4);   // creeping: eta_max
  EXPECT_DOUBLE_EQ(sc::eta_eff(r, 1.0, 0.0), 1.0);     // unconfined: eta_min
  EXPECT_DOUBLE_EQ(sc::eta_eff(r, 1.0, -3.0), 1.0);    // tension: eta_min
  EXPECT_DOUBLE_EQ(sc::eta_eff(r, 1e3, 1.0), 1.0);     // fast: mu p / gammadot < eta_min
  // Just inside the clamp the law is continuous: eta(gammadot) crosses eta_max once.
  const double p = 10.0, gd = 0.32 * p / 1e4;
  EXPECT_NEAR(sc::eta_eff(r, gd * 1.001, p), 1e4, 20.0);
  // Constant viscosity: eta_min = eta_max.
  const sc::Rheology n = law(2.5, 2.5);
  EXPECT_DOUBLE_EQ(sc::eta_eff(n, 0.0, 1.0), 2.5);
  EXPECT_DOUBLE_EQ(sc::eta_eff(n, 7.0, 3.0), 2.5);
}

TEST(ContinuumRheology, BarkerGrayIsC1AndVanishesAtZero) {
  silo::RheologySpec s;
  s.regularisation = "barker_gray";
  s.eta_min = 1e-6;
  s.eta_max = 1e12;
  const sc::Rheology r = sc::make_rheology(s);
  ASSERT_GT(r.I1, 1e-5);
  ASSERT_LT(r.I1, 0.1);
  const double e = 1e-7 * r.I1;
  EXPECT_NEAR(sc::mu_of_I(r, r.I1 * (1 - 1e-12)), sc::mu_jop(r, r.I1), 1e-12);  // continuous
  const double dl = (sc::mu_of_I(r, r.I1 - e) - sc::mu_of_I(r, r.I1 - 3 * e)) / (2 * e);
  const double dr = (sc::mu_of_I(r, r.I1 + 3 * e) - sc::mu_of_I(r, r.I1 + e)) / (2 * e);
  EXPECT_NEAR(dl, dr, 1e-4 * std::abs(dr));                                // slope continuous
  EXPECT_DOUBLE_EQ(sc::mu_of_I(r, 2 * r.I1), sc::mu_jop(r, 2 * r.I1));     // Jop above I1
  EXPECT_LT(sc::mu_of_I(r, 1e-12), sc::mu_jop(r, 1e-12));                  // below mu_s at low I
  EXPECT_LT(sc::mu_of_I(r, 1e-300), 0.1);                                  // -> 0 as I -> 0
  EXPECT_DOUBLE_EQ(sc::mu_of_I(r, 0.0), 0.0);
  silo::RheologySpec bad;
  bad.regularisation = "other";
  EXPECT_THROW((void)sc::make_rheology(bad), std::invalid_argument);
}
