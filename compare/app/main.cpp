// siloflow: DEM and mu(I) continuum silo discharge, side by side.
// Exit codes: 0 success, 2 invalid input (case file, --set, command line), 1 runtime failure.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/progress.hpp"
#include "dem/bench.hpp"
#include "dem/dem_run.hpp"

namespace {

constexpr int kInvalidInput = 2;

struct CaseArgs {
  std::string file;
  std::string out;
  std::vector<std::string> overrides;
  int jobs = 1;
};

void add_case_args(CLI::App* cmd, CaseArgs& a, bool with_out) {
  cmd->add_option("case", a.file, "case file (TOML)")->required();
  cmd->add_option("--set", a.overrides, "override a case key: section.key=value (repeatable)");
  if (with_out) cmd->add_option("--out", a.out, "output directory (default out/<case name>)");
}

silo::Case load_validated(const CaseArgs& a) {
  silo::Case c = silo::load_case(a.file, a.overrides);
  silo::dem::validate(c);
  return c;
}

std::filesystem::path out_dir(const CaseArgs& a, const silo::Case& c) {
  return a.out.empty() ? std::filesystem::path("out") / c.name : std::filesystem::path(a.out);
}

void print_dem_summary(const nlohmann::json& s) {
  std::cout << "DEM: mass flow rate " << s["mass_flow_rate"].get<double>() << " +- "
            << s["mass_flow_rate_stderr"].get<double>() << " rho g^1/2 d^3/2 (" << s["runs"]
            << " run(s), " << s["n_particles"] << " grains), phi0 " << s["phi0"].get<double>()
            << ", " << s["particle_steps_per_second"].get<double>() << " particle-steps/s\n"
            << "     y_t0 " << s["y_t_axis"] << " +- " << s["y_t_axis_stderr"] << ", sigma_yy(y_t0) "
            << s["sigma_yy_at_y_t_axis"] << ", base stress " << s["sigma_yy_base_mean"]
            << ", phi_bulk " << s["phi_bulk"] << "\n";
  for (const auto& w : s["warnings"]) std::cerr << "warning: " << w.get<std::string>() << "\n";
}

nlohmann::json run_dem(const silo::Case& c, const std::filesystem::path& dir, int jobs) {
  silo::Progress progress(std::cerr);
  const auto ensemble = silo::dem::run_ensemble(c, jobs, &progress);
  auto summary = silo::dem::summary_json(c, ensemble);
  silo::dem::write_outputs(dir, c, ensemble, summary);
  silo::write_file_atomically(dir / "case.toml", silo::case_to_toml(c));
  print_dem_summary(summary);
  std::cout << "wrote " << (dir / "dem" / "summary.json").string() << " and fields.h5\n";
  return summary;
}

int cmd_check(const CaseArgs& a) {
  const silo::Case c = load_validated(a);
  std::cout << "case '" << c.name << "' is valid\n";
  std::cout << silo::case_to_toml(c) << "\n# derived quantities\n"
            << silo::dem::derived_quantities(c).dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"siloflow: 2D silo discharge by DEM and mu(I) continuum, compared"};
  app.require_subcommand(1);
  CaseArgs dem_args, run_args, check_args;
  std::string bench_out;
  silo::dem::BenchOptions bench;

  auto* dem_cmd = app.add_subcommand("dem", "run the DEM ensemble of a case");
  add_case_args(dem_cmd, dem_args, true);
  dem_cmd->add_option("--jobs,-j", dem_args.jobs, "runs in parallel on this many threads")
      ->check(CLI::PositiveNumber);
  auto* run_cmd = app.add_subcommand("run", "the main job: DEM, continuum, comparison and report");
  add_case_args(run_cmd, run_args, true);
  run_cmd->add_option("--jobs,-j", run_args.jobs, "DEM runs in parallel on this many threads")
      ->check(CLI::PositiveNumber);
  auto* check_cmd = app.add_subcommand("check", "validate a case and print derived quantities");
  add_case_args(check_cmd, check_args, false);
  auto* keys_cmd = app.add_subcommand("keys", "list every case key with unit, default and range");
  auto* bench_cmd = app.add_subcommand("bench", "DEM throughput on the paper case H = 250, D = 14");
  bench_cmd->add_option("--out", bench_out, "directory for bench.json (default out/bench)");
  bench_cmd->add_option("--timed-time", bench.timed_time, "timed discharge [sqrt(d/g)]")
      ->check(CLI::PositiveNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kInvalidInput;
  }

  try {
    if (*check_cmd) return cmd_check(check_args);
    if (*keys_cmd) {
      for (const auto& k : silo::case_schema())
        std::cout << k.section << "." << k.key << "  [" << k.unit << "]  default " << k.default_value
                  << "  range " << k.range << "  " << k.description << "\n";
      return 0;
    }
    if (*dem_cmd) {
      const silo::Case c = load_validated(dem_args);
      run_dem(c, out_dir(dem_args, c), dem_args.jobs);
      return 0;
    }
    if (*run_cmd) {
      const silo::Case c = load_validated(run_args);
      const auto dir = out_dir(run_args, c);
      run_dem(c, dir, run_args.jobs);
      std::cout << "skipped: the continuum solver, the comparison and the report are not built "
                   "yet; only the DEM part ran\n";
      return 0;
    }
    if (*bench_cmd) {
      silo::Progress progress(std::cerr);
      const auto result = silo::dem::run_benchmark(bench, &progress);
      const std::filesystem::path dir = bench_out.empty() ? "out/bench" : bench_out;
      silo::write_file_atomically(dir / "bench.json", result.dump(2) + "\n");
      std::cout << "bench: " << result["n_particles"] << " grains, "
                << result["particle_steps_per_second"].get<double>()
                << " particle-steps/s on one core\nwrote " << (dir / "bench.json").string() << "\n";
      return 0;
    }
  } catch (const silo::CaseError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
