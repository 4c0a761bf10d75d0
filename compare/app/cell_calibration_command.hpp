// `siloflow calibrate DIR --model M [--target cells]` (cell_calibration_command.cpp): the cell
// calibration of one continuum model (compare/calibration/cell_calibration.hpp) from a result
// directory's DEM fields, or a sweep's points pooled, written to DIR/calibration/<M>/cells/.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "compare/calibration/calibration.hpp"

namespace siloapp {

struct CellCalibrationArgs {
  double min_shear_significance = 3.0;  // k of cell_selection.hpp
  const CLI::Option* significance = nullptr;
  const CLI::Option* min_I = nullptr;   // the shared --min-I: given or not
};

// Adds --min-shear-significance to `calibrate` (after add_calibration_options, whose --min-I it
// remembers: without it the cell calibration uses no I floor).
void add_cell_calibration_options(CLI::App* calibrate_cmd, CellCalibrationArgs& args);

// Whether the cell calibration is asked for (--model given); a CaseError naming the option for an
// unknown model, a target other than cells, or --target / --min-shear-significance without --model.
bool check_cell_calibration_args(const std::string& model, const std::string& target, const CellCalibrationArgs& args);

// Calibrates DIRS pooled and writes OUT_DIR/calibration/<model>/cells/; prints the parameters.
// Returns 0, or 1 with one line on stderr when a fit failed (the files are written, saying why).
int cmd_calibrate_cells(const std::vector<std::filesystem::path>& dirs, const std::filesystem::path& out_dir,
                        const std::string& model, const silo::CalibrationOptions& base,
                        const CellCalibrationArgs& args);

}  // namespace siloapp
