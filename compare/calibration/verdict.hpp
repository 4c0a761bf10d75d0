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
// chi2 per term. Each run also gets its model's mu(I) and Phi(I) sampled by the model's own code
// (`curves`, through a VerdictCurves function the app passes in: silo_compare cannot link the
// continuum's rheology models), for the verdict's figure of the curves over the DEM's cells.
#pragma once

#include <filesystem>
#include <functional>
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
  // A calibration's keys held in every solve ({"rheology.I0": 0.22}: discharge.json "fixed", e.g.
  // the cell calibration's I0), which `parameters` (the free keys) do not list.
  nlohmann::json fixed = nlohmann::json::object();
};

// The model curves of a run: `case_file` (the first point's case.toml) with the run's parameters
// and fixed keys, its model's friction(I) and packing_fraction(I) as a JSON object
// ({"I": [...], "mu": [...], "phi": [...], ...}; continuum/rheology_curves.hpp). Throws when the
// model cannot be made; the verdict then writes null and the reason.
using VerdictCurves = std::function<nlohmann::json(const std::filesystem::path& case_file, const VerdictRun& run)>;

// The runs found in the point directories and DIR/calibration/ (see above).
std::vector<VerdictRun> find_verdict_runs(const std::filesystem::path& dir,
                                          const std::vector<std::filesystem::path>& point_dirs);

// The verdict object: {"criterion", "goal_definition", "runs": [...], "ranking": [labels],
// "warnings"} (explain_nulls with verdict_null_reasons(""); drop "warnings" when embedding it).
// `point_dirs` give the DEM side (dem/summary.json, case.toml). With `curves`, every run gets
// "curves" (null and "curves_error" when the sampling throws); without, "curves" is null.
nlohmann::json verdict_json(const std::vector<std::filesystem::path>& point_dirs, const std::vector<VerdictRun>& runs,
                            const VerdictCurves& curves = {});

// Why the verdict's values are null, for explain_nulls on a summary that holds the verdict under
// `prefix` ("verdict." in compare/summary.json; "" for the verdict alone).
std::vector<NullReason> verdict_null_reasons(const std::string& prefix);

// The `cell_consistency` of every DIR/calibration/MODEL/discharge.json (the cell calibration
// against the discharge calibration, calibration_consistency.hpp), each with its `model`, by model.
nlohmann::json calibration_consistency(const std::filesystem::path& dir);

// The verdict as a compare/summary.json holds it: verdict_json of `runs` with
// `calibration_consistency` of DIR, without its own "warnings" (the summary explains the nulls,
// under "verdict.": verdict_null_reasons).
nlohmann::json summary_verdict(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& point_dirs,
                               const std::vector<VerdictRun>& runs, const VerdictCurves& curves = {});

// Builds the verdict of DIR and writes it into DIR/compare/summary.json under "verdict" (the file
// created when absent, atomically), with `calibration_consistency` above. Returns the verdict.
nlohmann::json write_verdict(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& point_dirs,
                             const VerdictCurves& curves = {});

}  // namespace silo
