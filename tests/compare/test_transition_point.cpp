// Transition point on synthetic fields with a known crossing, and the sampling helpers.
#include <gtest/gtest.h>

#include <cmath>

#include "compare/fields/derived_fields.hpp"
#include "compare/fields/transition_point.hpp"

namespace silo {
namespace {

// v_y = -A(x) exp(-y / L), A(x) = A0 exp(x / 20): |dv_y/dy| = (A/L) exp(-y/L) = c at
// y = L ln(A / (L c)) = L ln(A0 / (L c)) + L x / 20, linear in x.
constexpr double kA0 = 5, kL = 10, kC = 0.01, kD = 14;
double amplitude(double x) { return kA0 * std::exp(x / 20); }
double crossing(double x) { return kL * std::log(amplitude(x) / (kL * kC)); }

FieldSet exponential_flow(const FieldGrid& g, bool analytic_gradient) {
  FieldSet s;
  s.grid = g;
  Field vy{"sqrt(g d)", "", std::vector<double>(g.size()), {}};
  Field grad{"sqrt(g/d)", "", std::vector<double>(g.size()), {}};
  Field syy{"rho g d", "", std::vector<double>(g.size()), {}};
  for (std::size_t j = 0; j < g.ny; ++j) {
    for (std::size_t i = 0; i < g.nx; ++i) {
      const double x = g.x_centre(i), y = g.y_centre(j);
      vy.value[g.index(i, j)] = -amplitude(x) * std::exp(-y / kL);
      grad.value[g.index(i, j)] = amplitude(x) / kL * std::exp(-y / kL);
      syy.value[g.index(i, j)] = 2 + 0.8 * (60 - y) + 0.1 * x;
    }
  }
  s.fields["vy"] = vy;
  s.fields["sigma_yy"] = syy;
  if (analytic_gradient) s.fields["dvy_dy"] = grad;
  return s;
}

const FieldGrid kEven{40, 120, -20.0, 0.0, 1.0, 0.5};  // no column centred on x = 0
const FieldGrid kOdd{41, 120, -20.5, 0.0, 1.0, 0.5};   // column 20 centred on x = 0

TEST(TransitionPoint, FindsTheExponentialCrossingFromVelocity) {
  const FieldSet s = exponential_flow(kEven, false);  // gradient by central differences
  const TransitionPoint tp = find_transition_point(s, kD, kC);
  ASSERT_EQ(tp.x.size(), 14u);  // centres -6.5 ... 6.5
  EXPECT_DOUBLE_EQ(tp.x.front(), -6.5);
  for (std::size_t k = 0; k < tp.x.size(); ++k) {
    EXPECT_NEAR(tp.y_t[k], crossing(tp.x[k]), 0.02) << tp.x[k];
  }
  EXPECT_NEAR(tp.y_t0, crossing(0), 0.02);
  EXPECT_NEAR(tp.y_t0, 10 * std::log(50.0), 0.02);
}

TEST(TransitionPoint, InterpolationErrorOnlyWithTheExactGradient) {
  for (const FieldGrid& g : {kEven, kOdd}) {
    const FieldSet s = exponential_flow(g, true);
    const TransitionPoint tp = find_transition_point(s, kD, kC);
    for (std::size_t k = 0; k < tp.x.size(); ++k) EXPECT_NEAR(tp.y_t[k], crossing(tp.x[k]), 5e-3);
    EXPECT_NEAR(tp.y_t0, crossing(0), 5e-3);
  }
  // On the odd grid y_t0 is the centred column's own value.
  const FieldSet s = exponential_flow(kOdd, true);
  const TransitionPoint tp = find_transition_point(s, kD, kC);
  ASSERT_EQ(tp.x.size(), 13u);  // centres -6 ... 6
  EXPECT_DOUBLE_EQ(tp.y_t0, tp.y_t[6]);
}

TEST(TransitionPoint, FastCellsAboveTheGradientRegionAreNotACrossing) {
  FieldSet s = exponential_flow(kEven, true);
  const double reference = find_transition_point(s, kD, kC).y_t0;
  auto& g = s.fields["dvy_dy"].value;
  // A "free surface" band (the top 6 rows) and isolated noise spikes in the plug, every 7th row
  // of every column above y = 40, all above the critical value: the gradient region that starts
  // at the outlet still ends at the same height.
  for (std::size_t j = 0; j < kEven.ny; ++j) {
    for (std::size_t i = 0; i < kEven.nx; ++i) {
      if (j >= kEven.ny - 6 || (kEven.y_centre(j) > 40 && j % 7 == 0)) g[kEven.index(i, j)] = 1.0;
    }
  }
  EXPECT_DOUBLE_EQ(find_transition_point(s, kD, kC).y_t0, reference);
  // y_max below the crossing: none is found.
  EXPECT_TRUE(std::isnan(find_transition_point(s, kD, kC, 20.0).y_t0));
  // No gradient region at the outlet (the outlet cells are below the critical value): NaN.
  EXPECT_TRUE(std::isnan(find_transition_point(s, kD, 10.0).y_t0));
  // A NaN cell inside the gradient region is skipped, not taken for a crossing.
  FieldSet t = exponential_flow(kEven, true);
  for (std::size_t i = 0; i < kEven.nx; ++i) t.fields["dvy_dy"].value[kEven.index(i, 10)] = std::nan("");
  EXPECT_DOUBLE_EQ(find_transition_point(t, kD, kC).y_t0, reference);
}

// Delta method: with an independent stderr e on every cell's gradient, a column's crossing at
// the fraction w between the centres of cells b (below) and a (above) moves by
// sqrt((1 - w)^2 + w^2) e / |dg/dy|, with |dg/dy| = g / L = c / L at the crossing; the two axis
// columns of the even grid (x = -0.5, 0.5) average. 3 %: the slope of the exponential changes
// by 5 % over a cell (0.5 d, L = 10) and the interpolated crossing is 5e-3 d off (above).
double column_error(double x, const FieldGrid& g, double e) {
  const double y = crossing(x), u = (y - g.y_centre(0)) / g.dy, w = u - std::floor(u);
  return std::sqrt((1 - w) * (1 - w) + w * w) * e * kL / kC;
}

TEST(TransitionPoint, DeltaMethodErrorOfTheAxisValue) {
  const double e = 1e-4;
  FieldSet odd = exponential_flow(kOdd, true);
  odd.fields["dvy_dy"].stderr_value.assign(kOdd.size(), e);
  const double centred = column_error(0.0, kOdd, e);
  EXPECT_NEAR(transition_axis_stderr(odd, kC), centred, 0.03 * centred);
  FieldSet even = exponential_flow(kEven, true);
  even.fields["dvy_dy"].stderr_value.assign(kEven.size(), e);
  const double averaged = 0.5 * std::hypot(column_error(-0.5, kEven, e), column_error(0.5, kEven, e));
  EXPECT_NEAR(transition_axis_stderr(even, kC), averaged, 0.03 * averaged);
  // Without a stderr field, or without a crossing: NaN.
  EXPECT_TRUE(std::isnan(transition_axis_stderr(exponential_flow(kEven, true), kC)));
  EXPECT_TRUE(std::isnan(transition_axis_stderr(even, 10.0)));
}

TEST(TransitionPoint, SamplesAtTheTransitionAndTheOutlet) {
  const FieldSet s = exponential_flow(kEven, true);
  const TransitionPoint tp = find_transition_point(s, kD, kC);
  // sigma_yy is linear in x and y, so linear sampling is exact.
  EXPECT_NEAR(sample_at_transition_axis(s, "sigma_yy", tp), 2 + 0.8 * (60 - tp.y_t0), 1e-12);
  const auto along = sample_along_transition(s, "sigma_yy", tp);
  for (std::size_t k = 0; k < tp.x.size(); ++k) {
    EXPECT_NEAR(along[k], 2 + 0.8 * (60 - tp.y_t[k]) + 0.1 * tp.x[k], 1e-12);
  }
  // v_y at the transition: -A exp(-y_t/L) = -L c at the exact crossing.
  EXPECT_NEAR(sample_at_transition_axis(s, "vy", tp), -kL * kC, 2e-3);
  // Outlet: the row just above y = 0, on the axis (mean of the columns at x = -0.5, 0.5).
  EXPECT_EQ(outlet_row(kEven), 0u);
  const double expected =
      -0.5 * (amplitude(-0.5) + amplitude(0.5)) * std::exp(-kEven.y_centre(0) / kL);
  EXPECT_NEAR(outlet_value(s, "vy"), expected, 1e-12);
  EXPECT_EQ(outlet_row(FieldGrid{4, 10, -2.0, -2.0, 1.0, 1.0}), 2u);
  EXPECT_EQ(outlet_row(FieldGrid{4, 10, -2.0, -1.25, 1.0, 0.5}), 3u);
  // Outside the grid or a missing field.
  EXPECT_TRUE(std::isnan(sample_on_axis(s, "vy", 61.0)));
  EXPECT_THROW(sample_on_axis(s, "nope", 1.0), std::out_of_range);
}

}  // namespace
}  // namespace silo
