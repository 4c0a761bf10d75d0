// The DEM throughput benchmark: the paper case H = 250, D = 14 (N = 10920) in steady discharge on
// one core, settling excluded. Reports particle-steps per second of the timed discharge window.
#pragma once

#include <nlohmann/json.hpp>

#include "compare/io/progress.hpp"

namespace silo::dem {

struct BenchOptions {
  double fill_height = 250, orifice = 14;
  double warmup_time = 2;    // discharge before timing [sqrt(d/g)]
  double timed_time = 3;     // timed discharge [sqrt(d/g)]
  double settle_time = 40;   // settling cap [sqrt(d/g)]
};

nlohmann::json run_benchmark(const BenchOptions& o, Progress* progress);

}  // namespace silo::dem
