// `siloflow bench-continuum`: the continuum solver's wall times (issue 9 item 3) on one core: every
// rheology model with the steady solver on the demo silo (W 40, D 14, H 50) at cell size 0.5 and
// 0.25 and on the H = 250, D = 14 silo at 0.5, and the transient solver on the demo at 0.5 as the
// baseline. Writes OUT/bench_continuum.json after every run (a partial file survives an
// interruption). Steady runs go the way a user's run goes (continuum.grid_error = true): the solve
// at 2h first, then the case's grid started from it (docs/continuum-numerics.md section 13); the
// wall time is the whole run, both solves included. The "_from_rest" runs solve the case's grid
// alone from rest (continuum.grid_error = false), the comparison for the sequencing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>
#include <unistd.h>

#include <petscsys.h>

#include "compare/app/commands.hpp"
#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/interrupted.hpp"
#include "continuum/continuum_run.hpp"

namespace siloapp {

namespace {

const std::vector<std::string>& kModels = silo::rheology_model_names();

struct BenchRun {
  std::string name, case_file, solver, model;
  double cell_size, target_seconds;  // target: NaN = baseline, no target
  bool sequenced = true;             // continuum.grid_error: the 2h solve first, then h from it
};

std::vector<BenchRun> bench_runs(const std::vector<std::string>& models, bool transient) {
  const std::string demo = SILOFLOW_SOURCE_DIR "/cases/demo.toml";
  const std::string tall = SILOFLOW_SOURCE_DIR "/cases/paper/h250_d14.toml";
  std::vector<BenchRun> runs;
  // Cheapest first, so that an interrupted benchmark has the most runs.
  for (const auto& m : models) runs.push_back({"demo_h0.5_" + m, demo, "steady", m, 0.5, 3});
  for (const auto& m : models)
    runs.push_back({"demo_h0.5_" + m + "_from_rest", demo, "steady", m, 0.5, std::nan(""), false});
  if (transient)
    runs.push_back({"demo_h0.5_transient_mu_of_I", demo, "transient", "mu_of_I", 0.5, std::nan(""), false});
  for (const auto& m : models) runs.push_back({"h250_d14_h0.5_" + m, tall, "steady", m, 0.5, 20});
  for (const auto& m : models) runs.push_back({"demo_h0.25_" + m, demo, "steady", m, 0.25, 30});
  return runs;
}

std::string read_first_line(const char* path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

nlohmann::json machine() {
  char host[256] = {};
  (void)gethostname(host, sizeof host - 1);
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {{"host", host}, {"date_utc", date}, {"hardware_threads", std::thread::hardware_concurrency()},
          {"loadavg", read_first_line("/proc/loadavg")}};
}

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

}  // namespace

CLI::App* add_bench_continuum_command(CLI::App& app, BenchContinuumArgs& args) {
  auto* cmd = app.add_subcommand(
      "bench-continuum", "continuum solver times on one core: every model, steady solver, demo silo at "
                         "h = 0.5 and 0.25, H = 250 at 0.5; the transient solver as baseline");
  cmd->add_option("--models", args.models, "rheology models (default all)")
      ->check(CLI::IsMember(kModels));
  cmd->add_option("--out", args.out, "directory for bench_continuum.json (default out/bench)");
  cmd->add_flag("--no-transient", args.no_transient, "skip the transient baseline");
  cmd->add_option("--only", args.only, "run only these runs (names as in bench_continuum.json)");
  return cmd;
}

int cmd_bench_continuum(const BenchContinuumArgs& args) {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  if (size != 1) throw silo::CaseError("bench-continuum", "mpirun", "the benchmark runs on one rank (one core)");
  const auto runs = bench_runs(args.models.empty() ? kModels : args.models, !args.no_transient);
  for (const auto& o : args.only) {
    bool known = false;
    for (const auto& r : runs) known = known || r.name == o;
    if (!known) throw silo::CaseError("bench-continuum", "--only", "no run named '" + o + "'");
  }
  const std::filesystem::path dir = args.out.empty() ? "out/bench" : args.out;
  nlohmann::json out;
  out["machine_start"] = machine();
  out["command"] = "siloflow bench-continuum";
  out["note"] = "wall: around silo::continuum::run, one MPI rank; sequenced runs (continuum.grid_error = true) "
                "include the solve at 2h that starts the case's grid, _from_rest runs solve the case's grid alone";
  out["runs"] = nlohmann::json::array();
  std::cout << std::left << std::setw(34) << "run" << std::right << std::setw(10) << "wall [s]" << std::setw(9)
            << "target" << std::setw(8) << "iters" << std::setw(6) << "conv" << std::setw(10) << "m_f"
            << std::setw(9) << "y_t0" << "\n";
  for (const auto& r : runs) {
    if (!args.only.empty() && std::find(args.only.begin(), args.only.end(), r.name) == args.only.end()) continue;
    std::ostringstream cs;
    cs << std::setprecision(17) << r.cell_size;
    const silo::Case c = silo::load_case(
        r.case_file, {"continuum.cell_size=" + cs.str(), "continuum.solver=" + r.solver, "rheology.model=" + r.model,
                      std::string("continuum.grid_error=") + (r.sequenced ? "true" : "false")});
    std::ostringstream progress;
    const auto t0 = std::chrono::steady_clock::now();
    silo::continuum::ContinuumResult res;
    try {
      res = silo::continuum::run(c, progress, nullptr, args.stop);
    } catch (const silo::Interrupted& e) {
      throw silo::Interrupted(std::string(e.what()) + " (bench run " + r.name + "); the runs finished before it are in " +
                              (dir / "bench_continuum.json").string() + " (written after every run)");
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& s = res.summary;
    nlohmann::json j;
    j["name"] = r.name;
    j["case"] = std::filesystem::path(r.case_file).filename().string();
    j["width"] = c.silo.width;
    j["orifice"] = c.silo.orifice;
    j["fill_height"] = c.silo.fill_height;
    j["cell_size"] = r.cell_size;
    j["cells"] = s.at("cells");
    j["solver"] = r.solver;
    j["model"] = r.model;
    j["wall_seconds"] = wall;
    j["solver_wall_seconds"] = s.at("wall_seconds");
    j["sequenced"] = r.sequenced;
    if (r.sequenced && s.contains("grid_error") && s.at("grid_error").contains("coarse_wall_seconds")) {
      const auto& g = s.at("grid_error");
      j["coarse_solver_wall_seconds"] = g.at("coarse_wall_seconds");
      j["coarse_iterations"] = g.at("coarse_steps");
      j["fine_solve_started_from"] = g.value("fine_solve_started_from", "");
    }
    j["target_seconds"] = num(r.target_seconds);
    j["within_target"] = std::isfinite(r.target_seconds) ? nlohmann::json(wall <= r.target_seconds) : nullptr;
    j["iterations"] = s.at("steps");
    j["converged"] = s.at("converged");
    j["mass_flow_rate"] = s.at("mass_flow_rate");
    j["y_t_axis"] = s.at("y_t_axis");
    j["loadavg_after"] = read_first_line("/proc/loadavg");
    out["runs"].push_back(j);
    out["machine_end"] = machine();
    if (rank == 0) silo::write_file_atomically(dir / "bench_continuum.json", out.dump(2) + "\n");
    std::cout << std::left << std::setw(34) << r.name << std::right << std::fixed << std::setprecision(2)
              << std::setw(10) << wall << std::setw(9)
              << (std::isfinite(r.target_seconds) ? std::to_string(static_cast<int>(r.target_seconds)) : "-")
              << std::setw(8) << s.at("steps").get<long long>() << std::setw(6)
              << (s.at("converged").get<bool>() ? "yes" : "no") << std::setw(10) << std::setprecision(3)
              << (s.at("mass_flow_rate").is_number() ? s.at("mass_flow_rate").get<double>() : std::nan(""))
              << std::setw(9) << std::setprecision(2)
              << (s.at("y_t_axis").is_number() ? s.at("y_t_axis").get<double>() : std::nan("")) << std::endl;
  }
  std::cout << "wrote " << (dir / "bench_continuum.json").string() << "\n";
  return 0;
}

}  // namespace siloapp
