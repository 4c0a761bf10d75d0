// Synthetic coarse-grained fields whose cells follow a known mu(I) law with Gaussian noise of
// known size (given as the sigma_xy stderr field), shared by the calibration tests and the
// `sweep --calibrated` test.
#pragma once

#include <random>
#include <vector>

#include "compare/fields/derived_fields.hpp"
#include "compare/fields/field_set.hpp"
#include "compare/fits/fits.hpp"

namespace silo::synthetic {

inline constexpr double kMuS = 0.35, kMu2 = 0.65, kI0 = 0.3, kNoise = 0.005;

inline Field field(const FieldGrid& g, double v = 0) { return Field{"", "", std::vector<double>(g.size(), v), {}}; }

// W = 40, H = 50, cells of 1 d. v_y = -c x^2 / 2 gives gammadot = c |x| exactly (central
// differences are exact for quadratics); P = 1 + 0.8 (H - y); sigma_xx = sigma_yy = P, so
// |dev sigma| = |sigma_xy| and sigma_xy = mu P with mu = mu(I) + noise. The top five rows are
// dilute (phi = 0.1) and the wall columns carry mu = 5: both must be left out.
inline FieldSet synthetic_fields(unsigned seed = 7) {
  FieldSet fs;
  fs.grid = FieldGrid{40, 50, -20, 0, 1, 1};
  const FieldGrid& g = fs.grid;
  const double c = 0.1;
  fs.fields["vx"] = field(g);
  fs.fields["vy"] = field(g);
  fs.fields["sigma_xx"] = field(g);
  fs.fields["sigma_yy"] = field(g);
  fs.fields["sigma_xy"] = field(g);
  fs.fields["phi"] = field(g, 0.8);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const double x = g.x_centre(i), y = g.y_centre(j), P = 1 + 0.8 * (50 - y);
      fs.fields["vy"].value[k] = -0.5 * c * x * x;
      fs.fields["sigma_xx"].value[k] = P;
      fs.fields["sigma_yy"].value[k] = P;
      if (j >= 45) fs.fields["phi"].value[k] = 0.1;
    }
  FieldSet derived = fs;
  add_derived_fields(derived);
  const auto& I = derived.at("inertial_number").value;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, kNoise);
  Field& sxy = fs.fields["sigma_xy"];
  sxy.stderr_value.assign(g.size(), 0);
  fs.fields["sigma_xx"].stderr_value.assign(g.size(), 0);
  fs.fields["sigma_yy"].stderr_value.assign(g.size(), 0);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const double P = fs.fields["sigma_yy"].value[k];
      const bool junk = i == 0 || i + 1 == g.nx || j == 0 || j >= 45;
      const double mu = junk ? 5.0 : mu_of_I(I[k], kMuS, kMu2, kI0) + noise(rng);
      sxy.value[k] = mu * P;
      sxy.stderr_value[k] = kNoise * P;  // stderr(mu) = stderr(sigma_xy) / P here
    }
  return fs;
}

}  // namespace silo::synthetic
