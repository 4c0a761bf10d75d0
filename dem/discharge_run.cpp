#include "dem/discharge_run.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <numbers>
#include <sstream>

#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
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

namespace {

constexpr double kSettleChunk = 0.1;  // energy check interval while settling [sqrt(d/g)]

// One chunk of settling; true when the kinetic energy per grain is below dem.settle_energy.
bool settle_chunk(SiloSystem& s, const Case& c) {
  s.advance(kSettleChunk);
  return s.kinetic_energy() < c.dem.settle_energy * mean_grain_mass(c.grains.polydispersity) *
                                  static_cast<double>(s.particles().size());
}

}  // namespace

double settle(SiloSystem& s, const Case& c, bool& settled, Progress* progress,
              const std::string& task) {
  const double t0 = s.time();
  settled = false;
  const auto wall0 = Clock::now();
  while (s.time() - t0 < c.dem.settle_time && !settled) {
    settled = settle_chunk(s, c);
    if (progress) {
      const double rate = static_cast<double>(s.particles().size()) * (s.time() - t0) / s.dt() /
                          std::max(seconds_since(wall0), 1e-9);
      progress->update(task, "settle", s.time() - t0, c.dem.settle_time, rate, "particle-steps/s");
    }
  }
  return s.time() - t0;
}

namespace {

enum class Phase : std::int32_t { settle = 0, transient = 1, average = 2, done = 3 };

// Everything a run needs to continue where it stopped: the system, the phase and the partial
// result. Checkpoints are taken at phase-chunk boundaries, right after SiloSystem::rebuild_now().
struct RunState {
  Phase phase = Phase::settle;
  double phase_start = 0;          // simulation time at the start of the phase
  std::int64_t samples_done = 0;
  std::int64_t discharge_step0 = 0;
  double total_mass = 0;
  double wall_before = 0, discharge_wall_before = 0;  // seconds spent before a resume
  RunResult res;
};

constexpr char kCheckpointMagic[] = "SILOFLOW-DEM-CHECKPOINT-3";  // 2: side-wall sums; 3: wall mobilisation

void save_checkpoint(const std::filesystem::path& file, const Case& c, const RunState& st,
                     const SiloSystem& s, double wall, double discharge_wall) {
  ArchiveWriter w;
  w.put(std::string(kCheckpointMagic));
  w.put(case_to_toml(c));
  w.put(static_cast<std::int32_t>(st.phase));
  w.put(st.phase_start);
  w.put(st.samples_done);
  w.put(st.discharge_step0);
  w.put(st.total_mass);
  w.put(wall);
  w.put(discharge_wall);
  save_run(w, st.res);
  s.save(w);
  write_file_atomically(file, w.bytes());
}

SiloSystem load_checkpoint(const std::filesystem::path& file, const Case& c, RunState& st) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string data = bytes.str();
  ArchiveReader r(data, file.string());
  std::string magic, case_text;
  r.get(magic);
  if (magic != kCheckpointMagic) {
    const std::string family = "SILOFLOW-DEM-CHECKPOINT-";
    if (magic.rfind(family, 0) == 0)
      throw CaseError(file.string(), "(checkpoint)",
                      "written by another siloflow version (format " + magic.substr(family.size()) +
                          ", this build reads " + std::string(kCheckpointMagic).substr(family.size()) +
                          "); remove it to start the run afresh");
    throw CaseError(file.string(), "(checkpoint)", "not a siloflow DEM checkpoint");
  }
  r.get(case_text);
  if (!same_case_text(case_text, c))
    throw CaseError(file.string(), "(checkpoint)",
                    "was written for a different case; resume with the same case and --set values");
  st.phase = static_cast<Phase>(r.get<std::int32_t>());
  st.phase_start = r.get<double>();
  st.samples_done = r.get<std::int64_t>();
  st.discharge_step0 = r.get<std::int64_t>();
  st.total_mass = r.get<double>();
  st.wall_before = r.get<double>();
  st.discharge_wall_before = r.get<double>();
  st.res = load_run(r);
  return SiloSystem::restore(c, r);
}

void finish_statistics(const Case& c, RunResult& res, double total_mass, std::size_t per_block) {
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
}

}  // namespace

RunResult run_discharge(const Case& c, std::int64_t run_index, Progress* progress,
                        const RunControl& control) {
  const auto wall0 = Clock::now();
  std::ostringstream task_name;
  task_name << "run " << run_index + 1 << "/" << c.dem.runs;
  const std::string task = task_name.str();

  RunState st;
  auto make_system = [&]() -> SiloSystem {
    if (!control.checkpoint.empty() && control.resume && std::filesystem::exists(control.checkpoint))
      return load_checkpoint(control.checkpoint, c, st);
    st.res.run_index = run_index;
    st.res.seed = run_seed(c.dem.seed, run_index);
    return SiloSystem(c, loose_fill(c, st.res.seed), st.res.seed ^ 0xD1B54A32D192ED03ULL);
  };
  SiloSystem s = make_system();
  s.set_threads(control.threads);
  RunResult& res = st.res;
  res.n_particles = static_cast<std::int64_t>(s.particles().size());
  const auto samples = std::llround(c.dem.average_time / c.dem.sample_interval);
  const auto per_block = static_cast<std::size_t>(
      std::max<long long>(1, std::llround(c.dem.block_time / c.dem.sample_interval)));
  const CoarseGraining coarse_graining(c);
  Clock::time_point discharge_wall0 = Clock::now();
  auto wall = [&] { return st.wall_before + seconds_since(wall0); };
  auto discharge_wall = [&] {
    return st.phase == Phase::settle ? 0.0 : st.discharge_wall_before + seconds_since(discharge_wall0);
  };
  auto last_checkpoint = Clock::now();

  // Throughput shown in the progress line: steps since this process started the run.
  const std::int64_t steps_at_start = s.steps();
  auto report = [&](const char* phase, double done, double total) {
    if (!progress) return;
    const double rate = static_cast<double>(res.n_particles) *
                        static_cast<double>(s.steps() - steps_at_start) /
                        std::max(seconds_since(wall0), 1e-9);
    progress->update(task, phase, done, total, rate, "particle-steps/s");
  };

  while (st.phase != Phase::done) {
    switch (st.phase) {
      case Phase::settle: {
        const bool calm = settle_chunk(s, c);
        report("settle", s.time() - st.phase_start, c.dem.settle_time);
        if (calm || s.time() - st.phase_start >= c.dem.settle_time - 0.5 * s.dt()) {
          res.settled = calm;
          res.settle_time_used = s.time() - st.phase_start;
          if (!calm)
            res.warnings.push_back("kinetic energy per grain still above dem.settle_energy after "
                                   "dem.settle_time; the packing was opened unsettled");
          res.settled_height = s.surface_height();
          const double half = c.silo.width / 2;
          res.phi0 = packing_fraction_in_box(s.particles(), -half + 2, half - 2, 2,
                                             std::max(3.0, res.settled_height - 3));
          s.open_orifice();
          st.phase = Phase::transient;
          st.phase_start = s.time();
          st.discharge_step0 = s.steps();
          discharge_wall0 = Clock::now();
        }
        break;
      }
      case Phase::transient: {
        const double left = c.dem.transient_time - (s.time() - st.phase_start);
        if (left > 0.5 * s.dt()) {
          s.advance(std::min(c.dem.sample_interval, left));
          report("transient", s.time() - st.phase_start, c.dem.transient_time);
        } else {
          s.take_outflow_mass();
          st.phase = Phase::average;
          st.phase_start = res.window_start = s.time();
        }
        break;
      }
      case Phase::average: {
        if (st.samples_done % static_cast<std::int64_t>(per_block) == 0)
          res.field_blocks.push_back(coarse_graining.empty_sums());
        s.advance_and_record(c.dem.sample_interval);
        coarse_graining.accumulate(s, res.field_blocks.back());
        const double m = s.take_outflow_mass();
        st.total_mass += m;
        res.sample_time.push_back(s.time());
        res.sample_outflow_rate.push_back(m / c.dem.sample_interval);
        report("average", s.time() - res.window_start, c.dem.average_time);
        if (++st.samples_done == samples) {
          res.window_end = s.time();
          finish_statistics(c, res, st.total_mass, per_block);
          st.phase = Phase::done;
        }
        break;
      }
      case Phase::done:
        break;
    }
    if (st.phase == Phase::done) break;
    // Chunk boundary: a rebuild at every boundary (checkpointed or not) keeps an interrupted and
    // resumed run on exactly the trajectory of an uninterrupted one.
    s.rebuild_now();
    if (control.checkpoint.empty()) continue;
    const bool stop = (control.stop && control.stop->load()) || s.time() >= control.stop_at_time;
    const bool due = control.checkpoint_interval > 0 &&
                     seconds_since(last_checkpoint) >= control.checkpoint_interval;
    if (stop || due) {
      save_checkpoint(control.checkpoint, c, st, s, wall(), discharge_wall());
      last_checkpoint = Clock::now();
      if (stop) {
        if (progress) progress->finish(task);
        throw Interrupted("run " + std::to_string(run_index) + " checkpointed to " +
                          control.checkpoint.string());
      }
    }
  }
  res.steps = s.steps();
  res.discharge_steps = s.steps() - st.discharge_step0;
  res.reinserted = s.reinserted();
  res.neighbor_builds = s.neighbors().builds;
  res.discharge_wall_seconds = discharge_wall();
  res.wall_seconds = wall();
  if (progress) progress->finish(task);
  return res;
}

// Serialisation of a run's result (checkpoints, finished-run files, MPI messages).
void save_run(ArchiveWriter& w, const RunResult& r) {
  w.put(r.run_index);
  w.put(r.seed);
  w.put(r.n_particles);
  w.put(r.phi0);
  w.put(r.settled_height);
  w.put(r.settle_time_used);
  w.put(r.settled);
  w.put(r.mass_flow_rate);
  w.put(r.mass_flow_rate_stderr);
  w.put(r.window_start);
  w.put(r.window_end);
  w.put(r.block_rates);
  w.put(r.drift_z);
  w.put(r.sample_time);
  w.put(r.sample_outflow_rate);
  w.put(static_cast<std::uint64_t>(r.field_blocks.size()));
  for (const CoarseSums& b : r.field_blocks) {
    w.put(b.grid);
    w.put(b.cells);
    w.put(b.base_fy);
    w.put(b.wall);
    w.put(static_cast<std::uint64_t>(b.snapshots));
  }
  w.put(r.steps);
  w.put(r.discharge_steps);
  w.put(r.reinserted);
  w.put(r.neighbor_builds);
  w.put(r.wall_seconds);
  w.put(r.discharge_wall_seconds);
  w.put(static_cast<std::uint64_t>(r.warnings.size()));
  for (const auto& text : r.warnings) w.put(text);
}

RunResult load_run(ArchiveReader& rd) {
  RunResult r;
  r.run_index = rd.get<std::int64_t>();
  r.seed = rd.get<std::uint64_t>();
  r.n_particles = rd.get<std::int64_t>();
  r.phi0 = rd.get<double>();
  r.settled_height = rd.get<double>();
  r.settle_time_used = rd.get<double>();
  r.settled = rd.get<bool>();
  r.mass_flow_rate = rd.get<double>();
  r.mass_flow_rate_stderr = rd.get<double>();
  r.window_start = rd.get<double>();
  r.window_end = rd.get<double>();
  rd.get(r.block_rates);
  r.drift_z = rd.get<double>();
  rd.get(r.sample_time);
  rd.get(r.sample_outflow_rate);
  const auto blocks = rd.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < blocks; ++k) {
    CoarseSums b(rd.get<FieldGrid>());
    rd.get(b.cells);
    // The layout is fixed by the number of channels (coarse_graining.hpp, SumsLayout).
    if (b.cells.size() == CoarseSums::channels(SumsLayout::kernel) * b.grid.size())
      b.layout = SumsLayout::kernel;
    else if (b.cells.size() != CoarseSums::channels(SumsLayout::heaviside) * b.grid.size())
      throw std::runtime_error("a DEM run record's cell sums do not match its grid (a damaged file)");
    rd.get(b.base_fy);
    rd.get(b.wall);
    if (b.wall.size() != CoarseSums::wall_size(b.grid.ny))
      throw std::runtime_error("a DEM run record's side-wall sums do not match its grid (a damaged "
                               "file, or one written by an older siloflow)");
    b.snapshots = static_cast<std::size_t>(rd.get<std::uint64_t>());
    r.field_blocks.push_back(std::move(b));
  }
  r.steps = rd.get<std::int64_t>();
  r.discharge_steps = rd.get<std::int64_t>();
  r.reinserted = rd.get<std::int64_t>();
  r.neighbor_builds = rd.get<std::int64_t>();
  r.wall_seconds = rd.get<double>();
  r.discharge_wall_seconds = rd.get<double>();
  const auto warnings = rd.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < warnings; ++k) {
    std::string text;
    rd.get(text);
    r.warnings.push_back(std::move(text));
  }
  return r;
}

}  // namespace silo::dem
