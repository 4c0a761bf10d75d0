// The DEM throughput benchmark (docs/performance.md): steady discharge of three silos on one core,
// settling excluded. For each: particle-steps per second of the timed window, ns per
// particle-step and per listed pair, listed pairs per grain, list builds; the kernel variant; and
// how flat the cost per particle-step stays with N; the paper case also on every core at once
// (independent copies). The top-level figures are the paper case's (H = 250, D = 14, N = 10920).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/io/progress.hpp"

namespace silo::dem {

struct BenchSilo {
  std::string name;
  double width, fill_height, orifice;
  double settle_time;  // settling cap [sqrt(d/g)]
  double warmup_time;  // discharge before timing [sqrt(d/g)]
  double time_scale;   // the timed window is time_scale * BenchOptions::timed_time
};

struct BenchOptions {
  double fill_height = 250, orifice = 14;
  double warmup_time = 2;    // discharge before timing [sqrt(d/g)]
  double timed_time = 3;     // timed discharge of the paper case [sqrt(d/g)]
  double settle_time = 40;   // settling cap [sqrt(d/g)]
  std::vector<std::string> only;  // the silos to run by name (demo, paper, wide); empty: all
};

// The demo silo (N = 2150), the paper case (fill_height, orifice of `o`; N = 10920) and a wide silo
// W = 400, H = 250 (N ~ 109,000): settled for at most 3 sqrt(d/g) (the loose fill has compacted by
// then; settling fully would cost more than the rest of the benchmark), 0.5 of discharge, then a
// third of the paper case's window timed. With o.only, those of them only.
std::vector<BenchSilo> bench_silos(const BenchOptions& o);

// One silo on one core (particle_steps_per_second by the wall clock, particle_steps_per_cpu_second by
// the thread's CPU clock, etc.); with all_cores > 1 also that many copies of it at once.
nlohmann::json bench_silo(const BenchSilo& b, const BenchOptions& o, Progress* progress,
                          unsigned all_cores);

// Every silo of bench_silos; the paper case's figures also at the top level.
nlohmann::json run_benchmark(const BenchOptions& o, Progress* progress);

}  // namespace silo::dem
