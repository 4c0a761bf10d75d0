// The cell calibration on the command line; the fits are compare/calibration/cell_calibration.*.
#include "compare/app/cell_calibration_command.hpp"

#include <algorithm>
#include <iostream>

#include "compare/calibration/cell_calibration.hpp"
#include "compare/case/case_file.hpp"

namespace siloapp {

void add_cell_calibration_options(CLI::App* calibrate_cmd, CellCalibrationArgs& a) {
  a.significance = calibrate_cmd
      ->add_option("--min-shear-significance", a.min_shear_significance,
                   "with --model: flowing cells have gammadot above this many standard errors (and "
                   "--min-I applies only when given)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  a.min_I = calibrate_cmd->get_option("--min-I");
}

bool check_cell_calibration_args(const std::string& model, const std::string& target, const CellCalibrationArgs& a) {
  if (model.empty()) {
    if (!target.empty())
      throw silo::CaseError("command line", "--target", "needs --model (the model to calibrate)");
    if (a.significance && a.significance->count() > 0)
      throw silo::CaseError("command line", "--min-shear-significance", "needs --model (the cell calibration)");
    return false;
  }
  const auto& models = silo::cell_calibration_models();
  if (std::find(models.begin(), models.end(), model) == models.end()) {
    std::string list;
    for (const auto& m : models) list += (list.empty() ? "" : ", ") + m;
    throw silo::CaseError("command line", "--model", "'" + model + "' is not a model (one of " + list + ")");
  }
  if (!target.empty() && target != "cells")
    throw silo::CaseError("command line", "--target", "'" + target + "' is not a calibration target (cells)");
  return true;
}

int cmd_calibrate_cells(const std::vector<std::filesystem::path>& dirs, const std::filesystem::path& out_dir,
                        const std::string& model, const silo::CalibrationOptions& base, const CellCalibrationArgs& a) {
  silo::CellCalibrationOptions o;
  o.cells.base = base;
  if (!(a.min_I && a.min_I->count() > 0)) o.cells.base.min_I = 0;  // the significance replaces the I floor
  o.cells.min_shear_significance = a.min_shear_significance;
  const silo::CellCalibration r = silo::calibrate_cells_result_dirs(dirs, out_dir, model, o);
  std::cout << "calibrate --model " << model << ": " << r.flowing << " flowing cells of " << r.candidates
            << " selected (" << r.cells_total << " in all)\n";
  for (const auto& p : r.parameters)
    std::cout << "  " << p.key << " = " << p.value.value << " +- " << p.value.error << "\n";
  std::cout << "wrote " << silo::cell_calibration_dir(out_dir, model).string()
            << "/calibration.json, rheology.toml, cells.csv\n";
  if (!r.ok) {
    std::cerr << "error: the cell calibration of " << model << " failed: " << r.message << "\n";
    return 1;
  }
  return 0;
}

}  // namespace siloapp
