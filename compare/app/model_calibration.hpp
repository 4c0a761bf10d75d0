// The calibration `run --calibrated` and `sweep --calibrated` solve their calibrated continuum
// with (--target, --model): the old mu(I) cell fit into DIR/calibration/ (neither given), a
// model's cell calibration (DIR/calibration/<M>/cells/) or its discharge calibration
// (DIR/calibration/<M>/, over every point). Whatever the kind, the result is a set of case keys
// applied to each point's case, the same on every MPI rank.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "compare/app/commands.hpp"
#include "compare/case/case.hpp"

namespace siloapp {

// --target and --model on `cmd` (after add_calibration_options, whose --calibration-min-I it notes).
void add_calibration_choice_options(CLI::App* cmd, CalibrationChoice& c);

// A CaseError naming the option for --target or --model without --calibrated, --target cells
// without --model, or an unknown model; --model alone means --target cells.
void check_calibration_choice(CalibrationChoice& c, bool calibrated);

struct AppliedCalibration {
  std::string target, model, source;
  nlohmann::json parameters = nlohmann::json::object();  // case keys set on every point's case
  nlohmann::json note;                                    // rank 0: calibration.json or discharge.json
  bool ok = true;
  std::string message;  // why not ok, one line

  // What a calibrated solve was made with; a point whose continuum_calibrated/ records another is
  // solved again.
  nlohmann::json identity() const;
  // `c` with the parameters applied (CaseError when they do not fit the case).
  silo::Case applied_to(const silo::Case& c) const;
  // compare/summary.json's "rheology" of the calibrated comparison: source, target, model,
  // parameters, the mu(I) of `applied`, and the calibration's own file as "calibration".
  nlohmann::json summary_note(const silo::Case& applied) const;
};

// The old mu(I) fit (calibrate_on_rank0) in the same form.
AppliedCalibration legacy_calibration(const SharedCalibration& cal, const std::string& source);

// Makes the chosen (not legacy) calibration of DIR, a result directory or a sweep directory whose
// points are `point_dirs`, and writes it under DIR/calibration/<model>/. Collective under MPI. A
// calibration that cannot fit returns ok false with the reason; invalid input throws CaseError.
AppliedCalibration calibrate_as_chosen(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& point_dirs,
                                       const CalibrationChoice& choice, const silo::CalibrationOptions& cells,
                                       const Session& s);

}  // namespace siloapp
