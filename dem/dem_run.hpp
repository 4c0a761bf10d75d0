// The DEM side of a case: validation, derived contact quantities, the ensemble of runs and its
// summary (DIR/dem/summary.json).
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"
#include "compare/io/progress.hpp"
#include "dem/discharge_run.hpp"

namespace silo::dem {

// Checks what needs the contact law (dt against the shortest contact time). Throws CaseError.
void validate(const Case& c);

// eta_n, t_c and steps per collision for mean and smallest pairs and wall contacts, in the
// paper's units (eta_n in m sqrt(g/d), m the mean grain mass).
nlohmann::json derived_quantities(const Case& c);

struct EnsembleResult {
  std::vector<RunResult> runs;
  double mass_flow_rate = 0, mass_flow_rate_stderr = 0;
  std::string stderr_method;
  double phi0 = 0, phi0_stderr = 0;
  double wall_seconds = 0;
  std::int64_t steps = 0;
  double particle_steps_per_second = 0;  // discharge phases, summed over runs / their wall time
};

// Runs the ensemble on `jobs` threads (runs are independent and each is deterministic in its
// seed, so the result does not depend on jobs).
EnsembleResult run_ensemble(const Case& c, int jobs, Progress* progress);

nlohmann::json summary_json(const Case& c, const EnsembleResult& e);

// Writes out_dir/dem/summary.json atomically.
void write_summary(const std::filesystem::path& out_dir, const nlohmann::json& summary);

}  // namespace silo::dem
