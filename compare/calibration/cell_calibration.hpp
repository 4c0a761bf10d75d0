// Cell calibration for each continuum model (issue 10 item 2; docs/physics.md section 12): the
// model's parameters fitted to the DEM's coarse-grained cells directly, a starting point for the
// discharge calibration and a consistency check beside it.
//
//   cells      the flowing cells: cell_selection.hpp (the base selection of calibration.hpp and a
//              resolved shear rate, gammadot > k stderr(gammadot), k = min_shear_significance)
//   every model  mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I) on the flowing cells (fit_mu_of_I,
//              weighted by the propagated stderr(mu)): rheology.mu_s, rheology.mu_2, rheology.I0
//   mu_of_I_phi_of_I  + Phi(I) on the flowing cells' phi (dilatancy_fit.hpp): rheology.phi_max,
//              rheology.phi_min, rheology.I_phi
//   nonlocal   + A from the fluidity field, xi^2 lap g = g - g_loc at mu_s (and b) of the mu(I) fit
//              (nonlocal_fit.hpp): rheology.nonlocal_A
// Each model's extra fit is one function in cell_calibration.cpp's table (a new model: a new entry
// and its fit's own file). Parameters come back under their case keys with one standard error.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/calibration/calibration.hpp"
#include "compare/calibration/cell_selection.hpp"
#include "compare/calibration/dilatancy_fit.hpp"
#include "compare/calibration/nonlocal_fit.hpp"
#include "compare/case/case.hpp"

namespace silo {

struct CellCalibrationOptions {
  FlowingCellOptions cells;
  // The nonlocal model's parameters that are not fitted (the case's, when calibrating result
  // directories): the cap of xi [d], and b (0: (mu_2 - mu_s) / I0 of the mu(I) fit, the case's
  // default).
  double nonlocal_xi_max = 10;
  double nonlocal_b = 0;
};

struct CalibratedParameter {
  std::string key;  // the case key, e.g. "rheology.mu_s"
  FitParameter value;
};

struct CellCalibration {
  std::string model;
  CellCalibrationOptions options;
  std::vector<std::string> sources;       // the fields files, in the order given
  std::vector<CellFields> fields;         // per source: the cells and their selection
  std::size_t cells_total = 0, candidates = 0, flowing = 0;
  std::vector<CalibratedParameter> parameters;
  MuOfIFit mu;
  std::optional<DilatancyFit> dilatancy;  // mu_of_I_phi_of_I
  std::optional<NonlocalFit> nonlocal;    // nonlocal
  std::optional<RheologySpec> case_rheology;  // of the result directories, when known
  bool ok = true;       // every fit converged with finite values
  std::string message;  // why not, one line

  // The parameter under `key`; std::out_of_range naming it if the model has none.
  const FitParameter& at(const std::string& key) const;
};

// The models a cell calibration knows (every rheology_model_names() entry; mu_of_I_dilatancy by its
// Phi(I) alone, its K being a rate the cells do not resolve).
const std::vector<std::string>& cell_calibration_models();

// Fits `model` to the pooled flowing cells of `sets`. Throws std::invalid_argument for an unknown
// model or an empty `sets`, CaseError for a missing field (naming the source and the field),
// std::runtime_error when fewer than 4 cells are flowing. A fit that runs but fails (no
// convergence, A^2 <= 0) returns with ok false and the message.
CellCalibration calibrate_cells(const std::vector<SourcedFields>& sets, const std::string& model,
                                const CellCalibrationOptions& options = {});

// calibration.json: the parameters under their keys with stderr, each fit's chi2/dof, weighting
// and cells, the selection, the fixed parameters, the sources, "provenance" and a warning per null.
nlohmann::json cell_calibration_json(const CellCalibration& r);
// rheology.toml: a [rheology] block (model and every fitted key, errors in comments) for a case.
std::string cell_calibration_toml(const CellCalibration& r);
// cells.csv: one line per flowing cell (docs/outputs.md section 7.1).
std::string cell_calibration_csv(const CellCalibration& r);

// OUT_DIR/calibration/<model>/cells/: the directory the three files go to.
std::filesystem::path cell_calibration_dir(const std::filesystem::path& out_dir, const std::string& model);

// Writes calibration.json, rheology.toml and cells.csv there, each atomically.
void write_cell_calibration(const CellCalibration& r, const std::filesystem::path& out_dir);

// Reads the dem/fields.h5 of DIRS (a missing one is a CaseError naming it), takes the nonlocal
// model's fixed parameters and case_rheology from DIRS' first case.toml when it exists (options'
// otherwise), calibrates and writes OUT_DIR/calibration/<model>/cells/.
CellCalibration calibrate_cells_result_dirs(const std::vector<std::filesystem::path>& dirs,
                                            const std::filesystem::path& out_dir, const std::string& model,
                                            CellCalibrationOptions options = {});

}  // namespace silo
