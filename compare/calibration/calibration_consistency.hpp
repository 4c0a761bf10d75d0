// The cell calibration of a model against its discharge calibration (issue 10 item 2;
// docs/physics.md section 13): both fit the same DEM, one to its flowing cells (mu(I), Phi(I), the
// fluidity's A), the other to its discharge. Where they agree, one parameter set describes both the
// DEM's local rheology and its discharge, and the model is consistent with the DEM; where not, the
// difference says by how much.
//
// Per free parameter of the discharge fit that the cell calibration also gives:
//     z = (p_discharge - p_cells) / sqrt(s_discharge^2 + s_cells^2),
// the two errors taken as independent (they come from different observables of the same runs; their
// correlation is not known, so |z| is a guide rather than a test), consistent when |z| <= 2.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>


namespace silo {

// `cells`: the cell calibration's calibration.json (null when there is none); `cells_file` its path
// (for the output); `discharge`: the discharge calibration as discharge.json holds it (its
// `parameters` with value and stderr, `fixed`, `status`, `message`). Returns discharge.json's
// `cell_consistency`: `status` ("consistent", "inconsistent", "cell_calibration_failed" (compared
// all the same, its message in `reason`), or "not_compared" with `reason`), `criterion`,
// `cell_calibration`, `largest_abs_z`, `parameters` (per key: cells, cells_stderr, discharge,
// discharge_stderr, difference, relative_difference, z, consistent), `held` (keys held at the
// cell values: equal by construction).
nlohmann::json cell_discharge_consistency(const nlohmann::json& cells, const std::filesystem::path& cells_file,
                                          const nlohmann::json& discharge);

// The same with the cell calibration read from MODEL_DIR/cells/calibration.json (absent: none; a
// damaged file: not_compared, its error the reason).
nlohmann::json cell_consistency_of(const std::filesystem::path& model_dir, const nlohmann::json& discharge);

}  // namespace silo
