#include "compare/app/result_summary.hpp"

#include <iostream>

#include "compare/calibration/verdict.hpp"
#include "compare/io/json_file.hpp"
#include "compare/side_by_side.hpp"
#include "continuum/rheology_curves.hpp"

namespace siloapp {

namespace fs = std::filesystem;

namespace {

// Why the calibrated comparison's values are null: its nulls under "calibrated.", for the
// summary's explain_nulls (the reasons compare_summaries gave are for paths without the prefix).
std::vector<silo::NullReason> calibrated_null_reasons(const nlohmann::json& dem, const nlohmann::json& side) {
  std::vector<silo::NullReason> reasons = silo::outlet_comparison_null_reasons(dem, side);
  for (auto& r : silo::comparison_null_reasons("the warnings of dem/summary.json",
                                               "the warnings of continuum_calibrated/summary.json", true))
    reasons.push_back(std::move(r));
  for (auto& r : reasons) r.pattern = "calibrated." + r.pattern;
  return reasons;
}

}  // namespace

nlohmann::json calibrated_comparison(const nlohmann::json& dem, const nlohmann::json& side,
                                     const nlohmann::json& rheology) {
  auto comparison = silo::compare_summaries(dem, side);
  comparison["rheology"] = rheology;
  comparison.erase("provenance");  // the summary's own is over it
  comparison.erase("warnings");    // explained again by the summary's, under their full paths
  return comparison;
}

VerdictLabels verdict_labels_of(const nlohmann::json& verdict) {
  VerdictLabels labels;
  for (const auto& r : verdict.value("runs", nlohmann::json::array()))
    labels[{r.value("kind", ""), r.value("model", "")}] = r.value("label", "");
  return labels;
}

void complete_result_summary(const fs::path& dir, nlohmann::json& comparison, const nlohmann::json& dem,
                             bool with_verdict, const VerdictLabels& labels) {
  std::vector<silo::NullReason> null_reasons = {{"rheology.calibration.*", "see the warnings of calibration/calibration.json"}};
  if (comparison.contains("calibrated")) {
    if (!comparison["calibrated"].contains("failed"))
      for (auto& r : calibrated_null_reasons(dem, silo::read_json_file(dir / "continuum_calibrated" / "summary.json")))
        null_reasons.push_back(std::move(r));
    null_reasons.push_back({"calibrated.rheology.calibration.*", "see the warnings of the calibration's own file "
                                                                 "(calibration/MODEL/discharge.json or cells/calibration.json)"});
  }
  if (with_verdict) {
    try {
      auto runs = silo::find_verdict_runs(dir, {dir});
      for (auto& r : runs)
        if (const auto l = labels.find({r.kind, r.model}); l != labels.end()) r.label = l->second;
      comparison["verdict"] = silo::summary_verdict(dir, {dir}, runs, silo::continuum::verdict_run_curves);
      for (auto& r : silo::verdict_null_reasons("verdict.")) null_reasons.push_back(std::move(r));
    } catch (const std::exception& e) {
      std::cerr << "warning: no verdict: " << e.what() << "\n";
    }
  }
  silo::explain_nulls(comparison, null_reasons);
}

}  // namespace siloapp
