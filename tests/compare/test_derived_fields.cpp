// Derived fields on analytic velocity and stress fields; conservative resampling; profiles.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "compare/fields/derived_fields.hpp"

namespace silo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

FieldSet velocity_set(const FieldGrid& g, const std::function<double(double, double)>& vx,
                      const std::function<double(double, double)>& vy) {
  FieldSet s;
  s.grid = g;
  Field fx{"sqrt(g d)", "", std::vector<double>(g.size()), {}};
  Field fy{"sqrt(g d)", "", std::vector<double>(g.size()), {}};
  for (std::size_t j = 0; j < g.ny; ++j) {
    for (std::size_t i = 0; i < g.nx; ++i) {
      fx.value[g.index(i, j)] = vx(g.x_centre(i), g.y_centre(j));
      fy.value[g.index(i, j)] = vy(g.x_centre(i), g.y_centre(j));
    }
  }
  s.fields["vx"] = fx;
  s.fields["vy"] = fy;
  return s;
}

const FieldGrid kGrid{12, 9, -6.0, 0.0, 1.0, 0.75};

TEST(DerivedFields, SimpleShearGivesShearRateA) {
  const double a = 0.37;
  FieldSet s = velocity_set(kGrid, [&](double, double y) { return a * y; },
                            [](double, double) { return 0.0; });
  add_derived_fields(s);
  for (double v : s.at("shear_rate").value) EXPECT_NEAR(v, a, 1e-12);
  for (double v : s.at("dvy_dy").value) EXPECT_NEAR(v, 0.0, 1e-12);
  EXPECT_FALSE(s.has("pressure"));  // no stress fields, nothing stress-derived
}

TEST(DerivedFields, GivenVelocityGradientFieldsAreUsedAndKept) {
  // A smooth coarse-graining kernel supplies the four gradient fields (its own derivative): they
  // replace the differences of vx, vy (here a shear the cells' differences would give as 0.37)
  // and dvy_dy keeps its values and standard error.
  FieldSet s = velocity_set(kGrid, [](double, double y) { return 0.37 * y; }, [](double, double) { return 0.0; });
  const std::size_t n = kGrid.size();
  s.fields["dvx_dx"] = Field{"sqrt(g/d)", "", std::vector<double>(n, 0.0), {}};
  s.fields["dvx_dy"] = Field{"sqrt(g/d)", "", std::vector<double>(n, 0.2), {}};
  s.fields["dvy_dx"] = Field{"sqrt(g/d)", "", std::vector<double>(n, 0.0), {}};
  s.fields["dvy_dy"] = Field{"sqrt(g/d)", "kernel", std::vector<double>(n, -0.05), std::vector<double>(n, 0.01)};
  ASSERT_TRUE(has_velocity_gradient_fields(s));
  add_derived_fields(s);
  // D_xx = 0, D_yy = -0.05, D_xy = 0.1: gammadot = 2 sqrt(0.025^2 + 0.1^2).
  for (double v : s.at("shear_rate").value) EXPECT_NEAR(v, 2 * std::hypot(0.025, 0.1), 1e-15);
  EXPECT_EQ(s.at("dvy_dy").description, "kernel");
  EXPECT_EQ(s.at("dvy_dy").stderr_value.size(), n);
  for (double v : s.at("dvy_dy").value) EXPECT_EQ(v, -0.05);
  // Without all four, the differences of vx and vy again.
  s.fields.erase("dvy_dx");
  add_derived_fields(s);
  for (double v : s.at("shear_rate").value) EXPECT_NEAR(v, 0.37, 1e-12);
  for (double v : s.at("dvy_dy").value) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(DerivedFields, PureExtension) {
  const double e = 0.2;  // v = (e x, -e y): D = diag(e, -e), G = D, gammadot = 2 |e|
  FieldSet s = velocity_set(kGrid, [&](double x, double) { return e * x; },
                            [&](double, double y) { return -e * y; });
  add_derived_fields(s);
  for (double v : s.at("shear_rate").value) EXPECT_NEAR(v, 2 * e, 1e-12);
  for (double v : s.at("dvy_dy").value) EXPECT_NEAR(v, -e, 1e-12);
}

TEST(DerivedFields, LinearFieldsAreExactEvenNextToHoles) {
  // v = (a + b x + c y, d + f x + h y): a general linear field, with NaN holes.
  const double b = 0.3, c = -0.7, f = 1.1, h = -0.4;
  FieldSet s = velocity_set(kGrid, [&](double x, double y) { return 2 + b * x + c * y; },
                            [&](double x, double y) { return -1 + f * x + h * y; });
  const std::size_t hole = kGrid.index(5, 4);
  s.fields["vx"].value[hole] = kNaN;
  s.fields["vy"].value[hole] = kNaN;
  s.fields["vy"].value[kGrid.index(0, 2)] = kNaN;
  const VelocityGradient grad = velocity_gradient(s);
  const StrainRate d = strain_rate(grad);
  const auto gammadot = shear_rate(d);
  // G_xx = (b - h)/2, G_xy = (c + f)/2: gammadot = 2 sqrt(G_xx^2 + G_xy^2)
  const double expected = 2 * std::hypot(0.5 * (b - h), 0.5 * (c + f));
  for (std::size_t k = 0; k < kGrid.size(); ++k) {
    if (k == hole) {
      EXPECT_TRUE(std::isnan(grad.dvx_dx[k]));
      EXPECT_TRUE(std::isnan(gammadot[k]));
      continue;
    }
    EXPECT_NEAR(grad.dvx_dx[k], b, 1e-12) << k;
    EXPECT_NEAR(grad.dvx_dy[k], c, 1e-12) << k;
    if (k == kGrid.index(0, 2)) continue;
    EXPECT_NEAR(grad.dvy_dx[k], f, 1e-12) << k;
    EXPECT_NEAR(grad.dvy_dy[k], h, 1e-12) << k;
    EXPECT_NEAR(gammadot[k], expected, 1e-12) << k;
  }
}

TEST(DerivedFields, StressDerivedFields) {
  EXPECT_DOUBLE_EQ(mean_pressure(3, 1), 2);
  EXPECT_DOUBLE_EQ(deviatoric_stress_norm(3, 1, 1), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(effective_friction(3, 1, 1), std::sqrt(2.0) / 2);
  EXPECT_DOUBLE_EQ(effective_friction(2, 0.5, 2), 0.25);  // simple shear: |sigma_xy| / P
  EXPECT_TRUE(std::isnan(effective_friction(-1, 0.1, 0.5)));
  EXPECT_TRUE(std::isnan(inertial_number(1, 0)));
  EXPECT_DOUBLE_EQ(inertial_number(0.5, 4), 0.25);

  const double a = 0.5;
  FieldSet s = velocity_set(kGrid, [&](double, double y) { return a * y; },
                            [](double, double) { return 0.0; });
  s.fields["sigma_xx"] = Field{"rho g d", "", std::vector<double>(kGrid.size(), 4.0), {}};
  s.fields["sigma_yy"] = Field{"rho g d", "", std::vector<double>(kGrid.size(), 4.0), {}};
  s.fields["sigma_xy"] = Field{"rho g d", "", std::vector<double>(kGrid.size(), 1.0), {}};
  s.fields["sigma_yy"].value[3] = -4.0;  // P = 0 there
  add_derived_fields(s);
  for (std::size_t k = 0; k < kGrid.size(); ++k) {
    if (k == 3) {
      EXPECT_TRUE(std::isnan(s.at("inertial_number").value[k]));
      EXPECT_TRUE(std::isnan(s.at("mu_effective").value[k]));
      EXPECT_TRUE(std::isnan(s.at("gammadot_over_mu").value[k]));
      continue;
    }
    EXPECT_DOUBLE_EQ(s.at("pressure").value[k], 4.0);
    EXPECT_NEAR(s.at("inertial_number").value[k], a / 2, 1e-12);
    EXPECT_DOUBLE_EQ(s.at("mu_effective").value[k], 0.25);
    // The fluidity g = gammadot / mu = 0.5 / 0.25.
    EXPECT_NEAR(s.at("gammadot_over_mu").value[k], 2.0, 1e-12);
  }
  EXPECT_EQ(s.at("gammadot_over_mu").unit, "sqrt(g/d)");
  EXPECT_DOUBLE_EQ(granular_fluidity(0.3, 0.6), 0.5);
  EXPECT_TRUE(std::isnan(granular_fluidity(0.3, 0.0)));
  EXPECT_TRUE(std::isnan(granular_fluidity(0.3, kNaN)));
  // Only velocities: no mu, so no fluidity.
  FieldSet v = velocity_set(kGrid, [&](double, double y) { return a * y; }, [](double, double) { return 0.0; });
  add_derived_fields(v);
  EXPECT_FALSE(v.has("gammadot_over_mu"));
}

double integral(const FieldSet& s, const std::string& name) {
  double sum = 0;
  for (double v : s.at(name).value) sum += v * s.grid.dx * s.grid.dy;
  return sum;
}

TEST(Resample, PreservesIntegralsOnTheSameDomain) {
  FieldSet src;
  src.grid = FieldGrid{40, 60, -20.0, 0.0, 1.0, 1.0};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 3);
  Field f{"1", "", {}, {}};
  for (std::size_t k = 0; k < src.grid.size(); ++k) f.value.push_back(u(rng));
  src.fields["q"] = f;
  const double total = integral(src, "q");

  for (const FieldGrid& target : {FieldGrid{17, 23, -20.0, 0.0, 40.0 / 17, 60.0 / 23},
                                  FieldGrid{80, 120, -20.0, 0.0, 0.5, 0.5},
                                  FieldGrid{13, 7, -20.0, 0.0, 40.0 / 13, 60.0 / 7}}) {
    const FieldSet out = resample_to_grid(src, target);
    EXPECT_NEAR(integral(out, "q"), total, 1e-12 * std::abs(total));
  }
  // Identity onto the same grid, and exact block averages onto a 2x coarser one.
  const FieldSet same = resample_to_grid(src, src.grid);
  for (std::size_t k = 0; k < src.grid.size(); ++k) {
    EXPECT_NEAR(same.at("q").value[k], f.value[k], 1e-14);
  }
  const FieldSet coarse = resample_to_grid(src, FieldGrid{20, 30, -20.0, 0.0, 2.0, 2.0});
  const auto& g = src.grid;
  for (std::size_t j = 0; j < 30; ++j) {
    for (std::size_t i = 0; i < 20; ++i) {
      const double mean = 0.25 * (f.value[g.index(2 * i, 2 * j)] + f.value[g.index(2 * i + 1, 2 * j)] +
                                  f.value[g.index(2 * i, 2 * j + 1)] +
                                  f.value[g.index(2 * i + 1, 2 * j + 1)]);
      EXPECT_NEAR(coarse.at("q").value[coarse.grid.index(i, j)], mean, 1e-14);
    }
  }
}

TEST(Resample, IgnoresNaNAndAveragesWhatIsCovered) {
  FieldSet src;
  src.grid = FieldGrid{4, 2, 0.0, 0.0, 1.0, 1.0};
  src.fields["q"] = Field{"1", "", {1, 2, kNaN, kNaN, 3, 4, kNaN, kNaN}, {}};
  const FieldSet out = resample_to_grid(src, FieldGrid{2, 1, 0.0, 0.0, 2.0, 2.0});
  EXPECT_DOUBLE_EQ(out.at("q").value[0], 2.5);  // mean of 1, 2, 3, 4
  EXPECT_TRUE(std::isnan(out.at("q").value[1]));  // only NaN underneath
  // A target cell half outside the source is the average of its covered half.
  const FieldSet shifted = resample_to_grid(src, FieldGrid{1, 1, -1.0, 0.0, 2.0, 2.0});
  EXPECT_DOUBLE_EQ(shifted.at("q").value[0], 2.0);  // cells (0,0) = 1 and (0,1) = 3
}

TEST(Profiles, ColumnAndRow) {
  FieldSet s = velocity_set(kGrid, [](double x, double y) { return 100 * x + y; },
                            [](double, double) { return 0.0; });
  const auto col = column_profile(s, "vx", 0.2);  // column with centre 0.5
  ASSERT_EQ(col.size(), kGrid.ny);
  for (std::size_t j = 0; j < kGrid.ny; ++j) EXPECT_DOUBLE_EQ(col[j], 50 + kGrid.y_centre(j));
  const auto row = row_profile(s, "vx", 0.8);  // row with centre 1.125
  ASSERT_EQ(row.size(), kGrid.nx);
  for (std::size_t i = 0; i < kGrid.nx; ++i) EXPECT_DOUBLE_EQ(row[i], 100 * kGrid.x_centre(i) + 1.125);
  EXPECT_EQ(column_index(kGrid, 6.0), kGrid.nx - 1);  // the upper edge belongs to the last cell
  EXPECT_THROW(column_profile(s, "vx", 7.0), std::out_of_range);
  EXPECT_THROW(row_profile(s, "nope", 1.0), std::out_of_range);
}

}  // namespace
}  // namespace silo
