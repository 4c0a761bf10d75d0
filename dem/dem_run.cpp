#include "dem/dem_run.hpp"

#include <mpi.h>

#include <atomic>
#include <cstdio>
#include <exception>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "compare/case/case_file.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/provenance.hpp"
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

namespace {

std::filesystem::path run_file(const std::filesystem::path& out, const char* folder,
                               std::int64_t run, const char* ext) {
  char name[32];
  std::snprintf(name, sizeof name, "run_%04lld.%s", static_cast<long long>(run), ext);
  return out / "dem" / folder / name;
}

std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// With several runs the errors come from the spread over runs, so a run keeps only the total of
// its blocks (11 channels per cell instead of 11 per cell per block).
void collapse_blocks(RunResult& run) {
  for (std::size_t b = 1; b < run.field_blocks.size(); ++b)
    run.field_blocks.front().add(run.field_blocks[b]);
  run.field_blocks.resize(std::min<std::size_t>(run.field_blocks.size(), 1));
}

// DIR/dem/runs/run_NNNN.done: a finished run's result.
std::filesystem::path done_file(const std::filesystem::path& out_dir, std::int64_t r) {
  return run_file(out_dir, "runs", r, "done");
}

RunResult load_finished_run(const std::filesystem::path& done) {
  const std::string bytes = read_bytes(done);
  ArchiveReader rd(bytes, done.string());
  try {
    return load_run(rd);
  } catch (const CaseError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw CaseError(done.string(), "(finished run)", e.what());
  }
}

RunResult one_run(const Case& c, std::int64_t r, Progress* progress, const EnsembleControl& ctl) {
  if (ctl.out_dir.empty()) {
    RunControl rc;
    rc.threads = ctl.threads_per_run;
    return run_discharge(c, r, progress, rc);
  }
  const auto done = done_file(ctl.out_dir, r);
  const auto ckpt = run_file(ctl.out_dir, "checkpoints", r, "ckpt");
  if (ctl.resume && std::filesystem::exists(done)) return load_finished_run(done);
  if (!ctl.resume) {
    std::filesystem::remove(done);
    std::filesystem::remove(ckpt);
  }
  RunControl rc{ckpt, ctl.resume, ctl.checkpoint_interval, ctl.stop};
  rc.threads = ctl.threads_per_run;
  RunResult result = run_discharge(c, r, progress, rc);
  ArchiveWriter w;
  save_run(w, result);
  write_file_atomically(done, w.bytes());
  std::filesystem::remove(ckpt);
  return result;
}

// Rank 0 receives every other rank's runs (serialised) and returns all of them by run index.
std::vector<RunResult> gather_runs(std::vector<RunResult> local, std::int64_t total, int rank,
                                   int ranks) {
  if (ranks == 1) return local;
  if (rank != 0) {
    ArchiveWriter w;
    w.put(static_cast<std::uint64_t>(local.size()));
    for (const auto& r : local) save_run(w, r);
    const auto size = static_cast<std::uint64_t>(w.bytes().size());
    MPI_Send(&size, 1, MPI_UINT64_T, 0, 0, MPI_COMM_WORLD);
    MPI_Send(w.bytes().data(), static_cast<int>(size), MPI_CHAR, 0, 1, MPI_COMM_WORLD);
    return {};
  }
  std::vector<RunResult> all(static_cast<std::size_t>(total));
  for (auto& r : local) {
    const auto index = static_cast<std::size_t>(r.run_index);
    all[index] = std::move(r);
  }
  for (int source = 1; source < ranks; ++source) {
    std::uint64_t size = 0;
    MPI_Recv(&size, 1, MPI_UINT64_T, source, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    std::string bytes(size, '\0');
    MPI_Recv(bytes.data(), static_cast<int>(size), MPI_CHAR, source, 1, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    ArchiveReader rd(bytes, "MPI rank " + std::to_string(source));
    const auto n = rd.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < n; ++k) {
      RunResult r = load_run(rd);
      const auto index = static_cast<std::size_t>(r.run_index);
      all[index] = std::move(r);
    }
  }
  return all;
}

}  // namespace

void remove_restart_files(const std::filesystem::path& out_dir) {
  std::filesystem::remove_all(out_dir / "dem" / "checkpoints");
  std::filesystem::remove_all(out_dir / "dem" / "runs");
}

namespace {

// The ensemble of all c.dem.runs runs, in run order (empty on ranks other than 0): the one
// combination that run_ensemble and ensemble_of_finished_runs share, so that an ensemble run in
// one go and one assembled from its runs' files are the same to the last bit.
EnsembleResult combine_runs(const Case& c, std::vector<RunResult> runs) {
  EnsembleResult e;
  e.runs = std::move(runs);
  if (e.runs.empty()) return e;  // not rank 0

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
  e.fields = ensemble_fields(c, e.runs);
  return e;
}

// What an ensemble keeps of a run: with several runs only the total of its blocks.
RunResult kept(const Case& c, RunResult run) {
  if (c.dem.runs > 1) collapse_blocks(run);
  return run;
}

}  // namespace

EnsembleResult run_ensemble(const Case& c, int jobs, Progress* progress,
                            const EnsembleControl& control) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::int64_t> mine;
  for (std::int64_t r = control.rank; r < c.dem.runs; r += control.ranks) mine.push_back(r);
  std::vector<RunResult> local(mine.size());
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const int threads = std::max(1, std::min<int>(jobs, static_cast<int>(mine.size())));
  // Fewer runs here than jobs: the spare threads work inside the runs (the result is the same).
  EnsembleControl per_run = control;
  per_run.threads_per_run = std::max(control.threads_per_run, std::max(1, jobs) / threads);
  auto worker = [&] {
    for (std::size_t k = next++; k < mine.size(); k = next++) {
      try {
        local[k] = kept(c, one_run(c, mine[k], progress, per_run));
      } catch (...) {
        std::lock_guard lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  EnsembleResult e = combine_runs(c, gather_runs(std::move(local), c.dem.runs, control.rank, control.ranks));
  e.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

bool run_finished(const std::filesystem::path& out_dir, std::int64_t run) {
  return std::filesystem::exists(done_file(out_dir, run));
}

void run_into(const Case& c, std::int64_t run, Progress* progress, const EnsembleControl& control) {
  if (control.out_dir.empty()) throw std::logic_error("run_into needs an output directory");
  if (run_finished(control.out_dir, run)) return;
  EnsembleControl resuming = control;
  resuming.resume = true;
  (void)one_run(c, run, progress, resuming);
}

EnsembleResult ensemble_of_finished_runs(const Case& c, const std::filesystem::path& out_dir) {
  std::vector<RunResult> runs;
  double run_seconds = 0;
  for (std::int64_t r = 0; r < c.dem.runs; ++r) {
    const auto done = done_file(out_dir, r);
    if (!std::filesystem::exists(done))
      throw std::runtime_error("the ensemble of " + out_dir.string() + " lacks run " + std::to_string(r) +
                               " (" + done.string() + ")");
    runs.push_back(kept(c, load_finished_run(done)));
    run_seconds += runs.back().wall_seconds;
  }
  EnsembleResult e = combine_runs(c, std::move(runs));
  e.wall_seconds = run_seconds;  // the runs ran apart (threads, ranks): their total
  return e;
}

namespace {

// Jackknife: theta_(i) are the leave-one-out estimates, stderr^2 = (n-1)/n sum (theta_(i) - mean)^2.
ScalarEstimate estimate(double value, const std::vector<double>& leave_one_out) {
  ScalarEstimate est;
  est.value = value;
  std::vector<double> finite;
  for (double v : leave_one_out)
    if (std::isfinite(v)) finite.push_back(v);
  est.replicas = finite.size();
  est.stderr_value = std::numeric_limits<double>::quiet_NaN();
  if (finite.size() >= 2) {
    const double n = static_cast<double>(finite.size());
    double mean = 0, ss = 0;
    for (double v : finite) mean += v / n;
    for (double v : finite) ss += (v - mean) * (v - mean);
    est.stderr_value = std::sqrt((n - 1) / n * ss);
  }
  return est;
}

// Per-cell standard error over the replicas' fields (cells where a replica has no value are
// left out of that cell's spread).
void attach_field_errors(FieldSet& total, const std::vector<FieldSet>& replicas) {
  if (replicas.size() < 2) return;
  for (auto& [name, field] : total.fields) {
    field.stderr_value.assign(field.value.size(), std::numeric_limits<double>::quiet_NaN());
    std::vector<double> v;
    for (std::size_t c = 0; c < field.value.size(); ++c) {
      v.clear();
      for (const FieldSet& r : replicas) {
        const double x = r.at(name).value[c];
        if (std::isfinite(x)) v.push_back(x);
      }
      if (v.size() >= 2) field.stderr_value[c] = mean_across_runs(v).std_error;
    }
  }
}

// Per-bin standard errors of the wall profile's columns over the replicas' profiles.
WallTractionProfile wall_profile_errors(const WallTractionProfile& total,
                                        const std::vector<WallTractionProfile>& replicas) {
  using Column = std::vector<double> WallTractionProfile::*;
  WallTractionProfile e;
  e.y = total.y;
  e.mobilisation_lower = total.mobilisation_lower;
  e.mobilisation_upper = total.mobilisation_upper;
  for (Column col : {&WallTractionProfile::tau_w, &WallTractionProfile::sigma_n,
                     &WallTractionProfile::slip_velocity, &WallTractionProfile::contact_slip_velocity,
                     &WallTractionProfile::mobilised_friction, &WallTractionProfile::mobilisation_contacts,
                     &WallTractionProfile::mobilisation_normal_force}) {
    auto& out = e.*col;
    out.assign((total.*col).size(), std::numeric_limits<double>::quiet_NaN());
    std::vector<double> v;
    for (std::size_t k = 0; k < out.size(); ++k) {
      v.clear();
      for (const WallTractionProfile& r : replicas)
        if (std::isfinite((r.*col)[k])) v.push_back((r.*col)[k]);
      if (v.size() >= 2) out[k] = mean_across_runs(v).std_error;
    }
  }
  return e;
}

}  // namespace

EnsembleFields ensemble_fields(const Case& c, const std::vector<RunResult>& runs) {
  const SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  const double critical = c.coarse_graining.critical_gradient;
  EnsembleFields out;
  std::vector<CoarseSums> replicas;
  if (runs.size() >= 2) {
    out.replicas = "runs";
    for (const RunResult& r : runs) {
      CoarseSums sum(r.field_blocks.front().grid, r.field_blocks.front().layout);
      for (const CoarseSums& b : r.field_blocks) sum.add(b);
      replicas.push_back(std::move(sum));
    }
  } else {
    out.replicas = "blocks of dem.block_time within the single run";
    replicas = runs.front().field_blocks;
  }
  CoarseSums total(replicas.front().grid, replicas.front().layout);
  for (const CoarseSums& r : replicas) total.add(r);

  out.fields = fields_from_sums(total);
  out.base_stress = base_stress_profile(total);
  out.wall = wall_traction_profile(total);
  out.analysis = analyse_silo(out.fields, out.base_stress, shape, critical);

  // Field errors: the spread of the replicas' fields. Scalar errors: jackknife over the replicas
  // (each leave-one-out ensemble analysed like the whole), since y_t0 from a single replica's
  // noisy gradient field can jump to a spurious crossing while the ensemble's stays put.
  std::vector<FieldSet> replica_fields;
  std::vector<double> y_t, sigma_base, sigma_t, phi;
  std::vector<std::vector<double>> base_profiles;
  std::vector<WallTractionProfile> wall_profiles;
  std::vector<double> wall_mu, wall_at_limit, wall_at_limit_load;
  std::vector<OutletProfile> replica_outlets;
  std::vector<double> q_flux, q_vel, q_phi, q_vmean;
  for (const CoarseSums& r : replicas) {
    replica_fields.push_back(fields_from_sums(r));
    replica_outlets.push_back(outlet_profile(replica_fields.back(), c.silo.orifice));
    base_profiles.push_back(base_stress_profile(r));
    wall_profiles.push_back(wall_traction_profile(r));
    CoarseSums rest = total;
    rest.subtract(r);
    const WallTractionProfile rest_wall = wall_traction_profile(rest);
    wall_mu.push_back(rest_wall.mobilised_friction_overall);
    wall_at_limit.push_back(rest_wall.at_limit_contacts());
    wall_at_limit_load.push_back(rest_wall.at_limit_normal_force());
    const FieldSet rest_fields = fields_from_sums(rest);
    const SiloAnalysis a = analyse_silo(rest_fields, base_stress_profile(rest), shape, critical);
    y_t.push_back(a.y_t_axis);
    sigma_base.push_back(a.sigma_yy_base_mean);
    sigma_t.push_back(a.sigma_yy_at_y_t_axis);
    phi.push_back(a.phi_bulk);
    const OutletIntegrals q = outlet_integrals(outlet_profile(rest_fields, c.silo.orifice));
    q_flux.push_back(q.flux);
    q_vel.push_back(q.velocity_integral);
    q_phi.push_back(q.phi_flux_weighted);
    q_vmean.push_back(q.v_y_mean);
  }
  attach_field_errors(out.fields, replica_fields);
  out.outlet = outlet_profile(out.fields, c.silo.orifice);  // after the fields got their stderr
  attach_flux_density_errors(out.outlet, replica_outlets);
  out.outlet_integrals = outlet_integrals(out.outlet);
  out.outlet_flux = estimate(out.outlet_integrals.flux, q_flux);
  out.outlet_velocity_integral = estimate(out.outlet_integrals.velocity_integral, q_vel);
  out.outlet_phi_flux_weighted = estimate(out.outlet_integrals.phi_flux_weighted, q_phi);
  out.outlet_v_y_mean = estimate(out.outlet_integrals.v_y_mean, q_vmean);
  out.base_stress_stderr.assign(out.base_stress.size(), std::numeric_limits<double>::quiet_NaN());
  if (replicas.size() >= 2) {
    for (std::size_t k = 0; k < out.base_stress.size(); ++k) {
      std::vector<double> v;
      for (const auto& b : base_profiles) v.push_back(b[k]);
      out.base_stress_stderr[k] = mean_across_runs(v).std_error;
    }
  }
  // There is no base over the orifice: its bins are undefined, not zero.
  for (std::size_t k = 0; k < out.base_stress.size(); ++k) {
    if (std::fabs(total.grid.x_centre(k)) < c.silo.orifice / 2) {
      out.base_stress[k] = std::numeric_limits<double>::quiet_NaN();
      out.base_stress_stderr[k] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  out.wall_stderr = wall_profile_errors(out.wall, wall_profiles);
  out.wall_mobilised_friction = estimate(out.wall.mobilised_friction_overall, wall_mu);
  out.wall_at_limit_contacts = estimate(out.wall.at_limit_contacts(), wall_at_limit);
  out.wall_at_limit_normal_force = estimate(out.wall.at_limit_normal_force(), wall_at_limit_load);
  out.y_t_axis = estimate(out.analysis.y_t_axis, y_t);
  out.sigma_yy_base_mean = estimate(out.analysis.sigma_yy_base_mean, sigma_base);
  out.sigma_yy_at_y_t_axis = estimate(out.analysis.sigma_yy_at_y_t_axis, sigma_t);
  out.phi_bulk = estimate(out.analysis.phi_bulk, phi);
  return out;
}

namespace {

// Why a scalar of the summary is null: the analysis' reasons for the values, and for their
// jackknife errors either the value's own absence or too few replicas with a value.
std::vector<NullReason> null_reasons(const Case& c, const EnsembleFields& f) {
  const SiloShape shape{c.silo.width, c.silo.orifice, c.silo.fill_height};
  std::vector<NullReason> r =
      analysis_null_reasons(f.fields, f.analysis, shape, c.coarse_graining.critical_gradient, true);
  for (const auto& [key, est] : {std::pair<const char*, const ScalarEstimate*>{"y_t_axis", &f.y_t_axis},
                                 {"sigma_yy_base_mean", &f.sigma_yy_base_mean},
                                 {"sigma_yy_at_y_t_axis", &f.sigma_yy_at_y_t_axis},
                                 {"phi_bulk", &f.phi_bulk},
                                 {"outlet.flux", &f.outlet_flux},
                                 {"outlet.velocity_integral", &f.outlet_velocity_integral},
                                 {"outlet.phi_flux_weighted", &f.outlet_phi_flux_weighted},
                                 {"outlet.v_y_mean", &f.outlet_v_y_mean},
                                 {"side_walls.at_coulomb_limit_contacts", &f.wall_at_limit_contacts},
                                 {"side_walls.at_coulomb_limit_normal_force", &f.wall_at_limit_normal_force}}) {
    const std::string name = key;
    r.push_back({name + "_stderr",
                 std::isfinite(est->value)
                     ? "the jackknife needs at least 2 leave-one-out replicas (" + f.replicas + ") with a value, has " +
                           std::to_string(est->replicas)
                     : name + " is null"});
  }
  for (NullReason& n : outlet_null_reasons(f.outlet, f.outlet_integrals)) r.push_back(std::move(n));
  const std::string no_contacts =
      c.contact.wall_friction > 0
          ? "no side-wall contact with a normal force was recorded inside the coarse-graining bins"
          : "contact.wall_friction = 0: the walls have no friction to mobilise";
  r.push_back({"side_walls.at_coulomb_limit_*", no_contacts});
  return r;
}

}  // namespace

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
  auto put = [&](const char* key, const ScalarEstimate& est) {
    j[key] = est.value;
    j[std::string(key) + "_stderr"] = est.stderr_value;
  };
  put("y_t_axis", e.fields.y_t_axis);
  put("sigma_yy_base_mean", e.fields.sigma_yy_base_mean);
  put("sigma_yy_at_y_t_axis", e.fields.sigma_yy_at_y_t_axis);
  put("phi_bulk", e.fields.phi_bulk);
  const OutletErrors outlet_errors{e.fields.outlet_flux.stderr_value, e.fields.outlet_velocity_integral.stderr_value,
                                   e.fields.outlet_phi_flux_weighted.stderr_value, e.fields.outlet_v_y_mean.stderr_value};
  j["outlet"] = outlet_summary(e.fields.outlet, e.fields.outlet_integrals, &outlet_errors);
  const WallTractionProfile& wall = e.fields.wall;
  j["side_walls"] = {
      {"mobilised_friction", e.fields.wall_mobilised_friction.value},
      {"mobilised_friction_stderr", e.fields.wall_mobilised_friction.stderr_value},
      {"wall_friction", c.contact.wall_friction},
      {"shear_force", wall.shear_force},
      {"normal_force", wall.normal_force},
      {"side_fy_recorded", wall.side_fy_loads},
      {"at_coulomb_limit_contacts", e.fields.wall_at_limit_contacts.value},
      {"at_coulomb_limit_contacts_stderr", e.fields.wall_at_limit_contacts.stderr_value},
      {"at_coulomb_limit_normal_force", e.fields.wall_at_limit_normal_force.value},
      {"at_coulomb_limit_normal_force_stderr", e.fields.wall_at_limit_normal_force.stderr_value},
      {"profile", "/profiles/wall_traction of fields.h5"},
      {"mobilisation_distribution", "/profiles/wall_mobilisation of fields.h5"},
      {"definition",
       "both side walls folded; per unit wall height: tau_w = the walls' upward force on the grains, "
       "sigma_n = their normal force, slip_velocity = -v_y of the grains touching the wall (downward "
       "positive), contact_slip_velocity = the same at the contact point (with rotation); "
       "mobilised_friction = shear_force / normal_force over the wall's bins; shear_force = the "
       "integrated tau_w of both walls (+ contacts above the grid) per snapshot, side_fy_recorded = "
       "the walls' vertical force summed by the contact law (WallLoads::side_fy): the two are equal; "
       "at_coulomb_limit_* = the fraction of the side-wall contacts (and of their normal force) whose "
       "|F_t| = mu_w F_n, i.e. that slide at the Coulomb cap; the rest grip by the tangential dashpot "
       "below it (the distribution of |F_t| / (mu_w F_n) in /profiles/wall_mobilisation)"}};
  j["field_errors_from"] = e.fields.replicas;
  j["scalar_errors"] = "jackknife over the " + e.fields.replicas +
                       " (y_t_axis, sigma_yy_at_y_t_axis, sigma_yy_base_mean, phi_bulk, the outlet integrals)";
  j["critical_gradient"] = c.coarse_graining.critical_gradient;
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
                {"reference", "A. Bhateja, Connection between the mass flow rate and the base and bulk "
                              "normal stresses in silo discharge (docs/references.md)"}};
  j["provenance"] = provenance_json();
  explain_nulls(j, null_reasons(c, e.fields));
  return j;
}

void write_outputs(const std::filesystem::path& out_dir, const Case& c, const EnsembleResult& e,
                   const nlohmann::json& summary) {
  const EnsembleFields& f = e.fields;
  const FieldGrid& g = f.fields.grid;
  NamedTable base{"base_stress", {"x", "sigma_yy", "sigma_yy_stderr"}, {"d", "rho g d", "rho g d"}, {}};
  std::vector<double> xs;
  for (std::size_t i = 0; i < g.nx; ++i) xs.push_back(g.x_centre(i));
  base.columns = {xs, f.base_stress, f.base_stress_stderr};
  const NamedTable transition = transition_table(f.analysis);
  const WallTractionProfile& w = f.wall;
  const WallTractionProfile& we = f.wall_stderr;
  const NamedTable wall{"wall_traction",
                        {"y", "tau_w", "tau_w_stderr", "sigma_n", "sigma_n_stderr", "slip_velocity",
                         "slip_velocity_stderr", "contact_slip_velocity", "contact_slip_velocity_stderr",
                         "mobilised_friction", "mobilised_friction_stderr"},
                        {"d", "rho g d", "rho g d", "rho g d", "rho g d", "sqrt(g d)", "sqrt(g d)",
                         "sqrt(g d)", "sqrt(g d)", "1", "1"},
                        {w.y, w.tau_w, we.tau_w, w.sigma_n, we.sigma_n, w.slip_velocity,
                         we.slip_velocity, w.contact_slip_velocity, we.contact_slip_velocity,
                         w.mobilised_friction, we.mobilised_friction}};
  const NamedTable mobilisation{"wall_mobilisation",
                                {"m_lower", "m_upper", "contacts", "contacts_stderr", "normal_force",
                                 "normal_force_stderr"},
                                {"1", "1", "1", "1", "1", "1"},
                                {w.mobilisation_lower, w.mobilisation_upper, w.mobilisation_contacts,
                                 we.mobilisation_contacts, w.mobilisation_normal_force,
                                 we.mobilisation_normal_force}};
  nlohmann::json attributes{{"case", case_to_json(c)}, {"summary", summary}};
  attributes["summary"].erase("per_run");
  write_fields_h5(out_dir / "dem" / "fields.h5", f.fields, attributes, {base, transition, wall, mobilisation, outlet_table(f.outlet, true)});
  write_file_atomically(out_dir / "dem" / "summary.json", summary.dump(2) + "\n");
}

}  // namespace silo::dem
