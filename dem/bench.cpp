#include "dem/bench.hpp"

#include <chrono>
#include <thread>

#include "compare/case/case_file.hpp"
#include "dem/discharge_run.hpp"
#include "dem/fill.hpp"

namespace silo::dem {

nlohmann::json run_benchmark(const BenchOptions& o, Progress* progress) {
  Case c;
  c.name = "bench";
  c.silo.fill_height = o.fill_height;
  c.silo.orifice = o.orifice;
  c.dem.settle_time = o.settle_time;
  const std::uint64_t seed = run_seed(c.dem.seed, 0);
  SiloSystem s(c, loose_fill(c, seed), seed);
  bool settled = false;
  settle(s, c, settled, progress, "bench");
  s.open_orifice();
  s.advance(o.warmup_time);
  const auto steps0 = s.steps();
  const auto builds0 = s.neighbors().builds;
  const auto t0 = std::chrono::steady_clock::now();
  s.advance(o.timed_time);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto steps = s.steps() - steps0;
  const double n = static_cast<double>(s.particles().size());
  if (progress) progress->finish("bench");
  nlohmann::json j;
  j["case"] = {{"width", c.silo.width}, {"orifice", c.silo.orifice},
               {"fill_height", c.silo.fill_height}, {"dt", c.dem.dt}, {"skin", c.dem.skin}};
  j["n_particles"] = s.particles().size();
  j["settled"] = settled;
  j["timed_steps"] = steps;
  j["timed_seconds"] = seconds;
  j["neighbor_builds"] = s.neighbors().builds - builds0;
  j["particle_steps_per_second"] = n * static_cast<double>(steps) / seconds;
  j["threads"] = 1;
  j["hardware_concurrency"] = std::thread::hardware_concurrency();
  return j;
}

}  // namespace silo::dem
