// The mu(I) calibration the `run --calibrated` and `sweep --calibrated` commands apply: rank 0
// fits (compare/calibration) and writes OUT_DIR/calibration/, every rank receives the parameters.
#include "compare/app/commands.hpp"

#include <mpi.h>

#include <iostream>
#include <stdexcept>

#include "compare/calibration/calibration.hpp"
#include "compare/case/case_file.hpp"

namespace siloapp {

SharedCalibration calibrate_on_rank0(const std::vector<std::filesystem::path>& dirs,
                                     const std::filesystem::path& out_dir, int rank, bool mpi_active,
                                     const silo::CalibrationOptions& options) {
  double fit[4] = {0, 0, 0, 0};  // ok, mu_s, mu_2, I0
  std::string why;
  SharedCalibration out;
  if (rank == 0) {
    try {
      const auto r = silo::calibrate_result_dirs(dirs, out_dir, options);
      fit[0] = r.fit.status.converged ? 1 : 0;
      fit[1] = r.fit.mu_s.value;
      fit[2] = r.fit.mu_2.value;
      fit[3] = r.fit.I0.value;
      if (!r.fit.status.converged) why = "the mu(I) fit did not converge: " + r.fit.status.message;
      out.note = silo::calibration_json(r);
      std::cout << "calibrate: mu_s " << r.fit.mu_s.value << " +- " << r.fit.mu_s.error << ", mu_2 "
                << r.fit.mu_2.value << " +- " << r.fit.mu_2.error << ", I0 " << r.fit.I0.value << " +- "
                << r.fit.I0.error << " from " << r.cells_used << " cells, I in [" << r.fit.I_min << ", "
                << r.fit.I_max << "]; wrote " << (out_dir / "calibration").string() << "/rheology.toml\n";
    } catch (const std::exception& e) {  // every rank must reach the broadcast below
      why = e.what();
    }
  }
  if (mpi_active) MPI_Bcast(fit, 4, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (fit[0] != 1) throw std::runtime_error("calibration failed" + (why.empty() ? std::string(" on rank 0") : ": " + why));
  // The continuum's mu(I) needs mu_2 > mu_s > 0 and I0 > 0 (continuum::validate's rules).
  if (!(fit[2] > fit[1] && fit[1] > 0 && fit[3] > 0))
    throw std::runtime_error("the calibrated mu(I) (mu_s " + std::to_string(fit[1]) + ", mu_2 " +
                             std::to_string(fit[2]) + ", I0 " + std::to_string(fit[3]) +
                             ") is not usable by the continuum (needs 0 < mu_s < mu_2, I0 > 0); see " +
                             (out_dir / "calibration" / "calibration.json").string());
  out.mu_s = fit[1];
  out.mu_2 = fit[2];
  out.I0 = fit[3];
  return out;
}

void add_calibration_options(CLI::App* cmd, silo::CalibrationOptions& o, const std::string& prefix) {
  cmd->add_option("--" + prefix + "min-phi", o.min_phi, "calibration cells need phi above this")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--" + prefix + "min-pressure", o.min_pressure, "calibration cells need P above this [rho g d]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--" + prefix + "min-I", o.min_I, "lowest inertial number the calibration uses")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--" + prefix + "max-I", o.max_I, "highest inertial number the calibration uses")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--" + prefix + "wall-margin", o.wall_margin,
                  "calibration cells closer than this to a side wall or the base are left out [d]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
}

void check_calibration_options(const silo::CalibrationOptions& o, const std::string& prefix) {
  if (!(o.min_I < o.max_I))
    throw silo::CaseError("command line", "--" + prefix + "min-I",
                          "must be below --" + prefix + "max-I (" + std::to_string(o.max_I) + ")");
}

std::vector<std::filesystem::path> calibration_dirs(const std::filesystem::path& dir) {
  if (std::filesystem::exists(dir / "sweep.json")) return sweep_point_dirs(dir);
  if (!std::filesystem::exists(dir / "dem" / "fields.h5"))
    throw silo::CaseError(dir.string(), "(directory)",
                          "has neither dem/fields.h5 (a result directory) nor sweep.json (a sweep directory)");
  return {dir};
}

}  // namespace siloapp
