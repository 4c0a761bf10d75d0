// Synthetic fields for the cell calibrations (tests/compare/test_cell_calibration.cpp): the mu(I)
// fields of synthetic_mu_of_I.hpp with velocity standard errors (the flowing selection needs
// them) and a packing fraction that follows a known Phi(I) with Gaussian noise of known size.
#pragma once

#include <random>

#include "compare/calibration/dilatancy_fit.hpp"
#include "compare/fields/derived_fields.hpp"
#include "synthetic_mu_of_I.hpp"

namespace silo::synthetic {

inline constexpr double kPhiMax = 0.82, kPhiMin = 0.60, kIPhi = 0.5, kPhiNoise = 0.004;
// The velocity's stderr: gammadot = c |x| >= 0.05 on the grid against stderr(gammadot) =
// kVelocityNoise (cell_errors.hpp, simple shear with equal stderr on vx and vy): every cell is
// resolved at k = 3.
inline constexpr double kVelocityNoise = 1e-3;

inline FieldSet cell_fields(unsigned seed = 7) {
  FieldSet fs = synthetic_fields(seed);
  for (const char* v : {"vx", "vy"}) fs.fields[v].stderr_value.assign(fs.grid.size(), kVelocityNoise);
  FieldSet derived = fs;
  add_derived_fields(derived);
  const auto& I = derived.at("inertial_number").value;
  std::mt19937 rng(seed + 1000);
  std::normal_distribution<double> noise(0, kPhiNoise);
  Field& phi = fs.fields["phi"];
  phi.stderr_value.assign(fs.grid.size(), kPhiNoise);
  for (std::size_t k = 0; k < fs.grid.size(); ++k)
    if (phi.value[k] > 0.5) phi.value[k] = dilatancy_phi(I[k], kPhiMax, kPhiMin, kIPhi) + noise(rng);
  return fs;
}

}  // namespace silo::synthetic
