// The common field type: named scalar fields on a uniform cell-centred grid over the silo.
// The DEM's coarse-graining grid and the continuum's resampled output both use it, so the two
// sides compare cell by cell. Layout: value(i, j) = data[j * nx + i], i along x, j along y.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace silo {

struct FieldGrid {
  std::size_t nx = 0, ny = 0;
  double x0 = 0, y0 = 0;  // lower-left corner of cell (0, 0) [d]
  double dx = 1, dy = 1;  // cell sides [d]

  std::size_t size() const { return nx * ny; }
  std::size_t index(std::size_t i, std::size_t j) const { return j * nx + i; }
  double x_centre(std::size_t i) const { return x0 + (static_cast<double>(i) + 0.5) * dx; }
  double y_centre(std::size_t j) const { return y0 + (static_cast<double>(j) + 0.5) * dy; }
};

struct Field {
  std::string unit;                      // e.g. "sqrt(g d)", "rho g d", "1"
  std::string description;
  std::vector<double> value;             // grid.size() entries; NaN where undefined (no data)
  std::vector<double> stderr_value;      // empty, or grid.size() standard errors over runs
};

struct FieldSet {
  FieldGrid grid;
  std::map<std::string, Field> fields;   // names as in docs/outputs.md (vx, vy, phi, sigma_xx, ...)

  const Field& at(const std::string& name) const;  // throws std::out_of_range naming the field
  bool has(const std::string& name) const { return fields.count(name) != 0; }
};

}  // namespace silo
