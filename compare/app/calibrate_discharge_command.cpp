// `siloflow calibrate DIR --target discharge`: a continuum model's parameters fitted to the DEM's
// discharge (compare/calibration/discharge_calibration.hpp), with the continuum solves made here.
//
// The solves of a batch (one parameter set, or the perturbed sets of one Jacobian) are spread
// over the MPI ranks under mpirun, point k on rank k mod size (PETSc is not thread-safe, so the
// parallelism is processes, not threads); each rank keeps the last solution of its points and
// starts the next solve of the point from it (continuum::run_from), which costs a fraction of a
// solve from rest since the parameters move little between solves.
#include "compare/app/commands.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include <toml++/toml.h>

#include "compare/calibration/calibration_consistency.hpp"
#include "compare/calibration/discharge_calibration.hpp"
#include "compare/calibration/verdict.hpp"
#include "compare/case/case_file.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/interrupted.hpp"
#include "compare/io/json_file.hpp"
#include "continuum/continuum_run.hpp"
#include "continuum/rheology_curves.hpp"

namespace siloapp {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMessageBytes = 240;  // a failure's text carried between ranks

class ContinuumBatchSolver {
 public:
  ContinuumBatchSolver(const Session& s, const fs::path& log_dir) : s_(s), log_dir_(log_dir) {}

  std::vector<silo::PointSolution> operator()(const std::vector<silo::SolveRequest>& reqs, const silo::SolvedHook& solved) {
    if (!log_.is_open()) {  // on the first solve: invalid input has written nothing
      fs::create_directories(log_dir_);
      log_.open(log_dir_ / ("solver_rank" + std::to_string(s_.rank) + ".log"), std::ios::app);
    }
    const auto& keys = silo::point_solution_keys();
    const std::size_t stride = 3 + 2 * keys.size();  // converged, wall, iterations, values, errors
    std::vector<double> buf(reqs.size() * stride, 0.0);
    std::vector<char> msg(reqs.size() * kMessageBytes, 0);
    std::map<std::size_t, int> per_point;
    for (const auto& q : reqs) ++per_point[q.point];
    // Every solve of this batch starts from the point's state before it; a point without one (the
    // first batch of a process, e.g. a resumed calibration) starts from its first converged solve
    // of this batch once there is one (a nearby parameter set), not each from rest.
    auto base = warm_;
    // One failed solve rejects a trial step or ends the calibration (BatchSolver's contract), so
    // the rank's later solves of the batch are not made: each would cost up to the solver's
    // iteration limit for nothing (measured: a Janssen trial at mu_s 0.05 spent 600 iterations on
    // its first point, then solved the other six).
    std::string first_failure;
    // A stop request (SIGINT/SIGTERM) is no failure: the solve in progress ends with
    // silo::Interrupted, which is kept here until every rank has reached the reductions below
    // (under mpirun the ranks stop at different solves; one leaving early would leave the others
    // waiting in MPI_Allreduce forever), then thrown on every rank. The solves finished before it
    // are in the cache; the same command makes only the others.
    std::string interrupted;
    for (std::size_t k = 0; k < reqs.size(); ++k) {
      const auto& q = reqs[k];
      if (static_cast<int>(q.point % static_cast<std::size_t>(s_.size)) != s_.rank) continue;
      if (!interrupted.empty()) break;
      double* b = &buf[k * stride];
      if (!first_failure.empty()) {
        const std::string skipped = "not solved: an earlier solve of this batch failed (" + first_failure + ")";
        std::strncpy(&msg[k * kMessageBytes], skipped.c_str(), kMessageBytes - 1);
        continue;
      }
      std::string failure;
      try {
        silo::continuum::SolverState state;
        const auto it = base.find(q.point);
        log_ << "== " << q.key << " point " << q.point << " cell size " << q.c.continuum.cell_size << "\n";
        const silo::continuum::ContinuumResult res =
            q.c.continuum.grid_error || it == base.end() ? silo::continuum::run(q.c, log_, &state, s_.stop)
                                                         : silo::continuum::run_from(q.c, log_, it->second, &state, s_.stop);
        const auto& sm = res.summary;
        const bool converged = sm.value("converged", false);
        b[0] = converged ? 1 : 0;
        b[1] = sm.value("wall_seconds", 0.0);
        b[2] = static_cast<double>(sm.value("steps", 0L));
        for (std::size_t v = 0; v < keys.size(); ++v) {
          const auto& x = sm.contains(keys[v]) ? sm[keys[v]] : nlohmann::json();
          b[3 + v] = x.is_number() ? x.get<double>() : std::nan("");
          const auto e = sm["grid_error"]["quantities"].value(keys[v], nlohmann::json::object());
          b[3 + keys.size() + v] = e.is_object() && e.contains("error") && e["error"].is_number() ? e["error"].get<double>()
                                                                                                : std::nan("");
        }
        if (converged && per_point[q.point] == 1) warm_[q.point] = state;
        if (converged && it == base.end()) base[q.point] = state;
        if (!converged) failure = "did not converge (see " + log_path() + ")";
      } catch (const silo::Interrupted& e) {
        interrupted = e.what();
        log_ << "interrupted: " << interrupted << "\n";
        log_.flush();
        break;  // not a result: nothing recorded, nothing cached
      } catch (const std::exception& e) {
        failure = e.what();
      }
      std::strncpy(&msg[k * kMessageBytes], failure.c_str(), kMessageBytes - 1);
      if (!failure.empty()) first_failure = "point " + std::to_string(q.point) + ": " + failure;
      log_.flush();
      if (solved) solved(k, solution(buf, msg, k));  // cached now: an interruption keeps it
    }
    int stopped = interrupted.empty() ? 0 : 1;
    if (s_.mpi) {
      // Each entry is filled by exactly one rank and zero elsewhere: a sum (and a max over the
      // bytes of the text) gathers them. NaN + 0 stays NaN.
      MPI_Allreduce(MPI_IN_PLACE, buf.data(), static_cast<int>(buf.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
      MPI_Allreduce(MPI_IN_PLACE, msg.data(), static_cast<int>(msg.size()), MPI_CHAR, MPI_MAX, MPI_COMM_WORLD);
      MPI_Allreduce(MPI_IN_PLACE, &stopped, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    }
    if (stopped) {
      const std::string cache = (log_dir_ / "solves").string();
      throw silo::Interrupted((interrupted.empty() ? "another MPI rank was stopped" : interrupted) +
                              "; the finished solves are cached in " + cache);
    }
    std::vector<silo::PointSolution> out(reqs.size());
    for (std::size_t k = 0; k < reqs.size(); ++k) out[k] = solution(buf, msg, k);
    return out;
  }

 private:
  // Request k's solution from the gathered buffers (the layout of operator()).
  static silo::PointSolution solution(const std::vector<double>& buf, const std::vector<char>& msg, std::size_t k) {
    const auto& keys = silo::point_solution_keys();
    const std::size_t stride = 3 + 2 * keys.size();
    const double* b = &buf[k * stride];
    silo::PointSolution o;
    o.converged = b[0] == 1;
    o.wall_seconds = b[1];
    o.iterations = static_cast<long>(b[2]);
    for (std::size_t v = 0; v < keys.size(); ++v) {
      o.value[keys[v]] = b[3 + v];
      o.grid_error[keys[v]] = b[3 + keys.size() + v];
    }
    o.failure = std::string(&msg[k * kMessageBytes]);
    return o;
  }

  const Session& s_;
  fs::path log_dir_;
  std::ofstream log_;
  std::map<std::size_t, silo::continuum::SolverState> warm_;
  std::string log_path() const { return "solver_rank" + std::to_string(s_.rank) + ".log"; }
};

// "key=LO:HI" of --bound.
std::pair<std::string, std::pair<double, double>> parse_bound(const std::string& text) {
  const auto eq = text.find('='), colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    throw silo::CaseError("command line", "--bound", "'" + text + "' is not KEY=LO:HI");
  try {
    return {text.substr(0, eq), {std::stod(text.substr(eq + 1, colon - eq - 1)), std::stod(text.substr(colon + 1))}};
  } catch (const std::exception&) {
    throw silo::CaseError("command line", "--bound", "'" + text + "': LO and HI must be numbers");
  }
}

std::vector<std::string> split_list(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const auto& item : items) {
    std::stringstream ss(item);
    for (std::string t; std::getline(ss, t, ',');)
      if (!t.empty()) out.push_back(t);
  }
  return out;
}

// The value of `key` ("rheology.mu_s") in a [rheology] block file, NaN when absent.
double value_in_block(const fs::path& file, const std::string& key) {
  try {
    const toml::table t = toml::parse_file(file.string());
    const auto dot = key.find('.');
    if (auto v = t[key.substr(0, dot)][key.substr(dot + 1)].value<double>()) return *v;
  } catch (const std::exception& e) {
    throw silo::CaseError(file.string(), key, std::string("cannot read the starting value: ") + e.what());
  }
  return std::nan("");
}

// Whether a cell calibration succeeded (its calibration.json "ok"; files before it had none).
bool cell_calibration_ok(const fs::path& json) {
  try {
    const auto j = silo::read_json_file(json);
    return j.value("ok", true);
  } catch (const std::exception&) {
    return false;
  }
}

// DIR itself (a result directory with dem/summary.json) or the points of a sweep directory.
std::vector<fs::path> discharge_point_dirs(const fs::path& dir) {
  if (fs::exists(dir / "sweep.json")) return sweep_point_dirs(dir);
  if (!fs::exists(dir / "dem" / "summary.json"))
    throw silo::CaseError(dir.string(), "(directory)",
                          "has neither dem/summary.json (a result directory) nor sweep.json (a sweep directory)");
  return {dir};
}

// The last component of a directory path, with or without a trailing slash ("out/sweep/": sweep).
std::string directory_name(const fs::path& dir) {
  const fs::path p = fs::absolute(dir).lexically_normal();
  return p.has_filename() ? p.filename().string() : p.parent_path().filename().string();
}

}  // namespace

int cmd_calibrate_discharge(const DischargeArgs& a, const Session& s) {
  std::unique_ptr<silo::OutputLock> lock;
  std::optional<silo::continuum::PetscSession> petsc;
  try {
    return calibrate_discharge_in(a, s, [&] {
             lock = lock_output_dir(a.dir, s);
             petsc.emplace(s.petsc_argc, s.petsc_argv);
           }).status;
  } catch (const silo::Interrupted& e) {
    throw silo::Interrupted(std::string(e.what()) + "; the same command resumes");
  }
}

DischargeOutcome calibrate_discharge_in(const DischargeArgs& a, const Session& s,
                                        const std::function<void()>& before_solving) {
  const fs::path dir = a.dir;
  // DIR's points, then those of each --with directory; in a joint calibration every point is
  // named SOURCE/POINT (two sweeps both have an H250_D14).
  std::vector<silo::DischargePoint> points;
  std::string joint_suffix;
  for (std::size_t k = 0; k <= a.with.size(); ++k) {
    const fs::path src = k == 0 ? dir : fs::path(a.with[k - 1]);
    const std::string source = directory_name(src);
    for (const auto& q : points)
      if (q.source == source)
        throw silo::CaseError("command line", "--with", "'" + src.string() + "' is named like another directory of the fit ('" + source + "')");
    auto pts = silo::load_discharge_points(discharge_point_dirs(src));
    for (auto& p : pts) {
      p.source = source;
      if (!a.with.empty()) p.name = source + "/" + p.name;
      points.push_back(std::move(p));
    }
    if (k > 0) joint_suffix += "+" + source;
  }
  silo::DischargeCalibrationOptions o;
  o.model = a.model.empty() ? points.front().c.rheology.model : a.model;
  {
    const auto& models = silo::rheology_model_names();
    if (std::find(models.begin(), models.end(), o.model) == models.end())
      throw silo::CaseError("command line", "--model", "unknown model '" + o.model + "' (" + silo::rheology_model_list() + ")");
  }
  o.targets = a.targets.empty() ? std::vector<std::string>{"m_f"} : split_list(a.targets);
  o.search_cell_size = a.search_cell_size;
  o.max_iterations = a.max_iterations;
  o.jacobian = a.jacobian;
  const fs::path out = dir / "calibration" / (o.model + joint_suffix);
  o.cache_dir = out / "solves";
  o.write_cache = true;  // each rank writes the solves it makes (different points, different files)
  if (s.rank == 0) o.progress = [](const std::string& line) { std::cerr << line << "\n"; };

  // Free keys: given, or the model's first min(2, residuals) (one residual per point and target).
  std::vector<std::string> free = split_list(a.free);
  if (free.empty()) {
    std::size_t n = 0;
    for (const auto& t : o.targets) n += t == "K" ? 2 : points.size();
    const auto d = silo::default_free_parameters(o.model);
    free.assign(d.begin(), d.begin() + static_cast<long>(std::min<std::size_t>({2, n, d.size()})));
  }
  std::map<std::string, std::pair<double, double>> bounds;
  for (const auto& b : a.bounds) {
    auto [key, range] = parse_bound(b);
    bounds.insert_or_assign(key, range);
  }
  // Starting values: a [rheology] file given, the model's cell calibration when it has been made,
  // else the case's.
  fs::path start_file;
  if (a.start != "cells" && a.start != "case") {
    start_file = a.start;
    if (!fs::exists(start_file)) throw silo::CaseError(start_file.string(), "--start", "no such file");
    o.start_source = "the file " + start_file.string();
  } else if (const fs::path cells = dir / "calibration" / o.model / "cells" / "rheology.toml";
             a.start == "cells" && fs::exists(cells) && cell_calibration_ok(cells.parent_path() / "calibration.json")) {
    start_file = cells;
    o.start_source = "the cell calibration " + cells.string();
  } else {
    if (a.start == "cells" && fs::exists(cells) && s.rank == 0)
      std::cerr << "calibrate: the cell calibration of " << o.model << " failed (" << cells.parent_path().string()
                << "/calibration.json); starting from the case's values\n";
    o.start_source = "the case's [rheology] (" + points.front().name + ")";
  }
  const bool from_cells = !start_file.empty();
  const nlohmann::json case_json = silo::case_to_json(silo::calibration_case(points.front(), o.model, {}, {}, 0));
  for (const auto& key : free) {
    silo::FreeParameter f;
    f.key = key;
    const auto dot = key.find('.');
    if (dot == std::string::npos || !case_json.contains(key.substr(0, dot)) ||
        !case_json[key.substr(0, dot)].contains(key.substr(dot + 1)) ||
        !case_json[key.substr(0, dot)][key.substr(dot + 1)].is_number())
      throw silo::CaseError("command line", "--free", "'" + key + "' is not a numeric case key (siloflow keys)");
    const auto b = bounds.count(key) ? std::optional(bounds[key]) : silo::default_bounds(key);
    if (!b) throw silo::CaseError("command line", "--bound " + key, "has no default bounds: give --bound " + key + "=LO:HI");
    f.lower = b->first;
    f.upper = b->second;
    const double from_case = case_json[key.substr(0, dot)][key.substr(dot + 1)].get<double>();
    const double v = from_cells ? value_in_block(start_file, key) : from_case;
    f.start = std::isfinite(v) ? v : from_case;
    // A start on or beyond a bound (the cell calibration's mu_s may be) is moved 1 % inside.
    const double margin = 0.01 * (f.upper - f.lower);
    if (f.start <= f.lower || f.start >= f.upper) {
      const double moved = std::clamp(f.start, f.lower + margin, f.upper - margin);
      if (s.rank == 0)
        std::cerr << "calibrate: the start of " << key << " (" << f.start << ") is outside its bounds; starting from "
                  << moved << "\n";
      f.start = moved;
    }
    o.free.push_back(f);
  }
  // The start file's other rheology keys hold in every solve (a cell calibration is a whole
  // rheology: its I0 belongs with its mu_s and mu_2).
  if (!start_file.empty()) {
    const toml::table t = toml::parse_file(start_file.string());
    if (const auto* r = t["rheology"].as_table())
      for (const auto& [k, v] : *r) {
        const std::string key = "rheology." + std::string(k.str());
        if (std::find(free.begin(), free.end(), key) == free.end() && v.is_number())
          o.fixed[key] = v.value<double>().value_or(std::nan(""));
      }
  }
  for (const auto& [key, b] : bounds)
    if (std::find(free.begin(), free.end(), key) == free.end())
      throw silo::CaseError("command line", "--bound " + key, "is not a free parameter (--free)");

  if (before_solving) before_solving();
  ContinuumBatchSolver solver(s, out);
  const silo::BatchSolver batch = [&](const std::vector<silo::SolveRequest>& r, const silo::SolvedHook& h) {
    return solver(r, h);
  };
  const silo::DischargeCalibrationResult r = silo::calibrate_discharge(points, o, batch);
  if (s.rank == 0) {
    nlohmann::json dj = silo::discharge_calibration_json(r, o, points);
    // Beside the model's cell calibration, when there is one (issue 10 item 2).
    dj["cell_consistency"] = silo::cell_consistency_of(out, dj);
    if (!a.with.empty()) {
      dj["with"] = nlohmann::json::array();
      for (const auto& w : a.with) dj["with"].push_back(fs::path(w).string());
    }
    silo::write_file_atomically(out / "discharge.json", dj.dump(1) + "\n");
    if (!r.value.empty()) silo::write_file_atomically(out / "rheology.toml", silo::discharge_rheology_toml(r, o, points));
    // The verdict over every model run of DIR, this calibration included: DIR's points only (the
    // --with directories' points are in discharge.json's residuals; their own verdicts do not
    // see a calibration stored in DIR).
    std::vector<fs::path> dirs;
    for (const auto& p : points)
      if (p.source == points.front().source) dirs.push_back(p.dir);
    const auto v = silo::write_verdict(dir, dirs, silo::continuum::verdict_run_curves);
    std::cout << "verdict (" << (dir / "compare" / "summary.json").string() << "), ranked by chi2 per term:";
    for (const auto& label : v["ranking"]) std::cout << "\n  " << label.get<std::string>();
    std::cout << "\n";
    const auto& cc = dj["cell_consistency"];
    std::cout << "cell against discharge calibration: " << cc.value("status", std::string());
    for (const auto& q : cc["parameters"])
      if (q["z"].is_number())
        std::cout << "; " << q["key"].get<std::string>() << " z = " << q["z"].get<double>();
    std::cout << "\n";
    std::cout << "calibrate " << o.model << " (discharge, " << r.n_residuals << " residuals): ";
    for (std::size_t j = 0; j < r.value.size(); ++j)
      std::cout << (j ? ", " : "") << r.free[j].key << " " << r.value[j] << " +- " << r.error[j];
    std::cout << "; chi2 " << r.final_grid.chi2 << ", " << r.solves_made << " solves made, " << r.solves_cached
              << " cached\nwrote " << (out / "discharge.json").string() << "\n";
  }
  DischargeOutcome outcome{0, o.model, r.message, {{"rheology.model", o.model}}, out};
  for (std::size_t j = 0; j < r.value.size(); ++j) outcome.parameters[r.free[j].key] = r.value[j];
  if (r.status != "ok") {
    if (s.rank == 0) std::cerr << "calibrate: cannot fit: " << r.message << "\n";
    outcome.status = 1;
  }
  return outcome;
}

}  // namespace siloapp
