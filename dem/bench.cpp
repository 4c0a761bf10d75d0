#include "dem/bench.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <optional>
#include <time.h>  // clock_gettime (POSIX)
#include <thread>

#include "compare/case/case_file.hpp"
#include "dem/discharge_run.hpp"
#include "dem/fill.hpp"

namespace silo::dem {

std::vector<BenchSilo> bench_silos(const BenchOptions& o) {
  const std::vector<BenchSilo> all = {{"demo", 40, 50, 14, o.settle_time, o.warmup_time, 1.0},
                                      {"paper", 40, o.fill_height, o.orifice, o.settle_time, o.warmup_time, 1.0},
                                      {"wide", 400, 250, 14, 3, 0.5, 1.0 / 3}};
  if (o.only.empty()) return all;
  std::vector<BenchSilo> chosen;
  for (const BenchSilo& b : all)
    if (std::find(o.only.begin(), o.only.end(), b.name) != o.only.end()) chosen.push_back(b);
  return chosen;
}

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Timed {
  double wall = 0, cpu = 0, pair_steps = 0;
  std::int64_t steps = 0, builds = 0;
};

// `steps` steps of s, timed by the wall clock and by this thread's CPU clock (on a shared machine
// the CPU clock leaves out the time other processes had the core).
Timed time_steps(SiloSystem& s, std::int64_t steps) {
  Timed t;
  const auto builds0 = s.neighbors().builds;
  const auto w0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_seconds();
  const double pair_steps0 = s.listed_pair_steps();
  s.advance_steps(steps);  // as the runs step (SiloSystem::advance)
  t.pair_steps = s.listed_pair_steps() - pair_steps0;  // what the pair kernel looped over
  t.cpu = thread_cpu_seconds() - c0;
  t.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  t.steps = steps;
  t.builds = s.neighbors().builds - builds0;
  return t;
}

}  // namespace

nlohmann::json bench_silo(const BenchSilo& b, const BenchOptions& o, Progress* progress,
                          unsigned all_cores) {
  Case c;
  c.name = "bench-" + b.name;
  c.silo.width = b.width;
  c.silo.fill_height = b.fill_height;
  c.silo.orifice = b.orifice;
  c.dem.settle_time = b.settle_time;
  const std::uint64_t seed = run_seed(c.dem.seed, 0);
  SiloSystem s(c, loose_fill(c, seed), seed);
  bool settled = false;
  settle(s, c, settled, progress, c.name);
  s.open_orifice();
  s.advance(b.warmup_time);
  const auto steps = static_cast<std::int64_t>(std::llround(b.time_scale * o.timed_time / s.dt()));
  // Copies of the discharging silo for the all-cores run, taken before the one-core window.
  std::vector<SiloSystem> copies(all_cores > 1 ? all_cores : 0, s);
  // And one copy for one run on every core (SiloSystem::set_threads).
  std::optional<SiloSystem> threaded;
  if (all_cores > 1) threaded.emplace(s);
  const Timed t = time_steps(s, steps);
  const double n = static_cast<double>(s.particles().size());
  const double particle_steps = n * static_cast<double>(t.steps);
  if (progress) progress->finish(c.name);
  nlohmann::json j;
  j["name"] = b.name;
  j["case"] = {{"width", c.silo.width}, {"orifice", c.silo.orifice},
               {"fill_height", c.silo.fill_height}, {"dt", c.dem.dt}, {"skin", c.dem.skin}};
  j["n_particles"] = s.particles().size();
  j["settled"] = settled;
  j["timed_steps"] = t.steps;
  j["timed_seconds"] = t.wall;
  j["timed_cpu_seconds"] = t.cpu;
  j["neighbor_builds"] = t.builds;
  j["particle_steps_per_second"] = particle_steps / t.wall;
  j["particle_steps_per_cpu_second"] = particle_steps / t.cpu;
  j["ns_per_particle_step_cpu"] = 1e9 * t.cpu / particle_steps;
  j["pairs_per_grain"] = t.pair_steps / particle_steps;
  j["ns_per_pair_cpu"] = 1e9 * t.cpu / t.pair_steps;
  j["kernel"] = kernel_name(s.kernel_variant());
  if (!copies.empty()) {
    // Independent copies on every core at once (an ensemble's throughput): wall clock of the
    // slowest, all particle-steps.
    std::vector<Timed> times(copies.size());
    const auto w0 = std::chrono::steady_clock::now();
    {
      std::vector<std::jthread> threads;
      for (std::size_t k = 0; k < copies.size(); ++k)
        threads.emplace_back([&, k] { times[k] = time_steps(copies[k], steps); });
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    j["all_cores"] = {{"threads", copies.size()},
                      {"timed_seconds", wall},
                      {"particle_steps_per_second",
                       particle_steps * static_cast<double>(copies.size()) / wall}};
  }
  if (threaded) {
    // One run on every core: wall clock (the team's CPU time is spread over its threads), the
    // speed-up over the one-core run above, and whether it reached the same state bit for bit.
    SiloSystem& r = *threaded;
    r.set_threads(static_cast<int>(all_cores));
    const Timed tt = time_steps(r, steps);
    const Particles &pa = s.particles(), &pb = r.particles();
    const bool same = pa.x == pb.x && pa.y == pb.y && pa.vx == pb.vx && pa.vy == pb.vy && pa.omega == pb.omega &&
                      pa.fx == pb.fx && pa.fy == pb.fy && pa.torque == pb.torque && pa.id == pb.id &&
                      s.steps() == r.steps() && s.reinserted() == r.reinserted();
    j["one_run_all_cores"] = {{"threads", all_cores},
                              {"timed_seconds", tt.wall},
                              {"particle_steps_per_second", particle_steps / tt.wall},
                              {"speedup", t.wall / tt.wall},
                              {"identical_to_one_thread", same}};
  }
  return j;
}

nlohmann::json run_benchmark(const BenchOptions& o, Progress* progress) {
  nlohmann::json j, silos = nlohmann::json::array();
  double lo = 0, hi = 0;
  for (const BenchSilo& b : bench_silos(o)) {
    silos.push_back(bench_silo(b, o, progress, b.name == "paper" ? std::thread::hardware_concurrency() : 1));
    const double cost = silos.back()["ns_per_particle_step_cpu"].get<double>();
    lo = silos.size() == 1 ? cost : std::min(lo, cost);
    hi = std::max(hi, cost);
    if (b.name == "paper") {
      for (const char* key : {"case", "n_particles", "settled", "timed_steps", "timed_seconds",
                              "timed_cpu_seconds", "neighbor_builds", "particle_steps_per_second",
                              "particle_steps_per_cpu_second", "kernel", "all_cores", "one_run_all_cores"})
        j[key] = silos.back()[key];
    }
  }
  j["silos"] = silos;
  j["cost_spread"] = hi / lo;  // largest / smallest CPU ns per particle-step over the silos
  j["threads"] = 1;
  j["hardware_concurrency"] = std::thread::hardware_concurrency();
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  j["date"] = date;
  return j;
}

}  // namespace silo::dem
