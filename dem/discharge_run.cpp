#include "dem/discharge_run.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "compare/stats/block_average.hpp"
#include "dem/fill.hpp"

namespace silo::dem {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Area of the part of a disk (radius r, centre at signed distance h inside a straight edge)
// that lies beyond the edge: the circular segment r^2 acos(h/r) - h sqrt(r^2 - h^2).
double segment_beyond(double r, double h) {
  if (h >= r) return 0;
  if (h <= -r) return std::numbers::pi * r * r;
  return r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h);
}

}  // namespace

std::uint64_t run_seed(std::int64_t base_seed, std::int64_t run_index) {
  // splitmix64 of (seed, run): independent streams for neighbouring seeds and runs.
  std::uint64_t z = static_cast<std::uint64_t>(base_seed) * 0x9E3779B97F4A7C15ULL +
                    static_cast<std::uint64_t>(run_index) + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double packing_fraction_in_box(const Particles& p, double x0, double x1, double y0, double y1) {
  double area = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i], x = p.x[i], y = p.y[i];
    if (x < x0 - r || x > x1 + r || y < y0 - r || y > y1 + r) continue;
    double a = std::numbers::pi * r * r;
    a -= segment_beyond(r, x - x0) + segment_beyond(r, x1 - x) + segment_beyond(r, y - y0) +
         segment_beyond(r, y1 - y);
    area += std::max(a, 0.0);
  }
  return area / ((x1 - x0) * (y1 - y0));
}

double settle(SiloSystem& s, const Case& c, bool& settled, Progress* progress,
              const std::string& task) {
  constexpr double kCheckEvery = 0.1;  // [sqrt(d/g)]
  const double threshold = c.dem.settle_energy * mean_grain_mass(c.grains.polydispersity) *
                           static_cast<double>(s.particles().size());
  const double t0 = s.time();
  settled = false;
  const auto wall0 = Clock::now();
  while (s.time() - t0 < c.dem.settle_time) {
    s.advance(kCheckEvery);
    if (progress) {
      const double rate = static_cast<double>(s.particles().size()) * (s.time() - t0) / s.dt() /
                          std::max(seconds_since(wall0), 1e-9);
      progress->update(task, "settle", s.time() - t0, c.dem.settle_time, rate, "particle-steps/s");
    }
    if (s.kinetic_energy() < threshold) {
      settled = true;
      break;
    }
  }
  return s.time() - t0;
}

RunResult run_discharge(const Case& c, std::int64_t run_index, Progress* progress) {
  const auto wall0 = Clock::now();
  RunResult res;
  res.run_index = run_index;
  res.seed = run_seed(c.dem.seed, run_index);
  std::ostringstream task_name;
  task_name << "run " << run_index + 1 << "/" << c.dem.runs;
  const std::string task = task_name.str();

  SiloSystem s(c, loose_fill(c, res.seed), res.seed ^ 0xD1B54A32D192ED03ULL);
  res.n_particles = static_cast<std::int64_t>(s.particles().size());
  res.settle_time_used = settle(s, c, res.settled, progress, task);
  if (!res.settled)
    res.warnings.push_back("kinetic energy per grain still above dem.settle_energy after "
                           "dem.settle_time; the packing was opened unsettled");
  res.settled_height = s.pile_top();
  const double half = c.silo.width / 2;
  res.phi0 = packing_fraction_in_box(s.particles(), -half + 2, half - 2, 2,
                                     std::max(3.0, res.settled_height - 3));

  s.open_orifice();
  const auto discharge_wall0 = Clock::now();
  const std::int64_t discharge_step0 = s.steps();
  auto report = [&](const char* phase, double done, double total) {
    if (!progress) return;
    const double rate = static_cast<double>(res.n_particles) *
                        static_cast<double>(s.steps() - discharge_step0) /
                        std::max(seconds_since(discharge_wall0), 1e-9);
    progress->update(task, phase, done, total, rate, "particle-steps/s");
  };
  const double t_open = s.time();
  while (s.time() - t_open < c.dem.transient_time - 0.5 * s.dt()) {
    s.advance(std::min(c.dem.sample_interval, c.dem.transient_time - (s.time() - t_open)));
    report("transient", s.time() - t_open, c.dem.transient_time);
  }
  s.take_outflow_mass();

  // Steady window: samples every sample_interval; blocks of block_time for the standard error.
  res.window_start = s.time();
  const auto samples = std::llround(c.dem.average_time / c.dem.sample_interval);
  const auto per_block = static_cast<std::size_t>(
      std::max<long long>(1, std::llround(c.dem.block_time / c.dem.sample_interval)));
  double total_mass = 0;
  const FieldGrid grid = coarse_graining_grid(c);
  for (long long k = 0; k < samples; ++k) {
    if (k % static_cast<long long>(per_block) == 0) res.field_blocks.emplace_back(grid);
    s.advance_and_record(c.dem.sample_interval);
    accumulate_snapshot(s, res.field_blocks.back());
    const double m = s.take_outflow_mass();
    total_mass += m;
    res.sample_time.push_back(s.time());
    res.sample_outflow_rate.push_back(m / c.dem.sample_interval);
    report("average", s.time() - res.window_start, c.dem.average_time);
  }
  res.window_end = s.time();
  res.mass_flow_rate = total_mass / (res.window_end - res.window_start);
  const std::size_t blocks = res.sample_outflow_rate.size() / per_block;
  for (std::size_t b = 0; b < blocks; ++b) {
    const auto first = res.sample_outflow_rate.end() - static_cast<long>((blocks - b) * per_block);
    double sum = 0;
    for (auto it = first; it != first + static_cast<long>(per_block); ++it) sum += *it;
    res.block_rates.push_back(sum / static_cast<double>(per_block));
  }
  if (blocks >= 2)
    res.mass_flow_rate_stderr = block_mean_by_length(res.sample_outflow_rate, per_block).std_error;
  if (blocks >= 4) {
    const DriftTest drift = drift_test(res.sample_outflow_rate, per_block);
    res.drift_z = drift.z;
    if (std::fabs(drift.z) > 3) {
      std::ostringstream w;
      w << "flow rate drifts across the steady window: second half " << drift.second_half.mean
        << " vs first half " << drift.first_half.mean << " (" << drift.z
        << " standard errors); lengthen dem.transient_time";
      res.warnings.push_back(w.str());
    }
  } else if (c.silo.orifice > 0) {
    res.warnings.push_back("fewer than 4 blocks in the steady window: no drift test and a rough "
                           "standard error; lengthen dem.average_time or shorten dem.block_time");
  }
  res.steps = s.steps();
  res.discharge_steps = s.steps() - discharge_step0;
  res.reinserted = s.reinserted();
  res.neighbor_builds = s.neighbors().builds;
  res.discharge_wall_seconds = seconds_since(discharge_wall0);
  res.wall_seconds = seconds_since(wall0);
  if (progress) progress->finish(task);
  return res;
}

}  // namespace silo::dem
