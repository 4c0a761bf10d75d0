// The continuum's cell grid on a case's silo: one rule for the continuum's case validation
// (continuum/continuum_run.cpp) and the discharge calibration's search grid
// (compare/calibration/discharge_calibration.cpp).
#pragma once

#include <string>

#include "compare/case/case.hpp"

namespace silo {

// n = a / h when that is a whole number to 1e-9 (relative), else -1.
long cells_along(double a, double h);

// Why a grid of cell size h cannot carry the silo of c, or "" when it can: silo.width and
// silo.fill_height whole numbers of at least 2 cells, and silo.orifice / 2 of at least one (the
// orifice edges on cell faces).
std::string cell_grid_obstacle(const Case& c, double h);

}  // namespace silo
