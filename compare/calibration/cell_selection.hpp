// The cells a calibration from the coarse-grained DEM fields uses (docs/physics.md section 12).
//
// derive_cell_fields recomputes, on one fields file's grid, the quantities every cell fit needs
// (derived_fields.hpp's definitions) with their standard errors (cell_errors.hpp), and marks
//   * candidates: the cells that pass the selection of calibration.hpp (CalibrationOptions:
//     packing > min_phi, P > min_pressure, I finite in [min_I, max_I], mu finite > 0, centre at
//     least wall_margin from the side walls and the base);
//   * flowing cells: candidates whose shear rate is resolved,
//         gammadot > k stderr(gammadot),   k = min_shear_significance,
//     with stderr(gammadot) propagated from vx_stderr, vy_stderr (cell_errors.hpp). Why k = 3 by
//     default: where the true shear rate is 0 and the two strain-rate components carry equal
//     Gaussian errors, gammadot / stderr(gammadot) is Rayleigh distributed, so an unresolved cell
//     passes with probability exp(-k^2 / 2): 13.5 % at k = 2, 1.1 % at k = 3, 0.03 % at k = 4; and
//     a flowing cell's I is then known to 1/k (33 % at k = 3) or better, the abscissa error the
//     fits neglect. k = 3 keeps the quasi-static cells out to about 1 % while keeping the slow
//     creeping cells whose shear the statistics resolve. A cell without a finite stderr(gammadot)
//     is never flowing.
#pragma once

#include <string>
#include <vector>

#include "compare/calibration/calibration.hpp"
#include "compare/fields/field_set.hpp"

namespace silo {

struct FlowingCellOptions {
  // The base selection; min_I = 0: the shear-rate significance, not an I floor, removes the
  // quasi-static cells.
  CalibrationOptions base{.min_phi = 0.5, .min_pressure = 0.5, .min_I = 0.0, .max_I = 1.0, .wall_margin = 1.5};
  double min_shear_significance = 3.0;  // k
};

// One fields file on its own grid, every array grid.size() long (NaN where undefined; the
// *_se arrays NaN where the inputs carry no stderr).
struct CellFields {
  std::string source;
  FieldGrid grid;
  std::vector<double> I, mu, mu_se, gammadot, gammadot_se, phi, phi_se, P, P_se;
  std::vector<char> candidate, flowing;
  std::size_t candidates = 0, flowing_cells = 0;
};

// Needs vx, vy, sigma_xx, sigma_xy, sigma_yy and phi (or density); `need_velocity_stderr` also
// vx_stderr and vy_stderr (the flowing selection needs them). A missing field is a CaseError
// naming `source` and the field (fields/<name>). Flowing cells are marked only when
// options.min_shear_significance is finite (a base selection without it: call with NaN).
CellFields derive_cell_fields(const FieldSet& fields, const std::string& source,
                              const FlowingCellOptions& options, bool need_velocity_stderr = true);

}  // namespace silo
