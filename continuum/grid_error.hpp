// The discretisation error of the continuum's summary numbers from a second solve on a grid of
// twice the cell size (docs/continuum-numerics.md section "Discretisation error"). For each of
// m_f, y_t0, sigma_yy at y_t0 and the base mean, summary.json's "grid_error" object carries the
// coarse value, the difference q(h) - q(2h) and the estimate |q(h) - q(2h)| (Richardson's estimate
// of the error of q(h) for an assumed order 1; conservative for the second-order fields too).
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"
#include "compare/side_by_side.hpp"

namespace silo::continuum {

// "" when the case can be solved at twice its cell size (2h divides silo.width, silo.fill_height
// and silo.orifice / 2, each into at least the cells validate() asks for), else why not, naming
// the key that prevents it.
std::string coarse_grid_obstacle(const Case& c);

// The case at twice the cell size, with continuum.grid_error off (no recursion).
Case coarse_grid_case(const Case& c);

// Where the coarse grid does not exist because the orifice edges fall inside its cells (D / 2 not
// a multiple of 2h, e.g. D = 9 at h = 0.5): the case at 2h with the orifice rounded to the nearest
// width the 2h grid allows, D' = 4h round(D / 4h), as a starting state for the steady solver only
// (grid sequencing; never for the error estimate). Empty if that case is not valid either.
std::optional<Case> starting_case(const Case& c);

// summary.json's "grid_error" object from the fine and the coarse summaries.
nlohmann::json grid_error_from(const nlohmann::json& fine, const nlohmann::json& coarse);

// summary.json's "grid_error" object when there is no estimate: every quantity null, with the reason.
nlohmann::json grid_error_unavailable(const std::string& reason);

}  // namespace silo::continuum
