// mu(I) calibration from the DEM's coarse-grained fields (issue 5; physics.md section 4): the
// scatter of the effective friction mu = |dev sigma| / P against the inertial number I over the
// cells with enough data, fitted to mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I) (fit_mu_of_I).
//
// Cell selection (CalibrationOptions, defaults below; each cell must pass all):
//   * packing: phi (or, without phi, density, numerically the same in units of rho) > min_phi
//     (0.5): dense flow, not the dilute jet below the orifice or empty cells;
//   * pressure: P > min_pressure (0.5 rho g d, the weight of about 0.6 grain layers): below it the
//     ratio |dev sigma| / P is dominated by noise and the free surface;
//   * I finite and within [min_I, max_I] = [1e-4, 1]: the dense-to-collisional range where mu(I)
//     is meant to hold (below 1e-4 the cells are quasi-static, mu there is not a flow property);
//   * mu finite and > 0;
//   * away from the walls: the cell centre is at least wall_margin (1.5 d) from a side wall and from
//     the base, where wall friction and layering set the stress, not the bulk rheology.
// Weights: the standard error of mu propagated linearly from the stderr fields of sigma_xx,
// sigma_xy and sigma_yy (treated as independent) when every selected cell has a finite, positive
// one; otherwise the fit is unweighted and its covariance scaled by chi2/dof. The error of I is not
// propagated (errors in the abscissa are neglected).
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/fields/field_set.hpp"
#include "compare/fits/fits.hpp"

namespace silo {

struct CalibrationOptions {
  double min_phi = 0.5;
  double min_pressure = 0.5;  // [rho g d]
  double min_I = 1e-4, max_I = 1.0;
  double wall_margin = 1.5;   // [d], from the side walls (x = +-W/2) and the base (y = 0)
};

struct CalibrationResult {
  MuOfIFit fit;
  CalibrationOptions options;
  std::size_t cells_total = 0, cells_used = 0;
  std::vector<double> I, mu, mu_stderr;  // the selected cells (mu_stderr empty when unweighted)
  std::vector<std::size_t> cell_source;  // per selected cell: its index into `sources`
  std::vector<std::string> sources;      // the fields files, in the order given
  std::string source;                    // the same, joined with ", "
  // The mu(I) of the case the fields came from (its [rheology]), drawn beside the fit; NaN when
  // unknown (fields given directly rather than result directories).
  double case_mu_s = std::numeric_limits<double>::quiet_NaN();
  double case_mu_2 = std::numeric_limits<double>::quiet_NaN();
  double case_I0 = std::numeric_limits<double>::quiet_NaN();
};

// One fields file of a pooled calibration: the fields and the name errors and the JSON use.
struct SourcedFields {
  const FieldSet* fields = nullptr;
  std::string source;
};

// Selects the cells of `fields` (which need vx, vy, sigma_xx, sigma_xy, sigma_yy; the derived
// fields are recomputed by add_derived_fields) and fits. The silo walls are at the grid's x edges
// and its lower y edge. Throws std::runtime_error naming `source` if fields are missing or fewer
// than 4 cells pass (fit_mu_of_I needs 4).
CalibrationResult calibrate_mu_of_I(const FieldSet& fields, const std::string& source,
                                    const CalibrationOptions& options = {});

// The same over several fields files (each with its own grid): the selected cells of all of them
// are pooled into one fit, e.g. the points of a sweep, which together cover a wider I range than
// any one silo. cells_total is the sum; source lists the files.
CalibrationResult calibrate_mu_of_I(const std::vector<SourcedFields>& sets,
                                    const CalibrationOptions& options = {});

// The dem/fields.h5 of each of DIRS, read, in order. A missing one is a CaseError naming it.
std::vector<FieldSet> read_dem_fields(const std::vector<std::filesystem::path>& dirs);

// calibration.json: values with errors, I range, cells used, chi2, the selection rules, sources,
// the case's mu(I) (case_rheology, when known), and "curves": the fitted and the case's mu(I) on
// 200 logarithmically spaced I over the selected cells' range (what the report draws, so that the
// model is evaluated here and only here), with "provenance" and a warning for each null.
nlohmann::json calibration_json(const CalibrationResult& r);

// Reads DIR/dem/fields.h5, calibrates, and writes DIR/calibration/rheology.toml (the [rheology]
// block of rheology_toml with a header naming the source and the selection),
// DIR/calibration/calibration.json and DIR/calibration/cells.csv (the selected cells: I, mu,
// mu_stderr, source index; what the report plots), each atomically. Returns the result. A DIR without
// dem/fields.h5 is a CaseError (invalid input, exit code 2).
CalibrationResult calibrate_result_dir(const std::filesystem::path& dir,
                                       const CalibrationOptions& options = {});

// Pooled over DIRS' dem/fields.h5 (calibrate_mu_of_I over several sets), written to
// OUT_DIR/calibration/ the same way. A missing dem/fields.h5 is a CaseError naming it.
CalibrationResult calibrate_result_dirs(const std::vector<std::filesystem::path>& dirs,
                                        const std::filesystem::path& out_dir,
                                        const CalibrationOptions& options = {});

}  // namespace silo
