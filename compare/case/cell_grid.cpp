#include "compare/case/cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace silo {

long cells_along(double a, double h) {
  const double n = a / h;
  const double r = std::round(n);
  return std::abs(n - r) <= 1e-9 * std::max(1.0, r) ? static_cast<long>(r) : -1;
}

std::string cell_grid_obstacle(const Case& c, double h) {
  if (cells_along(c.silo.width, h) < 2) return "must divide silo.width into at least 2 cells";
  if (cells_along(c.silo.fill_height, h) < 2) return "must divide silo.fill_height into at least 2 cells";
  if (c.silo.orifice > 0 && cells_along(0.5 * c.silo.orifice, h) < 1)
    return "must divide silo.orifice / 2 (the orifice edges lie on cell faces)";
  return "";
}

}  // namespace silo
