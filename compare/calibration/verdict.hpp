// The verdict (issue 10 item 3; docs/physics.md section 13): every continuum model run of a
// result or sweep directory against the DEM, on the same footing, and the runs ranked.
//
// The runs found in DIR:
//   * "case": each point's continuum/ (the case's [rheology]: the literature parameters);
//   * "sweep calibrated": each point's continuum_calibrated/ (sweep --calibrated, run --calibrated);
//   * per DIR/calibration/<model>/discharge.json with parameters: its start (when it started from the
//     model's cell calibration or a file: "cells") and its final solves ("discharge").
// For each run: per point m_f, y_t0, sigma_yy at y_t0 and the mean base stress as
// compare_quantity (agreement: |continuum - DEM| <= 2 sqrt(stderr_DEM^2 + e_cont^2), e_cont the
// continuum's discretisation error |q(h) - q(2h)|, for a calibration's final solves the one of its
// start); C', k, K_base and K_t from the sweep's own fits (sweep_fits, sweep_comparison) with the
// run as the continuum side; chi2 = sum ((continuum - DEM) / combined error)^2 over the per-point
// quantities with a finite combined error, chi2 of m_f alone, and the goal: m_f within 3 %
// of the DEM's at every point, y_t0 within 2 d, K_base and K_t within 15 %. Runs are ranked by
// chi2 per term.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/io/null_warnings.hpp"

namespace silo {

// The quantities tabulated per point, by their summary keys.
const std::vector<std::string>& verdict_quantities();

// One continuum run over the points: per point a summary-like object (the keys of
// verdict_quantities, bulk_density, and grid_error.quantities.KEY.error), null where the run has
// no solve of that point.
struct VerdictRun {
  std::string label, model, kind;  // kind: case, sweep_calibrated, cells, discharge
  nlohmann::json parameters;       // the rheology the run used
  std::string source;              // where it was read
  std::vector<nlohmann::json> point_summaries;
};

// The runs found in the point directories and DIR/calibration/ (see above).
std::vector<VerdictRun> find_verdict_runs(const std::filesystem::path& dir,
                                          const std::vector<std::filesystem::path>& point_dirs);

// The verdict object: {"criterion", "goal_definition", "runs": [...], "ranking": [labels],
// "warnings"} (explain_nulls with verdict_null_reasons(""); drop "warnings" when embedding it).
// `point_dirs` give the DEM side (dem/summary.json, case.toml).
nlohmann::json verdict_json(const std::vector<std::filesystem::path>& point_dirs, const std::vector<VerdictRun>& runs);

// Why the verdict's values are null, for explain_nulls on a summary that holds the verdict under
// `prefix` ("verdict." in compare/summary.json; "" for the verdict alone).
std::vector<NullReason> verdict_null_reasons(const std::string& prefix);

// The `cell_consistency` of every DIR/calibration/MODEL/discharge.json (the cell calibration
// against the discharge calibration, calibration_consistency.hpp), each with its `model`, by model.
nlohmann::json calibration_consistency(const std::filesystem::path& dir);

// Builds the verdict of DIR and writes it into DIR/compare/summary.json under "verdict" (the file
// created when absent, atomically), with `calibration_consistency` above. Returns the verdict.
nlohmann::json write_verdict(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& point_dirs);

}  // namespace silo
