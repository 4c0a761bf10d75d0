// `siloflow sweep SWEEP`: the points of a sweep file, each a normal result directory under
// SWEEPDIR/points/, then the fits (compare/sweep/sweep_fits.hpp), sweep.json and the report.
//
// Spreading: the DEM work is the sweep's (point, run) pairs, not its points, so that ranks beyond
// the number of points are busy too (the paper's Beverloo sweep is 6 points x 50 runs). Every rank
// computes the same largest-first assignment of the pairs still to do (cost: grains x time steps;
// compare/sweep/sweep_assignment.hpp) and runs its share on `jobs` threads, each run into its
// point's directory as the ensemble writes it (dem/runs/run_NNNN.done, checkpoints). Once every
// rank is through, point k's ensemble is assembled by rank k % size from its runs' files, by the
// serial ensemble's own code in run order (dem/dem_run.hpp, ensemble_of_finished_runs), so the
// summaries, fields and fits are those of a serial sweep bit for bit. The continuum is not
// thread-safe (PETSc) and stays spread by point: rank k % size solves point k on its main thread,
// one after another, which then joins the DEM workers (at most `jobs` threads busy); under mpirun
// each rank's PETSc works on MPI_COMM_SELF. `--dry-run -np P` prints the assignment to P ranks and
// its expected makespan.
//
// Restart: a point is done when its dem/summary.json exists (and continuum/summary.json when the
// continuum is on); done sides are not rerun. Inside a point whose DEM is not done, finished runs
// are not run again (nor assigned) and checkpointed runs resume, on whichever rank they fall to.
// A point directory whose case.toml differs from the point's case is refused (CaseError): its
// results belong to another sweep.
#include "compare/app/commands.hpp"
#include "compare/app/model_calibration.hpp"

#include <mpi.h>
#include <petscsys.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/json_file.hpp"
#include "compare/io/progress.hpp"
#include "compare/side_by_side.hpp"
#include "compare/sweep/sweep_assignment.hpp"
#include "compare/sweep/sweep_file.hpp"
#include "compare/sweep/sweep_fits.hpp"
#include "compare/calibration/verdict.hpp"
#include "continuum/continuum_run.hpp"
#include "continuum/rheology_curves.hpp"
#include "dem/dem_run.hpp"
#include "dem/fill.hpp"

namespace siloapp {

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool dem_done(const fs::path& dir) { return fs::exists(dir / "dem" / "summary.json"); }
bool continuum_done(const fs::path& dir) { return fs::exists(dir / "continuum" / "summary.json"); }

bool point_done(const fs::path& dir, const silo::SweepSpec& spec) {
  return (!spec.dem || dem_done(dir)) && (!spec.continuum || continuum_done(dir));
}

nlohmann::json rheology_note(const silo::Case& c, const std::string& source) {
  return {{"source", source}, {"mu_s", c.rheology.mu_s}, {"mu_2", c.rheology.mu_2}, {"I0", c.rheology.I0}};
}

// The point's compare/summary.json from its two summaries.
void compare_point(const fs::path& dir, const silo::Case& c) {
  auto cmp = silo::compare_summaries(silo::read_json_file(dir / "dem" / "summary.json"),
                                     silo::read_json_file(dir / "continuum" / "summary.json"));
  cmp["rheology"] = rheology_note(c, "the case's [rheology]");
  silo::write_file_atomically(dir / "compare" / "summary.json", cmp.dump(2) + "\n");
  for (const auto& w : cmp["warnings"]) std::cerr << "warning: " << dir.string() << "/compare: " << w.get<std::string>() << "\n";
}

nlohmann::json listing(const silo::SweepSpec& spec, const fs::path& sweep_dir, bool calibrated) {
  nlohmann::json j;
  j["sweep_file"] = fs::absolute(spec.file).lexically_normal().string();
  j["base_case"] = fs::absolute(spec.base).lexically_normal().string();
  j["set"] = spec.set;
  j["continuum"] = spec.continuum;
  j["dem"] = spec.dem;
  j["calibrated"] = calibrated;  // POINT/continuum_calibrated/ and calibration/ (sweep --calibrated)
  j["orifice"] = spec.orifice;
  j["fill_height"] = spec.fill_height;
  if (spec.cross) j["cross"] = {{"orifice", spec.cross->orifice}, {"fill_height", spec.cross->fill_height}};
  if (!spec.vary.empty()) {  // an unvaried sweep's listing stays as it was
    j["vary"] = nlohmann::json::array();
    for (const auto& a : spec.vary) j["vary"].push_back({{"key", a.key}, {"values", a.values}});
    j["combine"] = spec.combine;
  }
  j["fits"] = "compare/fits.json";
  j["points"] = nlohmann::json::array();
  for (const auto& p : spec.points) {
    nlohmann::json e = {{"orifice", p.orifice}, {"fill_height", p.fill_height}, {"dir", p.dir},
                        {"done", point_done(sweep_dir / p.dir, spec)}};
    if (!spec.vary.empty()) e["varied"] = p.varied;
    j["points"].push_back(std::move(e));
  }
  return j;
}

class Log {
 public:
  void line(const std::string& text) {
    std::lock_guard lock(mutex_);
    std::cout << text << std::endl;
  }
  // The summary's warnings on stderr, each prefixed with `who`.
  void warnings(const std::string& who, const nlohmann::json& summary) {
    if (!summary.contains("warnings")) return;
    std::lock_guard lock(mutex_);
    for (const auto& w : summary["warnings"]) std::cerr << "warning: " << who << ": " << w.get<std::string>() << "\n";
  }

 private:
  std::mutex mutex_;
};

// ", contact.friction = 0.5, ..." of a point's varied values; empty when nothing is varied.
std::string varied_text(const nlohmann::json& varied) {
  std::string out;
  for (const auto& [key, v] : varied.items()) out += ", " + key + " = " + silo::sweep_value_text(v);
  return out;
}

std::string label(const silo::SweepPoint& p) {
  std::ostringstream s;
  s << "point H = " << p.fill_height << ", D = " << p.orifice << varied_text(p.varied);
  return s.str();
}

// " (steady)" or " (NOT steady)" of a continuum summary. One out-of-line function rather than
// json::value at each call: g++ 12 warns of a null dereference inside json::value<bool> once it
// is inlined in several places (-Wnull-dereference).
std::string steadiness(const nlohmann::json& summary) {
  const auto it = summary.find("converged");
  return it != summary.end() && it->is_boolean() && it->get<bool>() ? " (steady)" : " (NOT steady)";
}

std::string value(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return "n/a";
  std::ostringstream s;
  s << j[key].get<double>();
  return s.str();
}

// " (rank 3)" under mpirun with several ranks; empty otherwise.
std::string on_rank(const Session& s) { return s.size > 1 ? " (rank " + std::to_string(s.rank) + ")" : ""; }

// The DEM runs of the sweep still to do, with their costs: every run of a point whose DEM is not
// done, less the runs already finished (their .done files; a checkpointed run is priced whole).
std::vector<silo::SweepRunTask> pending_dem_runs(const silo::SweepSpec& spec, const fs::path& sweep_dir) {
  std::vector<silo::SweepRunTask> tasks;
  if (!spec.dem) return tasks;
  for (std::size_t k = 0; k < spec.points.size(); ++k) {
    const fs::path dir = sweep_dir / spec.points[k].dir;
    if (dem_done(dir)) continue;
    const silo::Case& c = spec.points[k].c;
    // The grains as the run fills them (grains.count or the paper's packing; `siloflow check`
    // prints the same n_particles), for the settle cap, the transient and the averaging window.
    const double cost = silo::run_particle_steps(static_cast<double>(silo::dem::grain_count(c)),
                                                 c.dem.settle_time + c.dem.transient_time + c.dem.average_time,
                                                 c.dem.dt);
    for (std::int64_t r = 0; r < c.dem.runs; ++r)
      if (!silo::dem::run_finished(dir, r)) tasks.push_back({k, r, cost});
  }
  return tasks;
}

void run_dem_task(const silo::SweepSpec& spec, const silo::SweepRunTask& t, const fs::path& sweep_dir,
                  const Session& s, int threads_per_run, silo::Progress* progress, Log& log) {
  const auto& p = spec.points[t.point];
  const std::string what = label(p) + ": DEM run " + std::to_string(t.run + 1) + "/" + std::to_string(p.c.dem.runs);
  log.line(what + " started" + on_rank(s));
  const auto t0 = std::chrono::steady_clock::now();
  const silo::dem::EnsembleControl control{sweep_dir / p.dir, true, p.c.dem.checkpoint_interval, s.stop, 0, 1,
                                           threads_per_run};
  silo::dem::run_into(p.c, t.run, progress, control);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log.line(what + " done in " + silo::format_duration(sec) + on_rank(s));
}

void run_point_continuum(const silo::SweepPoint& p, const fs::path& dir, Log& log, const std::atomic<bool>* stop) {
  log.line(label(p) + ": continuum started");
  std::ostringstream progress;  // the solver's progress lines would interleave with the DEM's
  const auto result = silo::continuum::run(p.c, progress, nullptr, stop);  // silo::Interrupted: nothing written
  silo::continuum::write_outputs(result, p.c, dir);
  log.line(label(p) + ": continuum done, m_f " + value(result.summary, "mass_flow_rate") +
           steadiness(result.summary));
  log.warnings(label(p) + " continuum", result.summary);
}

// Stage 1 on this rank: its share of the sweep's DEM runs (assign_largest_first over the ranks,
// compare/sweep/sweep_assignment.hpp) on `jobs` threads, and its continuum points (k % size).
// Throws the first failure (Interrupted after checkpointing).
void run_points(const silo::SweepSpec& spec, const fs::path& sweep_dir, const SweepArgs& a,
                const Session& s) {
  // Every rank looks at the finished runs before any rank writes one (the barrier), so that all
  // compute the same assignment: a run seen finished by one rank and not by another would be run
  // twice or not at all.
  const auto tasks = pending_dem_runs(spec, sweep_dir);
  if (s.mpi && s.size > 1) MPI_Barrier(MPI_COMM_WORLD);
  const std::vector<silo::SweepRunTask> dem_pending =
      silo::assign_largest_first(tasks, s.size).ranks[static_cast<std::size_t>(s.rank)];
  std::vector<std::size_t> cont_pending;
  for (std::size_t k = 0; k < spec.points.size(); ++k) {
    if (static_cast<int>(k % static_cast<std::size_t>(s.size)) != s.rank) continue;
    if (spec.continuum && !continuum_done(sweep_dir / spec.points[k].dir)) cont_pending.push_back(k);
  }
  Log log;
  if (dem_pending.empty() && cont_pending.empty()) return;
  log.line("sweep: rank " + std::to_string(s.rank) + " runs " + std::to_string(dem_pending.size()) +
           " DEM run(s) and " + std::to_string(cont_pending.size()) + " continuum point(s) on " +
           std::to_string(a.jobs) + " thread(s)");
  // The run's progress lines only where one run at a time writes them: they do not name the point,
  // and hundreds of ranks would bury the started/done lines.
  silo::Progress progress(std::cerr);
  const bool show_progress = a.jobs == 1 && s.size == 1;
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  auto fail = [&](std::exception_ptr e) {
    std::lock_guard lock(failure_mutex);
    if (!failure) failure = e;
  };
  auto failed = [&] {
    std::lock_guard lock(failure_mutex);
    return failure != nullptr;
  };
  // The threads take the rank's runs in its largest-first order, each the next one.
  auto dem_worker = [&] {
    for (std::size_t i = next++; i < dem_pending.size(); i = next++) {
      if (failed() || (s.stop && s.stop->load())) return;
      try {
        run_dem_task(spec, dem_pending[i], sweep_dir, s, a.threads_per_run, show_progress ? &progress : nullptr, log);
      } catch (...) {
        fail(std::current_exception());
        return;
      }
    }
  };
  // With continuum work the main thread solves it first and then joins the DEM workers, so
  // jobs - 1 helper threads are started; without, jobs - 1 as well (the main thread is a worker).
  std::vector<std::thread> pool;
  const std::size_t jobs = static_cast<std::size_t>(a.jobs);
  const std::size_t helpers = cont_pending.empty() ? std::min(jobs, std::max<std::size_t>(dem_pending.size(), 1)) - 1
                                                : std::min(jobs - 1, dem_pending.size());
  for (std::size_t t = 0; t < helpers; ++t) pool.emplace_back(dem_worker);
  if (!cont_pending.empty()) {
    try {
      for (std::size_t k : cont_pending) {
        if (failed() || (s.stop && s.stop->load())) break;
        const auto& p = spec.points[k];
        run_point_continuum(p, sweep_dir / p.dir, log, s.stop);
      }
    } catch (...) {
      fail(std::current_exception());
    }
  }
  dem_worker();
  for (auto& t : pool) t.join();
  bool stopped = s.stop && s.stop->load();
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const silo::dem::Interrupted&) {
      throw;
    } catch (const silo::Interrupted&) {  // a continuum solve stopped (it wrote nothing): the sweep's stop
      stopped = true;
    }
  }
  if (stopped)
    throw silo::dem::Interrupted("sweep stopped; the finished points and DEM runs are kept and the DEM runs "
                                 "in progress were checkpointed");
}

// Stage 2, once every rank's runs are finished: the DEM ensemble of each of this rank's points
// (k % size) whose DEM is not done, assembled from its runs' files by the serial ensemble's code in
// run order (dem/summary.json and fields.h5 as `siloflow dem` writes them), then its restart files
// removed. Throws the first failure.
void merge_points(const silo::SweepSpec& spec, const fs::path& sweep_dir, const Session& s) {
  if (!spec.dem) return;
  Log log;
  for (std::size_t k = 0; k < spec.points.size(); ++k) {
    if (static_cast<int>(k % static_cast<std::size_t>(s.size)) != s.rank) continue;
    const auto& p = spec.points[k];
    const fs::path dir = sweep_dir / p.dir;
    if (dem_done(dir)) continue;
    const auto e = silo::dem::ensemble_of_finished_runs(p.c, dir);
    const auto summary = silo::dem::summary_json(p.c, e);
    silo::dem::write_outputs(dir, p.c, e, summary);
    silo::dem::remove_restart_files(dir);
    log.line(label(p) + ": DEM done (" + std::to_string(p.c.dem.runs) + " run(s), " +
             silo::format_duration(e.wall_seconds) + " of runs), m_f " + value(summary, "mass_flow_rate") +
             " +- " + value(summary, "mass_flow_rate_stderr") + ", y_t0 " + value(summary, "y_t_axis"));
    log.warnings(label(p) + " DEM", summary);
  }
}

// The calibrated continuum of a point is done when its summary records the current calibration:
// its kind, model and parameters (a sweep that gained DEM points recalibrates, and a sweep run
// with another --target or --model solves again).
bool calibrated_done(const fs::path& dir, const AppliedCalibration& cal) {
  const fs::path f = dir / "continuum_calibrated" / "summary.json";
  if (!fs::exists(f)) return false;
  const auto j = silo::read_json_file(f);
  return j.contains("rheology") && j["rheology"].value("calibration", nlohmann::json()) == cal.identity();
}

std::string calibration_source(std::size_t points) {
  return "calibrated from the pooled DEM fields of the sweep's " + std::to_string(points) +
         " point(s) (SWEEPDIR/calibration/)";
}

// Stage 2 of `sweep --calibrated`, after every point's DEM is done on every rank: the chosen
// calibration over all points (the old mu(I) fit on rank 0 and broadcast; a model's cell
// calibration of the pooled fields; or its discharge calibration, collective), then this rank's
// points solved with its parameters into POINT/continuum_calibrated/, one after another (PETSc is
// not thread-safe). Returns the calibration for the summaries; throws when it cannot fit.
AppliedCalibration calibrated_points(const silo::SweepSpec& spec, const fs::path& sweep_dir, const Session& s,
                                     const SweepArgs& a, const CalibrationChoice& choice) {
  std::vector<fs::path> dirs;
  for (const auto& p : spec.points) dirs.push_back(sweep_dir / p.dir);
  const AppliedCalibration cal =
      choice.legacy()
          ? legacy_calibration(calibrate_on_rank0(dirs, sweep_dir, s.rank, s.mpi && s.size > 1, a.calibration),
                               calibration_source(spec.points.size()))
          : calibrate_as_chosen(sweep_dir, dirs, choice, a.calibration, s);
  if (!cal.ok) throw std::runtime_error("the calibration cannot fit: " + cal.message);
  Log log;
  for (std::size_t k = 0; k < spec.points.size(); ++k) {
    if (static_cast<int>(k % static_cast<std::size_t>(s.size)) != s.rank) continue;
    if (s.stop && s.stop->load())
      throw silo::dem::Interrupted("sweep stopped; the finished calibrated points are kept");
    const auto& p = spec.points[k];
    const fs::path dir = sweep_dir / p.dir;
    if (calibrated_done(dir, cal)) continue;
    const silo::Case c = cal.applied_to(p.c);
    silo::continuum::validate(c);
    log.line(label(p) + ": calibrated continuum started");
    std::ostringstream progress;
    auto result = silo::continuum::run(c, progress, nullptr, s.stop);
    // The model and all its parameters as run, with the calibration's source and identity over them.
    result.summary["rheology"].update(rheology_note(c, cal.source));
    result.summary["rheology"]["calibration"] = cal.identity();
    silo::continuum::write_outputs(result, c, dir, "continuum_calibrated");
    log.line(label(p) + ": calibrated continuum done, m_f " + value(result.summary, "mass_flow_rate") +
             steadiness(result.summary));
    log.warnings(label(p) + " calibrated continuum", result.summary);
  }
  return cal;
}

// calibrated_points, a continuum solve's stop (the calibration's or a point's) said as the sweep's.
AppliedCalibration run_calibrated_points(const silo::SweepSpec& spec, const fs::path& sweep_dir, const Session& s,
                                         const SweepArgs& a, const CalibrationChoice& choice) {
  try {
    return calibrated_points(spec, sweep_dir, s, a, choice);
  } catch (const silo::dem::Interrupted&) {
    throw;
  } catch (const silo::Interrupted& e) {
    throw silo::dem::Interrupted(std::string(e.what()) + "; sweep stopped; the finished calibrated points are kept");
  }
}

// Every rank reaches the reduction, also after a failure, so no rank waits forever. Rethrows this
// rank's failure; returns false (rank 0 says so) when only another rank failed.
bool all_ranks_ok(const std::exception_ptr& failure, const Session& s) {
  if (s.mpi && s.size > 1) {
    int ok = failure ? 0 : 1, all_ok = 0;
    MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (failure) std::rethrow_exception(failure);
    if (!all_ok && s.rank == 0) std::cerr << "error: another MPI rank failed; its points are not done\n";
    return all_ok != 0;
  }
  if (failure) std::rethrow_exception(failure);
  return true;
}

// The fitted C', k and K of one set of fits (a sweep's, or one group's) on stdout.
void print_fits(const nlohmann::json& fits) {
  for (const char* side : {"dem", "continuum", "continuum_calibrated"}) {
    if (!fits.contains("beverloo") || !fits["beverloo"].contains(side)) continue;
    for (const auto& e : fits["beverloo"][side])
      std::cout << "  " << side << " Beverloo H = " << e["fill_height"] << ": C' "
                << e["C_prime"]["value"] << " +- " << e["C_prime"]["stderr"] << ", k " << e["k"]["value"]
                << " +- " << e["k"]["stderr"] << (e.contains("reason") ? " (" + e["reason"].get<std::string>() + ")" : "")
                << "\n";
    for (const auto& e : fits["janssen"][side])
      std::cout << "  " << side << " Janssen D = " << e["orifice"] << ": K_base " << e["base"]["K"]["value"]
                << " +- " << e["base"]["K"]["stderr"] << ", K_transition " << e["transition"]["K"]["value"]
                << " +- " << e["transition"]["K"]["stderr"] << "\n";
  }
}

// "H250_D9 run 3": a run as the dry run lists it, numbered from 1 as in the progress lines.
std::string task_text(const silo::SweepSpec& spec, const silo::SweepRunTask& t) {
  return fs::path(spec.points[t.point].dir).filename().string() + " run " + std::to_string(t.run + 1);
}

std::string core_hours(double particle_steps) {
  std::ostringstream o;
  o << std::setprecision(3) << particle_steps * silo::kSecondsPerParticleStep / 3600 << " core-hours";
  return o.str();
}

// The DEM runs still to do spread over `ranks` ranks of `threads` threads, as a sweep under
// `mpirun -np ranks` would spread them, and the expected makespan at kSecondsPerParticleStep.
void print_assignment(const silo::SweepSpec& spec, const fs::path& sweep_dir, int ranks, int threads) {
  const auto tasks = pending_dem_runs(spec, sweep_dir);
  double total = 0;
  for (const auto& t : tasks) total += t.cost;
  std::cout << "DEM runs to do: " << tasks.size() << ", " << std::setprecision(3) << total << " particle-steps ("
            << core_hours(total) << " at " << silo::kSecondsPerParticleStep * 1e9
            << " ns per particle-step, compare/sweep/sweep_assignment.hpp)\n";
  if (tasks.empty()) return;
  const auto a = silo::assign_largest_first(tasks, ranks);
  std::cout << "assignment over " << ranks << " rank(s) x " << threads << " thread(s), largest first:\n";
  int idle = 0;
  for (std::size_t r = 0; r < a.ranks.size(); ++r) {
    if (a.ranks[r].empty()) {
      ++idle;
      continue;
    }
    std::cout << "  rank " << r << ":";
    for (std::size_t k = 0; k < a.ranks[r].size(); ++k) std::cout << (k ? ", " : " ") << task_text(spec, a.ranks[r][k]);
    std::cout << "  (" << a.ranks[r].size() << " run(s), "
              << silo::format_duration(silo::finish_time(a.ranks[r], threads) * silo::kSecondsPerParticleStep) << ")\n";
  }
  if (idle > 0) std::cout << "  " << idle << " rank(s) without a DEM run\n";
  const auto m = silo::makespan(a, threads);
  const double seconds = m.cost * silo::kSecondsPerParticleStep;
  std::cout << "expected makespan: " << silo::format_duration(seconds) << " (" << std::setprecision(4) << seconds
            << " s, on rank " << m.rank << "); efficiency " << std::setprecision(3)
            << 100 * total / (m.cost * ranks * threads) << " % (the runs' core time / (" << ranks << " x "
            << threads << " cores x makespan)); DEM runs only (the continuum solves, point k on rank k % "
            << ranks << ", add minutes each)\n";
}

// `sweep --dry-run`: the points, whether each is done, and the assignment of the DEM runs to do.
void print_dry_run(const silo::SweepSpec& spec, const fs::path& sweep_dir, const SweepArgs& a, const Session& s,
                   bool calibrated) {
  std::size_t done = 0;
  for (const auto& p : spec.points) {
    const bool d = point_done(sweep_dir / p.dir, spec);
    done += d ? 1 : 0;
    std::cout << (sweep_dir / p.dir).string() << "  H = " << p.fill_height << ", D = " << p.orifice
              << varied_text(p.varied) << ", "
              << (spec.dem ? std::to_string(p.c.dem.runs) + " run(s) of " + std::to_string(silo::dem::grain_count(p.c)) + " grains"
                           : std::string("continuum only"))
              << (d ? "  done" : "  to run") << "\n";
  }
  std::cout << "sweep '" << spec.file.string() << "' is valid: " << spec.points.size() << " point(s), "
            << done << " done; ";
  if (!spec.vary.empty()) std::cout << spec.vary.size() << " varied key(s) (" << spec.combine << "); ";
  std::cout << "DEM " << (spec.dem ? "on" : "off") << "; continuum " << (spec.continuum ? "on" : "off")
            << "; calibrated continuum " << (calibrated ? "on" : "off") << "\n";
  if (spec.dem) print_assignment(spec, sweep_dir, a.dry_run_ranks > 0 ? a.dry_run_ranks : s.size, a.jobs);
}

}  // namespace

std::vector<fs::path> sweep_point_dirs(const fs::path& sweep_dir) {
  const nlohmann::json j = silo::read_json_file(sweep_dir / "sweep.json");
  std::vector<fs::path> dirs;
  for (const auto& p : j.at("points")) {
    const fs::path d(p.at("dir").get<std::string>());
    dirs.push_back(d.is_absolute() ? d : sweep_dir / d);
  }
  return dirs;
}

int cmd_sweep(const SweepArgs& a, const Session& s) {
  // -np belongs to the dry run: a real sweep has the ranks mpirun gives it.
  if (a.ranks_option && a.ranks_option->count() > 0) {
    if (!a.dry_run)
      throw silo::CaseError("command line", "-np", "only with --dry-run (a sweep runs on the ranks of mpirun -np)");
    if (a.dry_run_ranks < 1)
      throw silo::CaseError("command line", "-np", "must be at least 1, not " + std::to_string(a.dry_run_ranks));
  }
  const silo::SweepSpec spec = silo::load_sweep(a.file, a.overrides);
  const bool calibrated = a.calibrated || spec.calibrated;
  if (calibrated && !spec.dem)
    throw silo::CaseError(spec.file.string(), "--calibrated",
                          "the calibration needs the DEM's fields: not with sweep.dem = false");
  if (calibrated) check_calibration_options(a.calibration, "calibration-");
  CalibrationChoice choice = a.choice;
  check_calibration_choice(choice, calibrated);
  for (const auto& p : spec.points) {
    silo::dem::validate(p.c);
    if (spec.continuum) silo::continuum::validate(p.c);
  }
  const fs::path sweep_dir = a.out.empty() ? fs::path("out") / spec.name : fs::path(a.out);
  for (const auto& p : spec.points) {
    const fs::path existing = sweep_dir / p.dir / "case.toml";
    if (fs::exists(existing) && !silo::same_case_text(read_text(existing), p.c))
      throw silo::CaseError(spec.file.string(), "sweep",
                            (sweep_dir / p.dir).string() + " holds results of a different case (its "
                            "case.toml differs from this point's); remove it or choose another --out");
  }
  if (a.dry_run) {
    if (s.rank == 0) print_dry_run(spec, sweep_dir, a, s, calibrated);
    return 0;
  }
  const auto lock = lock_output_dir(sweep_dir, s);  // before anything is written; collective
  if (s.rank == 0) {
    silo::write_file_atomically(sweep_dir / "sweep.json", listing(spec, sweep_dir, calibrated).dump(2) + "\n");
    for (const auto& p : spec.points)  // what the point's results are of, before any rank runs it
      if (!point_done(sweep_dir / p.dir, spec) && !fs::exists(sweep_dir / p.dir / "case.toml"))
        silo::write_file_atomically(sweep_dir / p.dir / "case.toml", silo::case_to_toml(p.c));
  }

  // One PETSc session for both stages (PETSc cannot be initialised twice). Under mpirun each rank
  // solves its own points: PETSc on MPI_COMM_SELF, set before PetscInitialize.
  std::optional<silo::continuum::PetscSession> petsc;
  if (spec.continuum || calibrated) {
    if (s.mpi && s.size > 1) PETSC_COMM_WORLD = MPI_COMM_SELF;
    petsc.emplace(s.petsc_argc, s.petsc_argv);
  }
  std::exception_ptr failure;
  try {
    run_points(spec, sweep_dir, a, s);
  } catch (...) {
    failure = std::current_exception();
  }
  if (!all_ranks_ok(failure, s)) return 1;
  try {
    merge_points(spec, sweep_dir, s);
  } catch (...) {
    failure = std::current_exception();
  }
  if (!all_ranks_ok(failure, s)) return 1;
  std::optional<AppliedCalibration> calibration;
  if (calibrated) {
    try {
      calibration = run_calibrated_points(spec, sweep_dir, s, a, choice);
    } catch (...) {
      failure = std::current_exception();
    }
    if (!all_ranks_ok(failure, s)) return 1;
  }
  if (s.rank != 0) return 0;

  std::vector<silo::SweepPointResult> results;
  for (const auto& p : spec.points) {
    const fs::path dir = sweep_dir / p.dir;
    if (spec.continuum && dem_done(dir) && continuum_done(dir) && !fs::exists(dir / "compare" / "summary.json"))
      compare_point(dir, p.c);
    results.push_back(silo::load_sweep_point(dir, p.orifice, p.fill_height, p.c.silo.width,
                                             p.c.contact.wall_friction, p.c.coarse_graining.critical_gradient));
    results.back().dir = p.dir;
    results.back().varied = p.varied;
  }
  const auto fits = silo::sweep_fits(results);
  auto comparison = silo::sweep_comparison(fits);
  if (!spec.points.empty()) comparison["rheology"] = rheology_note(spec.points.front().c, "the case's [rheology]");
  // A varied rheology key gives each group its own mu(I): recorded beside its numbers.
  if (comparison.contains("groups"))
    for (auto& g : comparison["groups"])
      for (const auto& p : spec.points)
        if (p.varied == g["varied"]) {
          g["rheology"] = rheology_note(p.c, "the case's [rheology] with the group's varied values");
          break;
        }
  if (calibration) {
    comparison["calibrated"] = silo::sweep_comparison(fits, "continuum_calibrated");
    comparison["calibrated"]["rheology"] = calibration->summary_note(calibration->applied_to(spec.points.front().c));
  }
  // The verdict over every model run of the sweep (docs/physics.md section 14), when it has a DEM
  // side; a sweep with varied keys mixes cases, so it has none.
  if (spec.dem && spec.vary.empty()) {
    std::vector<fs::path> dirs;
    for (const auto& p : spec.points)
      if (dem_done(sweep_dir / p.dir)) dirs.push_back(sweep_dir / p.dir);
    if (!dirs.empty()) {
      try {
        comparison["verdict"] = silo::summary_verdict(sweep_dir, dirs, silo::find_verdict_runs(sweep_dir, dirs),
                                                      silo::continuum::verdict_run_curves);
      } catch (const std::exception& e) {
        std::cerr << "warning: sweep: no verdict: " << e.what() << "\n";
      }
    }
  }
  auto reasons = silo::sweep_comparison_null_reasons();  // with its "calibrated" part
  for (auto& r : silo::verdict_null_reasons("verdict.")) reasons.push_back(std::move(r));
  silo::explain_nulls(comparison, reasons);
  silo::write_file_atomically(sweep_dir / "compare" / "fits.json", fits.dump(2) + "\n");
  silo::write_file_atomically(sweep_dir / "compare" / "summary.json", comparison.dump(2) + "\n");
  for (const nlohmann::json* j : {&fits, static_cast<const nlohmann::json*>(&comparison)})
    for (const auto& w : j->at("warnings")) std::cerr << "warning: sweep: " << w.get<std::string>() << "\n";
  silo::write_file_atomically(sweep_dir / "sweep.json", listing(spec, sweep_dir, calibrated).dump(2) + "\n");
  std::cout << "sweep: " << spec.points.size() << " point(s) done; wrote "
            << (sweep_dir / "compare" / "fits.json").string() << ", summary.json, "
            << (sweep_dir / "sweep.json").string() << "\n";
  if (fits.contains("groups"))
    for (const auto& g : fits["groups"]) {
      std::cout << "group " << varied_text(g["varied"]).substr(2) << ":\n";
      print_fits(g);
    }
  else
    print_fits(fits);
  if (!a.report) return 0;
  const int report = run_report(sweep_dir);
  if (report == 0) std::cout << "report: " << (sweep_dir / "report.html").string() << "\n";
  return report == 0 ? 0 : 1;
}

}  // namespace siloapp
