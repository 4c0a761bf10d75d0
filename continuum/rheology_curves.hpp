// The model curves the verdict draws over the DEM's cells (issue 10 item 3; docs/physics.md
// section 14): a rheology model's own friction mu(I) and packing fraction Phi(I)
// (RheologyModel::friction, packing_fraction), sampled here so that the report only draws them.
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/calibration/verdict.hpp"
#include "compare/case/case.hpp"
#include "continuum/rheology_model.hpp"

namespace silo::continuum {

// The inertial numbers of the curves: I = 10^(-4 + k / 10), k = 0..50 (1e-4 to 10, ten per decade).
std::vector<double> curve_inertial_numbers();

// {"I": [...], "mu": [...], "phi": [...], "model": name, "parameters": model.parameters(),
//  "sampled_by": ...}: mu = model.friction(I), phi = model.packing_fraction(I) at
// curve_inertial_numbers() (dimensionless; phi is the incompressible models' constant bulk
// density), a non-finite value written as null.
nlohmann::json rheology_curves(const RheologyModel& model);

// The case of `case_file` with the run's rheology applied: rheology.model = run.model, then every
// key of run.parameters that is a rheology key of the case schema (bare, as a continuum summary's
// "rheology" writes them, or "rheology.KEY"), the keys of run.parameters["calibration"]["parameters"]
// when there, and run.fixed. Throws CaseError for a value the schema refuses.
Case case_of_run(const std::filesystem::path& case_file, const silo::VerdictRun& run);

// rheology_curves of make_rheology_model(case_of_run(...), rho_b), rho_b the run's recorded
// bulk_density (run.parameters) or else bulk_density(case). A silo::VerdictCurves.
nlohmann::json verdict_run_curves(const std::filesystem::path& case_file, const silo::VerdictRun& run);

}  // namespace silo::continuum
