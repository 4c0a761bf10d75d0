// compare/summary.json of one result directory DIR, as `run` writes it and `reanalyse` rewrites
// it: the DEM against DIR/continuum/ (compare_summaries) with its "rheology" note, "calibrated"
// (the DEM against DIR/continuum_calibrated/, from run --calibrated --target/--model), the
// verdict over DIR's continua (docs/physics.md section 14), and a reason for every null. The
// numbers come from the sides' summaries and DIR/calibration/; the notes (which rheology, which
// calibration, a run's label) from the command, which alone knows them.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/io/null_warnings.hpp"

namespace siloapp {

// compare/summary.json's "calibrated" part: the DEM's summary against the calibrated continuum's
// (`side`, DIR/continuum_calibrated/summary.json), under `rheology`, the calibration's note.
nlohmann::json calibrated_comparison(const nlohmann::json& dem, const nlohmann::json& side,
                                     const nlohmann::json& rheology);

// Labels of verdict runs, by (kind, model), in place of find_verdict_runs' own: a name the files
// do not give (plain run --calibrated solved DIR/continuum with the cell-calibrated mu(I)).
using VerdictLabels = std::map<std::pair<std::string, std::string>, std::string>;

// The labels of the runs of an earlier verdict (compare/summary.json's "verdict"), for rewriting it.
VerdictLabels verdict_labels_of(const nlohmann::json& verdict);

// Completes `comparison` (compare_summaries of DIR's DEM summary `dem` and DIR/continuum's, with
// "rheology" and, when made, "calibrated") into compare/summary.json: with_verdict adds the
// verdict over DIR's runs (`labels` renaming them; a warning on stderr when it cannot be made),
// then every null gets its reason (explain_nulls).
void complete_result_summary(const std::filesystem::path& dir, nlohmann::json& comparison, const nlohmann::json& dem,
                             bool with_verdict, const VerdictLabels& labels = {});

}  // namespace siloapp
