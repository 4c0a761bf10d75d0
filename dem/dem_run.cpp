#include "dem/dem_run.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/stats/block_average.hpp"
#include "dem/contact_law.hpp"
#include "dem/fill.hpp"
#include "dem/silo_system.hpp"

namespace silo::dem {

namespace {


nlohmann::json contact_entry(const Case& c, const ContactLaw& law, double m_eff) {
  const double m = mean_grain_mass(c.grains.polydispersity);
  const double tc = law.contact_time(m_eff);
  return {{"m_eff", m_eff / m}, {"eta_n", law.eta_n(m_eff) / m}, {"t_c", tc},
          {"steps_per_collision", tc / c.dem.dt}};
}

}  // namespace

nlohmann::json derived_quantities(const Case& c) {
  const double p = c.grains.polydispersity;
  const ContactLaw pair = grain_contact_law(c), wall = wall_contact_law(c);
  const double m = mean_grain_mass(p), m_small = disk_mass(1 - p);
  nlohmann::json j;
  j["units"] = "m_eff in m (the mean grain mass pi/4 (1 + p^2/3) rho d^2); eta_n in m sqrt(g/d); "
               "t_c in sqrt(d/g)";
  j["mean_grain_mass"] = m;
  j["k_n"] = c.contact.stiffness;
  j["pair_mean"] = contact_entry(c, pair, m / 2);
  j["pair_smallest"] = contact_entry(c, pair, m_small / 2);
  j["wall_mean"] = contact_entry(c, wall, m);
  j["wall_smallest"] = contact_entry(c, wall, m_small);
  j["n_particles"] = grain_count(c);
  j["n_particles_default"] = default_grain_count(c);
  j["paper_packing_fraction"] = paper_packing_fraction(c.silo.fill_height, p);
  return j;
}

void validate(const Case& c) {
  const double p = c.grains.polydispersity;
  const double m_small = disk_mass(1 - p);
  // The shortest contact is the smallest pair (m_eff = m_small / 2); walls have m_eff = m_i.
  const double tc = std::min(grain_contact_law(c).contact_time(m_small / 2),
                             wall_contact_law(c).contact_time(m_small));
  if (!(c.dem.dt <= tc / 10)) {
    throw CaseError(c.source_path, "dem.dt",
                    "time step " + std::to_string(c.dem.dt) + " exceeds t_c/10 = " +
                        std::to_string(tc / 10) + " of the shortest contact (allowed range (0, " +
                        std::to_string(tc / 10) + "])");
  }
  if (c.dem.sample_interval < c.dem.dt)
    throw CaseError(c.source_path, "dem.sample_interval", "must be at least dem.dt");
}

EnsembleResult run_ensemble(const Case& c, int jobs, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  EnsembleResult e;
  e.runs.resize(static_cast<std::size_t>(c.dem.runs));
  std::atomic<std::int64_t> next{0};
  auto worker = [&] {
    for (std::int64_t r = next++; r < c.dem.runs; r = next++)
      e.runs[static_cast<std::size_t>(r)] = run_discharge(c, r, progress);
  };
  const int threads = std::max(1, std::min<int>(jobs, static_cast<int>(c.dem.runs)));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

  const double n = static_cast<double>(e.runs.size());
  double sum = 0, sum_phi = 0, discharge_ps = 0, discharge_wall = 0;
  for (const auto& r : e.runs) {
    sum += r.mass_flow_rate;
    sum_phi += r.phi0;
    e.steps += r.steps;
    discharge_ps += static_cast<double>(r.discharge_steps) * static_cast<double>(r.n_particles);
    discharge_wall += r.discharge_wall_seconds;
  }
  e.mass_flow_rate = sum / n;
  e.phi0 = sum_phi / n;
  if (e.runs.size() >= 2) {
    std::vector<double> rates, phis;
    for (const auto& r : e.runs) {
      rates.push_back(r.mass_flow_rate);
      phis.push_back(r.phi0);
    }
    e.mass_flow_rate_stderr = mean_across_runs(rates).std_error;
    e.phi0_stderr = mean_across_runs(phis).std_error;
    e.stderr_method = "standard deviation of the run means / sqrt(runs)";
  } else {
    e.mass_flow_rate_stderr = e.runs.front().mass_flow_rate_stderr;
    e.stderr_method = "block averages within the single run (blocks of dem.block_time)";
  }
  e.particle_steps_per_second = discharge_wall > 0 ? discharge_ps / discharge_wall : 0;
  e.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

nlohmann::json summary_json(const Case& c, const EnsembleResult& e) {
  nlohmann::json j;
  j["mass_flow_rate"] = e.mass_flow_rate;
  j["mass_flow_rate_stderr"] = e.mass_flow_rate_stderr;
  j["mass_flow_rate_units"] = "rho g^1/2 d^3/2 (area of grains per sqrt(d/g))";
  j["mass_flow_rate_estimator"] =
      "mass through y = 0 over the steady window [transient_time, transient_time + average_time] "
      "after opening, divided by its length; error: " + e.stderr_method;
  j["phi0"] = e.phi0;
  j["phi0_stderr"] = e.phi0_stderr;
  j["phi0_definition"] = "packing fraction of the settled, closed silo in the box 2 d inside the "
                         "side walls and base and 3 d below the pile top";
  j["n_particles"] = e.runs.front().n_particles;
  j["runs"] = e.runs.size();
  j["steps"] = e.steps;
  j["wall_seconds"] = e.wall_seconds;
  j["particle_steps_per_second"] = e.particle_steps_per_second;
  j["case"] = case_to_json(c);
  j["derived"] = derived_quantities(c);
  auto& runs = j["per_run"];
  runs = nlohmann::json::array();
  std::vector<std::string> warnings;
  for (const auto& r : e.runs) {
    runs.push_back({{"run", r.run_index}, {"seed", r.seed}, {"mass_flow_rate", r.mass_flow_rate},
                    {"mass_flow_rate_stderr", r.mass_flow_rate_stderr}, {"phi0", r.phi0},
                    {"settled", r.settled}, {"settle_time_used", r.settle_time_used},
                    {"settled_height", r.settled_height}, {"window", {r.window_start, r.window_end}},
                    {"block_rates", r.block_rates}, {"drift_z", r.drift_z}, {"steps", r.steps},
                    {"reinserted", r.reinserted}, {"neighbor_builds", r.neighbor_builds},
                    {"wall_seconds", r.wall_seconds}, {"warnings", r.warnings}});
    for (const auto& w : r.warnings) warnings.push_back("run " + std::to_string(r.run_index) + ": " + w);
  }
  j["warnings"] = warnings;
  j["model"] = {{"contact", "linear spring-dashpot, no tangential spring, Coulomb-capped tangential "
                            "dashpot; eta_n per contact from its effective mass"},
                {"integrator", "velocity Verlet"},
                {"reference", "A. Bhateja, silo discharge of polydisperse disks (reference paper)"}};
  return j;
}

void write_summary(const std::filesystem::path& out_dir, const nlohmann::json& summary) {
  write_file_atomically(out_dir / "dem" / "summary.json", summary.dump(2) + "\n");
}

}  // namespace silo::dem
