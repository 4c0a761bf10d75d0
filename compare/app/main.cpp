// siloflow: DEM and continuum (mu(I), compressible mu(I)-Phi(I), nonlocal fluidity) silo discharge, side by side.
// Exit codes: 0 success, 2 invalid input (case file, --set, command line), 1 runtime failure,
// 130 interrupted by SIGINT/SIGTERM (the DEM runs were checkpointed: continue with --resume; a
// continuum solve stops between iterations and writes nothing; one line says what is kept).
#include <CLI/CLI.hpp>
#include <mpi.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "compare/app/cell_calibration_command.hpp"
#include "compare/app/commands.hpp"
#include "compare/app/model_calibration.hpp"
#include "compare/app/result_summary.hpp"
#include "compare/calibration/calibration.hpp"
#include "compare/case/case_file.hpp"
#include "compare/io/json_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/interrupted.hpp"
#include "compare/io/output_lock.hpp"
#include "compare/io/progress.hpp"
#include "compare/io/provenance.hpp"
#include "compare/side_by_side.hpp"
#include "continuum/continuum_run.hpp"
#include "dem/bench.hpp"
#include "dem/dem_run.hpp"

namespace {

constexpr int kInvalidInput = 2;
constexpr int kInterrupted = 130;

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag is set in a signal handler");
// The first SIGINT/SIGTERM asks the long loops to stop (the DEM checkpoints, a continuum solve
// ends at its next iteration) and puts the default action back: a second one (Ctrl-C pressed
// again while a checkpoint or a factorisation is under way) ends the process at once, as if
// siloflow had no handler. std::signal is async-signal-safe from a handler for its own signal.
extern "C" void request_stop(int sig) {
  g_stop.store(true);
  std::signal(sig, SIG_DFL);
}

// MPI is started only under a launcher (mpirun sets these), so plain runs need no MPI runtime.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

struct MpiSession {
  int rank = 0, size = 1;
  bool active = false;
  MpiSession() {
    if (!launched_by_mpi()) return;
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    active = true;
  }
  ~MpiSession() {
    if (active) MPI_Finalize();
  }
};

struct CaseArgs {
  std::string file, out;
  std::vector<std::string> overrides;
  int jobs = 1;
  int threads_per_run = 1;
  bool resume = false;
};

void add_case_args(CLI::App* cmd, CaseArgs& a, bool runs) {
  cmd->add_option("case", a.file, "case file (TOML)")->required();
  cmd->add_option("--set", a.overrides, "override a case key: section.key=value (repeatable)");
  if (!runs) return;
  cmd->add_option("--out", a.out, "output directory (default out/<case name>)");
  cmd->add_option("--jobs,-j", a.jobs, "DEM runs in parallel on this many threads (per MPI rank)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads-per-run", a.threads_per_run,
                  "threads inside each DEM run (the result is the same bit for bit; with fewer runs than "
                  "-j, the spare threads go to the runs anyway)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--resume", a.resume, "continue the DEM runs from their checkpoints in DIR");
}

silo::Case load_validated(const CaseArgs& a, bool continuum) {
  silo::Case c = silo::load_case(a.file, a.overrides);
  silo::dem::validate(c);
  if (continuum) silo::continuum::validate(c);
  return c;
}

std::filesystem::path out_dir(const CaseArgs& a, const silo::Case& c) {
  return a.out.empty() ? std::filesystem::path("out") / c.name : std::filesystem::path(a.out);
}

std::string json_number(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return "n/a";
  std::ostringstream s;
  s << j[key].get<double>();
  return s.str();
}

void print_warnings(const nlohmann::json& summary) {
  if (!summary.contains("warnings")) return;
  for (const auto& w : summary["warnings"]) std::cerr << "warning: " << w.get<std::string>() << "\n";
}

std::string joined(int argc, char** argv) {
  std::string text;
  for (int k = 0; k < argc; ++k) text += (k ? " " : "") + std::string(argv[k]);
  return text;
}

nlohmann::json run_dem(const silo::Case& c, const std::filesystem::path& dir, const CaseArgs& a,
                       const MpiSession& mpi) {
  silo::Progress progress(std::cerr);
  silo::dem::EnsembleControl control{dir, a.resume, c.dem.checkpoint_interval, &g_stop,
                                     mpi.rank, mpi.size, a.threads_per_run};
  const auto ensemble = silo::dem::run_ensemble(c, a.jobs, &progress, control);
  if (mpi.rank != 0) return {};
  auto s = silo::dem::summary_json(c, ensemble);
  silo::dem::write_outputs(dir, c, ensemble, s);
  silo::write_file_atomically(dir / "case.toml", silo::case_to_toml(c));
  silo::dem::remove_restart_files(dir);
  std::cout << "DEM: mass flow rate " << json_number(s, "mass_flow_rate") << " +- "
            << json_number(s, "mass_flow_rate_stderr") << " rho g^1/2 d^3/2 (" << s["runs"]
            << " run(s), " << s["n_particles"] << " grains), phi0 " << json_number(s, "phi0")
            << "\n     y_t0 " << json_number(s, "y_t_axis") << " +- "
            << json_number(s, "y_t_axis_stderr") << " d, sigma_yy(y_t0) "
            << json_number(s, "sigma_yy_at_y_t_axis") << ", base stress "
            << json_number(s, "sigma_yy_base_mean") << " rho g d, phi_bulk "
            << json_number(s, "phi_bulk") << "\n     "
            << json_number(s, "particle_steps_per_second") << " particle-steps/s; wrote "
            << (dir / "dem").string() << "/summary.json, fields.h5\n";
  print_warnings(s);
  return s;
}

// The continuum of `c` into DIR/SIDE/; `calibration` (the calibrated side's identity) is recorded
// in its summary's rheology. DIR/case.toml is the case's own, written with the plain side only.
nlohmann::json run_continuum(const silo::Case& c, const std::filesystem::path& dir, int rank,
                             const std::string& side = "continuum", const nlohmann::json& calibration = {}) {
  silo::continuum::ContinuumResult result;
  try {
    result = silo::continuum::run(c, std::cerr, nullptr, &g_stop);
  } catch (const silo::Interrupted& e) {  // before write_outputs: DIR/SIDE holds what it held
    throw silo::Interrupted(std::string(e.what()) + "; nothing was written to " + (dir / side).string() +
                            " (a solve writes its outputs once it is finished)");
  }
  if (!calibration.is_null()) result.summary["rheology"]["calibration"] = calibration;
  silo::continuum::write_outputs(result, c, dir, side);
  if (rank != 0) return {};
  if (side == "continuum") silo::write_file_atomically(dir / "case.toml", silo::case_to_toml(c));
  const auto& s = result.summary;
  std::cout << "continuum: mass flow rate " << json_number(s, "mass_flow_rate")
            << " rho g^1/2 d^3/2, y_t0 " << json_number(s, "y_t_axis") << " d, sigma_yy(y_t0) "
            << json_number(s, "sigma_yy_at_y_t_axis") << ", base stress "
            << json_number(s, "sigma_yy_base_mean") << " rho g d ("
            << (s.value("converged", false) ? "steady" : "NOT steady") << " after "
            << (s.value("solver", std::string("transient")) == "steady"
                    ? json_number(s, "steps") + " Picard iterations"
                    : json_number(s, "t_end") + " sqrt(d/g)")
            << "); wrote " << (dir / side).string()
            << "/summary.json, fields.h5\n";
  const auto& g = s.at("grid_error");
  if (g.at("reason").is_null()) {
    std::cout << "continuum: discretisation error (abs(q(h) - q(2h)), h = " << json_number(s, "cell_size") << "):";
    for (const char* k : silo::kComparedQuantities)
      std::cout << " " << k << " " << json_number(g.at("quantities").at(k), "error");
    std::cout << "\n";
  }
  print_warnings(s);
  // The summary as written: write_outputs adds the outlet integrals, from the coarse-graining grid
  // (compare/fields/outlet_profile.hpp), which the comparison needs.
  return silo::read_json_file(dir / side / "summary.json");
}

// `run --calibrated` with --target/--model, after the DEM and the continuum with the case's own
// rheology: the chosen calibration of DIR (its one point), then the continuum with its parameters
// into DIR/continuum_calibrated/. Returns compare/summary.json's "calibrated" part (rank 0); the
// calibration's failure is recorded there with its reason (`failed`).
nlohmann::json run_calibrated_side(const silo::Case& c, const std::filesystem::path& dir, const nlohmann::json& dem,
                                   const siloapp::CalibrationChoice& choice, const silo::CalibrationOptions& cells,
                                   const siloapp::Session& session) {
  const auto cal = siloapp::calibrate_as_chosen(dir, {dir}, choice, cells, session);
  if (!cal.ok) {
    if (session.rank == 0) std::cerr << "error: the " << cal.target << " calibration of " << cal.model
                                     << " cannot fit: " << cal.message << "\n";
    return {{"failed", cal.message}, {"rheology", cal.summary_note(c)}};
  }
  const silo::Case calibrated = cal.applied_to(c);
  silo::continuum::validate(calibrated);
  const auto side = run_continuum(calibrated, dir, session.rank, "continuum_calibrated", cal.identity());
  if (session.rank != 0) return {};
  return siloapp::calibrated_comparison(dem, side, cal.summary_note(calibrated));
}

// The DEM's mu(I) fit from DIR/dem/fields.h5 (rank 0), into the case's [rheology] on every rank.
// Returns the note for compare/summary.json. Throws std::runtime_error when it cannot be made or
// gives parameters the continuum cannot use.
nlohmann::json apply_calibration(silo::Case& c, const std::filesystem::path& dir, const MpiSession& mpi,
                                 const silo::CalibrationOptions& options) {
  const auto cal = siloapp::calibrate_on_rank0({dir}, dir, mpi.rank, mpi.active, options);
  const nlohmann::json replaced = {{"mu_s", c.rheology.mu_s}, {"mu_2", c.rheology.mu_2}, {"I0", c.rheology.I0}};
  c.rheology.mu_s = cal.mu_s;
  c.rheology.mu_2 = cal.mu_2;
  c.rheology.I0 = cal.I0;
  return {{"source", "calibrated from " + (dir / "dem" / "fields.h5").string() + " (calibration/)"},
          {"mu_s", cal.mu_s}, {"mu_2", cal.mu_2}, {"I0", cal.I0}, {"calibration", cal.note},
          {"case_rheology", replaced}};
}

// Whether `here` holds on any rank (collective under MPI).
bool any_rank(bool here, const MpiSession& mpi) {
  int v = here ? 1 : 0;
  if (mpi.active && mpi.size > 1) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return v != 0;
}

int cmd_check(const CaseArgs& a) {
  const silo::Case c = load_validated(a, true);
  std::cout << "case '" << c.name << "' is valid\n"
            << silo::case_to_toml(c) << "\n# derived quantities\n"
            << silo::dem::derived_quantities(c).dump(2) << "\n";
  return 0;
}

}  // namespace

namespace siloapp {

std::unique_ptr<silo::OutputLock> lock_output_dir(const std::filesystem::path& dir, const Session& s) {
  std::unique_ptr<silo::OutputLock> lock;
  std::string refusal;
  if (s.rank == 0) {
    try {
      lock = std::make_unique<silo::OutputLock>(dir, s.command);
    } catch (const silo::OutputBusy& e) {
      refusal = e.what();
    }
  }
  if (s.mpi && s.size > 1) {
    int busy = refusal.empty() ? 0 : 1;
    MPI_Bcast(&busy, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (busy && s.rank != 0)
      refusal = "the output directory " + dir.string() + " is in use by another siloflow run (rank 0 names it)";
  }
  if (!refusal.empty()) throw silo::OutputBusy(refusal);
  return lock;
}

int run_report(const std::filesystem::path& dir) {
  ::setenv("SILOFLOW_PROVENANCE", silo::provenance_json().dump().c_str(), 1);
  const std::string cmd = "/usr/bin/python3 '" SILOFLOW_SOURCE_DIR "/compare/report/report.py' '" +
                          dir.string() + "'";
  const int status = std::system(cmd.c_str());
  if (status == -1 || !WIFEXITED(status)) return 1;
  return WEXITSTATUS(status);
}

}  // namespace siloapp

// CLI11 takes one-letter short options only: `-np P` (mpirun's spelling, which `sweep --dry-run`
// mirrors) is read as --np P. Arguments after `--` are PETSc's and are left alone.
namespace {
void spell_np_long(int argc, char** argv) {
  static char long_np[] = "--np";
  for (int k = 1; k < argc; ++k) {
    if (std::string_view(argv[k]) == "--") return;
    if (std::string_view(argv[k]) == "-np") argv[k] = long_np;
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"siloflow: 2D silo discharge by DEM and continuum rheology models, compared"};
  app.require_subcommand(1);
  app.set_version_flag("--version", silo::version_line(), "print the version and the git commit it was built from");
  CaseArgs dem_args, cont_args, run_args, check_args;
  std::string report_dir, bench_out;
  silo::dem::BenchOptions bench;
  std::vector<std::string> petsc_args;

  auto* run_cmd = app.add_subcommand("run", "the main job: DEM, continuum, comparison and report");
  add_case_args(run_cmd, run_args, true);
  bool calibrated = false;
  run_cmd->add_flag("--calibrated", calibrated,
                    "run the continuum with the mu(I) calibrated from the DEM's fields (DIR/calibration/)");
  silo::CalibrationOptions run_calibration;
  siloapp::add_calibration_options(run_cmd, run_calibration, "calibration-");
  siloapp::CalibrationChoice run_choice;
  siloapp::add_calibration_choice_options(run_cmd, run_choice);
  siloapp::SweepArgs sweep_args;
  auto* sweep_cmd = app.add_subcommand("sweep", "run a sweep over orifice sizes and/or fill heights, then fit");
  sweep_cmd->add_option("sweep", sweep_args.file, "sweep file (TOML)")->required();
  sweep_cmd->add_option("--out", sweep_args.out, "sweep directory (default out/<sweep file stem>)");
  sweep_cmd->add_option("--jobs,-j", sweep_args.jobs, "DEM runs at once on this process (per MPI rank)")
      ->check(CLI::PositiveNumber);
  sweep_cmd->add_option("--threads-per-run", sweep_args.threads_per_run,
                        "threads inside each DEM run (the result is the same bit for bit)")
      ->check(CLI::PositiveNumber);
  sweep_cmd->add_option("--set", sweep_args.overrides, "override a case key of every point: section.key=value");
  sweep_cmd->add_flag("--dry-run", sweep_args.dry_run,
                      "validate the sweep, list its points (with their varied values) and the assignment of its "
                      "DEM runs to MPI ranks with the expected makespan; run nothing");
  sweep_args.ranks_option = sweep_cmd->add_option(
      "--np", sweep_args.dry_run_ranks,
      "with --dry-run: the MPI ranks to spread the DEM runs over (default: this process's; -np P works too)");
  sweep_cmd->add_flag("--calibrated", sweep_args.calibrated,
                      "also solve each point's continuum with the mu(I) calibrated from the sweep's pooled "
                      "DEM fields (SWEEPDIR/calibration/, POINT/continuum_calibrated/)");
  bool no_report = false;
  sweep_cmd->add_flag("--no-report", no_report, "skip report.py (fits and sweep.json are written)");
  siloapp::add_calibration_options(sweep_cmd, sweep_args.calibration, "calibration-");
  siloapp::add_calibration_choice_options(sweep_cmd, sweep_args.choice);
  std::string calibrate_dir;
  silo::CalibrationOptions calibration_options;
  auto* calibrate_cmd = app.add_subcommand(
      "calibrate", "fit mu(I) to the DEM fields of a result directory, or of a sweep's points pooled");
  calibrate_cmd->add_option("dir", calibrate_dir, "result directory (with dem/fields.h5) or sweep directory")
      ->required();
  siloapp::add_calibration_options(calibrate_cmd, calibration_options, "");
  std::string calibrate_model, calibrate_target;  // both empty: mu(I) cells into DIR/calibration/
  siloapp::DischargeArgs discharge;
  calibrate_cmd->add_option("--target", calibrate_target,
                            "cells (with --model: the default): fit to the DEM's coarse-grained cells; discharge: fit continuum solves of every "
                            "point to the DEM's observables (--targets)")
      ->check(CLI::IsMember({"cells", "discharge"}));
  calibrate_cmd->add_option("--model", calibrate_model,
                            "continuum model to calibrate (" + silo::rheology_model_list() + ") into "
                            "DIR/calibration/MODEL/ (discharge: default the points' rheology.model); without "
                            "--model and --target, mu(I) from the cells into DIR/calibration/");
  calibrate_cmd->add_option("--targets", discharge.targets,
                            "discharge: observables to reproduce, of m_f, sigma_base, sigma_t, y_t, K (default m_f)")
      ->delimiter(',');
  calibrate_cmd->add_option("--free", discharge.free,
                            "discharge: case keys to fit (default: the model's first two, e.g. rheology.mu_2, "
                            "rheology.mu_s; fewer when there are fewer residuals)")
      ->delimiter(',');
  calibrate_cmd->add_option("--bound", discharge.bounds, "discharge: KEY=LO:HI, bounds of a free key (repeatable)");
  calibrate_cmd->add_option("--start", discharge.start,
                            "discharge: start from the model's cell calibration (cells, if made), the case's values "
                            "(case), or a TOML file with the free keys (a [rheology] block)")
      ->capture_default_str();
  calibrate_cmd->add_option("--search-cell-size", discharge.search_cell_size,
                            "discharge: cell size of the search's solves [d] (default: each point's); the result is "
                            "solved again on the point's grid")
      ->check(CLI::PositiveNumber);
  calibrate_cmd->add_option("--with", discharge.with,
                            "discharge: further result or sweep directories whose points join DIR's in one fit "
                            "(written to DIR/calibration/MODEL+NAME/, NAME each directory's name; K per directory "
                            "and orifice)");
  calibrate_cmd->add_option("--max-iterations", discharge.max_iterations, "discharge: most trust-region iterations")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  calibrate_cmd->add_option("--jacobian", discharge.jacobian,
                            "discharge: broyden (finite differences at the start and the solution, Broyden's update "
                            "between: no solves) or fd (finite differences at every accepted step)")
      ->capture_default_str()->check(CLI::IsMember({"broyden", "fd"}));
  siloapp::CellCalibrationArgs cell_calibration_args;
  siloapp::add_cell_calibration_options(calibrate_cmd, cell_calibration_args);
  std::string reanalyse_dir;
  auto* reanalyse_cmd = app.add_subcommand(
      "reanalyse", "recompute the transition point and the stresses at it from the fields files of a "
                   "result or sweep directory (nothing is rerun)");
  reanalyse_cmd->add_option("dir", reanalyse_dir, "result or sweep directory")->required();
  siloapp::FitWallArgs fit_wall_args;
  auto* fit_wall_cmd = siloapp::add_fit_wall_command(app, fit_wall_args);
  siloapp::BenchContinuumArgs bench_continuum_args;
  auto* bench_continuum_cmd = siloapp::add_bench_continuum_command(app, bench_continuum_args);
  auto* dem_cmd = app.add_subcommand("dem", "run the DEM ensemble of a case");
  add_case_args(dem_cmd, dem_args, true);
  auto* cont_cmd = app.add_subcommand("continuum", "run the continuum solver of a case (the model of [rheology] model)");
  add_case_args(cont_cmd, cont_args, true);
  // Arguments the command does not know are PETSc options (e.g. -visc_ksp_type gmres), passed on
  // to the PETSc options database; put them after `--` to keep them apart.
  for (auto* cmd : {run_cmd, cont_cmd}) cmd->allow_extras();
  app.allow_extras();  // extras after `--` are collected by the top-level app
  auto* check_cmd = app.add_subcommand("check", "validate a case and print derived quantities");
  add_case_args(check_cmd, check_args, false);
  auto* keys_cmd = app.add_subcommand("keys", "list every case key with unit, default and range");
  auto* report_cmd = app.add_subcommand("report", "figures and report.html of a result directory");
  report_cmd->add_option("dir", report_dir, "result directory")->required();
  auto* bench_cmd = app.add_subcommand("bench", "DEM throughput on the paper case H = 250, D = 14");
  bench_cmd->add_option("--out", bench_out, "directory for bench.json (default out/bench)");
  bench_cmd->add_option("--timed-time", bench.timed_time, "timed discharge [sqrt(d/g)]")
      ->check(CLI::PositiveNumber);
  bench_cmd->add_option("--only", bench.only, "run only these silos (demo, paper, wide; default all)")
      ->check(CLI::IsMember({"demo", "paper", "wide"}));

  spell_np_long(argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kInvalidInput;
  }

  const bool takes_petsc = *run_cmd || *cont_cmd;
  if (!takes_petsc && !app.remaining().empty()) {
    std::cerr << "error: unexpected arguments: " << app.remaining().front() << "\n";
    return kInvalidInput;
  }
  for (auto* cmd : {run_cmd, cont_cmd})
    if (*cmd)
      for (const auto& a : cmd->remaining()) petsc_args.push_back(a);
  for (const auto& a : app.remaining()) petsc_args.push_back(a);
  for (const auto& a : petsc_args) {
    if (a.empty() || a[0] != '-') continue;
    if (a.rfind("--", 0) == 0 && a != "--") {
      std::cerr << "error: unknown option '" << a << "' (PETSc options start with a single dash)\n";
      return kInvalidInput;
    }
  }
  MpiSession mpi;
  const std::string command = joined(argc, argv);
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  // PETSc reads its options from an argv of its own: the program name and the extra arguments.
  std::vector<char*> petsc_argv{argv[0]};
  for (auto& s : petsc_args) petsc_argv.push_back(s.data());
  int petsc_argc = static_cast<int>(petsc_argv.size());
  petsc_argv.push_back(nullptr);  // argv[argc] == NULL, as MPI_Init expects
  char** petsc_argv_ptr = petsc_argv.data();
  const siloapp::Session session{mpi.rank, mpi.size, mpi.active, &g_stop, &petsc_argc, &petsc_argv_ptr, command};
  // The lock of the output directory: taken after the input is validated, before anything is
  // written, held until the command returns.
  std::unique_ptr<silo::OutputLock> lock;
  auto lock_dir = [&](const std::filesystem::path& dir) { lock = siloapp::lock_output_dir(dir, session); };
  // Commands that read a result directory lock it only if it exists (they say when it does not);
  // they run on rank 0 alone, so the lock is not collective.
  auto lock_existing = [&](const std::filesystem::path& dir) {
    siloapp::Session alone = session;
    alone.mpi = false;
    if (std::filesystem::is_directory(dir)) lock = siloapp::lock_output_dir(dir, alone);
  };

  try {
    if (*check_cmd) return cmd_check(check_args);
    if (*keys_cmd) {
      for (const auto& k : silo::case_schema())
        std::cout << k.section << "." << k.key << "  [" << k.unit << "]  default "
                  << k.default_value << "  range " << k.range << "  " << k.description << "\n";
      return 0;
    }
    if (*report_cmd) {
      if (mpi.rank != 0) return 0;
      lock_existing(report_dir);
      return siloapp::run_report(report_dir);
    }
    if (*sweep_cmd) {
      sweep_args.report = !no_report;
      return siloapp::cmd_sweep(sweep_args, session);
    }
    if (*calibrate_cmd && calibrate_target == "discharge") {
      discharge.dir = calibrate_dir;
      discharge.model = calibrate_model;
      return siloapp::cmd_calibrate_discharge(discharge, session);
    }
    if (*calibrate_cmd) {
      if (mpi.rank != 0) return 0;
      siloapp::check_calibration_options(calibration_options, "");
      const bool by_model = siloapp::check_cell_calibration_args(calibrate_model, calibrate_target, cell_calibration_args);
      const auto dirs = siloapp::calibration_dirs(calibrate_dir);
      lock_existing(calibrate_dir);
      if (by_model)
        return siloapp::cmd_calibrate_cells(dirs, calibrate_dir, calibrate_model, calibration_options,
                                            cell_calibration_args);
      const auto r = silo::calibrate_result_dirs(dirs, calibrate_dir, calibration_options);
      std::cout << "calibrate: mu_s " << r.fit.mu_s.value << " +- " << r.fit.mu_s.error << ", mu_2 "
                << r.fit.mu_2.value << " +- " << r.fit.mu_2.error << ", I0 " << r.fit.I0.value << " +- "
                << r.fit.I0.error << " (" << r.cells_used << " cells, I in [" << r.fit.I_min << ", "
                << r.fit.I_max << "], chi2/dof " << r.fit.status.chi2 / static_cast<double>(std::max<std::size_t>(r.fit.status.dof, 1))
                << ")\nwrote " << (std::filesystem::path(calibrate_dir) / "calibration").string()
                << "/rheology.toml, calibration.json\n";
      if (!r.fit.status.converged) std::cerr << "warning: the fit did not converge: " << r.fit.status.message << "\n";
      return 0;
    }
    if (*reanalyse_cmd) {
      if (mpi.rank != 0) return 0;
      lock_existing(reanalyse_dir);
      return siloapp::cmd_reanalyse(reanalyse_dir);
    }
    if (*fit_wall_cmd) return mpi.rank == 0 ? siloapp::cmd_fit_wall(fit_wall_args) : 0;
    if (*dem_cmd) {
      const silo::Case c = load_validated(dem_args, false);
      lock_dir(out_dir(dem_args, c));
      run_dem(c, out_dir(dem_args, c), dem_args, mpi);
      return 0;
    }
    if (*cont_cmd) {
      const silo::Case c = load_validated(cont_args, true);
      lock_dir(out_dir(cont_args, c));
      silo::continuum::PetscSession petsc(&petsc_argc, &petsc_argv_ptr);
      try {
        run_continuum(c, out_dir(cont_args, c), mpi.rank);
      } catch (const silo::Interrupted& e) {
        throw silo::Interrupted(std::string(e.what()) + "; the same command solves it again");
      }
      return 0;
    }
    if (*run_cmd) {
      if (calibrated) siloapp::check_calibration_options(run_calibration, "calibration-");
      siloapp::check_calibration_choice(run_choice, calibrated);
      silo::Case c = load_validated(run_args, true);
      const auto dir = out_dir(run_args, c);
      lock_dir(dir);
      const auto dem = run_dem(c, dir, run_args, mpi);
      nlohmann::json rheology = {{"source", "the case's [rheology]"}, {"mu_s", c.rheology.mu_s},
                                 {"mu_2", c.rheology.mu_2}, {"I0", c.rheology.I0}};
      if (!c.rheology_from.empty()) rheology["from"] = c.rheology_from;
      const bool by_model = calibrated && !run_choice.legacy();
      if (calibrated && !by_model) rheology = apply_calibration(c, dir, mpi, run_calibration);
      nlohmann::json continuum, calibrated_side;
      try {
        silo::continuum::PetscSession petsc(&petsc_argc, &petsc_argv_ptr);
        // The steady solver runs whole on each rank and stops there alone: the ranks agree before
        // the calibration's collectives, so that a rank stopped by itself leaves none waiting.
        std::string stopped;
        try {
          continuum = run_continuum(c, dir, mpi.rank);
        } catch (const silo::Interrupted& e) {
          stopped = e.what();
        }
        if (any_rank(!stopped.empty(), mpi))
          throw silo::Interrupted(stopped.empty() ? "another MPI rank was stopped" : stopped);
        if (by_model) calibrated_side = run_calibrated_side(c, dir, dem, run_choice, run_calibration, session);
      } catch (const silo::Interrupted& e) {  // the DEM is finished; the run stopped after it
        throw silo::Interrupted(std::string(e.what()) + "; the finished DEM in " + (dir / "dem").string() +
                                " is kept and compare/ was not written (the same command runs the DEM again)");
      }
      const bool calibration_failed = calibrated_side.contains("failed");
      if (mpi.rank != 0) return calibration_failed ? 1 : 0;
      auto comparison = silo::compare_summaries(dem, continuum);
      comparison["rheology"] = rheology;
      if (by_model) comparison["calibrated"] = calibrated_side;
      // The verdict over the run's continua (docs/physics.md section 14). Plain --calibrated ran
      // DIR/continuum with the cell-calibrated mu(I): its run is labelled so.
      siloapp::VerdictLabels labels;
      if (calibrated && !by_model)
        labels[{"case", c.rheology.model}] = c.rheology.model + " (mu(I) calibrated from the cells, calibration/)";
      siloapp::complete_result_summary(dir, comparison, dem, true, labels);
      silo::write_file_atomically(dir / "compare" / "summary.json", comparison.dump(2) + "\n");
      print_warnings(comparison);
      std::cout << "compare: wrote " << (dir / "compare" / "summary.json").string() << "\n";
      const int report = siloapp::run_report(dir);
      if (report == 0) std::cout << "report: " << (dir / "report.html").string() << "\n";
      return report == 0 && !calibration_failed ? 0 : 1;
    }
    if (*bench_continuum_cmd) {
      bench_continuum_args.stop = &g_stop;
      silo::continuum::PetscSession petsc(&petsc_argc, &petsc_argv_ptr);
      return siloapp::cmd_bench_continuum(bench_continuum_args);
    }
    if (*bench_cmd) {
      const std::filesystem::path dir = bench_out.empty() ? "out/bench" : bench_out;
      lock_dir(dir);
      silo::Progress progress(std::cerr);
      auto result = silo::dem::run_benchmark(bench, &progress);
      result["provenance"] = silo::provenance_json();  // which build the throughput is of
      silo::write_file_atomically(dir / "bench.json", result.dump(2) + "\n");
      for (const auto& sj : result["silos"])
        std::cout << "bench: " << sj["name"].get<std::string>() << ", " << sj["n_particles"] << " grains: "
                  << sj["particle_steps_per_second"].get<double>() << " particle-steps/s on one core\n";
      if (result.contains("one_run_all_cores") && result["one_run_all_cores"].is_object()) {
        const auto& r = result["one_run_all_cores"];
        std::cout << "bench: one run on " << r["threads"] << " threads: " << r["particle_steps_per_second"].get<double>()
                  << " particle-steps/s, " << r["speedup"].get<double>() << "x, "
                  << (r["identical_to_one_thread"].get<bool>() ? "the same state bit for bit" : "NOT the same state")
                  << "\n";
      }
      std::cout << "wrote " << (dir / "bench.json").string() << "\n";
      return 0;
    }
  } catch (const silo::CaseError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kInvalidInput;
  } catch (const silo::OutputBusy& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kInvalidInput;
  } catch (const silo::dem::Interrupted& e) {
    std::cerr << "interrupted: " << e.what() << "\ncontinue with the same command"
              << (*sweep_cmd ? "" : " and --resume") << "\n";
    return kInterrupted;
  } catch (const silo::Interrupted& e) {  // a continuum solve: the message says what is kept
    if (mpi.rank == 0) std::cerr << "interrupted: " << e.what() << "\n";
    return kInterrupted;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
