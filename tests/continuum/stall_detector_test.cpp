// StallDetector (continuum/stall_detector.hpp): when a steady iteration that no longer converges
// is accepted, and the band it reports.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "continuum/stall_detector.hpp"

namespace {

using silo::continuum::StallDetector;

// A deterministic "cycle": Q = q0 (1 + a sin(k)), du/u oscillating around a constant level.
double cycle_q(int k, double q0, double a) { return q0 * (1.0 + a * std::sin(1.3 * k)); }
double cycle_du(int k) { return 1.5e-4 + 5e-5 * std::sin(0.7 * k); }

TEST(StallDetector, AcceptsALimitCycleInsideTheBandAndReportsItsRange) {
  StallDetector d(1e-3, 50);
  std::optional<double> band;
  int k = 0;
  for (; k < 1000 && !band; ++k) band = d.observe(cycle_q(k, 36.3, 1.5e-4), cycle_du(k));
  ASSERT_TRUE(band.has_value());
  // Not before two whole windows.
  EXPECT_EQ(k, 100);
  // The range of 36.3 (1 + 1.5e-4 sin) over 50 samples of sin(1.3 k) comes within 1 % of the full
  // 3e-4 (the samples are dense in the circle); never above it.
  EXPECT_LE(*band, 3e-4 * (1 + 1e-12));
  EXPECT_GT(*band, 0.99 * 3e-4);
}

TEST(StallDetector, RefusesABandWiderThanTheTolerance) {
  StallDetector d(1e-3, 50);
  for (int k = 0; k < 1000; ++k) ASSERT_FALSE(d.observe(cycle_q(k, 36.3, 1e-3), cycle_du(k)).has_value()) << k;
}

TEST(StallDetector, RefusesADriftOfMoreThanATenthOfTheTolerancePerWindow) {
  // Q in a narrow band around a mean that moves by 2e-4 (relative) per 50 iterations: inside the
  // band test of each window (range 2e-4 + 2 x 5e-5 < 1e-3) but a drift beyond tol / 10.
  StallDetector d(1e-3, 50);
  for (int k = 0; k < 1000; ++k)
    ASSERT_FALSE(d.observe(36.3 * (1 + 4e-6 * k) + 36.3 * 5e-5 * std::sin(1.3 * k), cycle_du(k)).has_value()) << k;
}

TEST(StallDetector, LeavesAConvergingLinearTailAlone) {
  // Q converged to 1e-7 but du/u still falling by 0.99 per iteration: the iteration is making
  // progress, so it is not a stall (it will meet the ordinary test).
  StallDetector d(1e-3, 50);
  for (int k = 0; k < 1000; ++k)
    ASSERT_FALSE(d.observe(36.3 * (1 + 1e-7 * std::sin(1.3 * k)), 1e-2 * std::pow(0.99, k)).has_value()) << k;
}

TEST(StallDetector, RefusesAFlatQWhileTheVelocityStillMovesBeyondTheTolerance) {
  // Q flat to 4e-5 but du/u around 1.5e-3: the field is still changing (measured: the compressible
  // model with the central face density at h = 0.5, which then diverges).
  StallDetector d(1e-3, 50);
  for (int k = 0; k < 1000; ++k)
    ASSERT_FALSE(d.observe(cycle_q(k, 15.4, 2e-5), 1.5e-3 + 3e-4 * std::sin(0.7 * k)).has_value()) << k;
}

TEST(StallDetector, NeverAcceptsWithToleranceZero) {
  StallDetector d(0.0, 50);
  for (int k = 0; k < 400; ++k) ASSERT_FALSE(d.observe(36.3, 1e-4).has_value());
}

}  // namespace
