#include "compare/calibration/discharge_calibration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>

#include "compare/case/case_file.hpp"
#include "compare/case/cell_grid.hpp"
#include "compare/fits/fits.hpp"
#include "compare/io/atomic_file.hpp"
#include "compare/io/json_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "compare/io/provenance.hpp"

namespace silo {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A parameter within this fraction of its bound range of a bound is "at its bound": the sine
// transform's derivative vanishes there, so the fit cannot move it back and its error is undefined.
constexpr double kAtBoundFraction = 1e-3;
// A trial step outside the model's domain gets the current residuals scaled by this (> 1: the
// trust region sees chi2 grow 100-fold and rejects the step).
constexpr double kDomainPenalty = 10.0;
// A Broyden search whose solution fails the finite-difference check goes on at most this often.
constexpr int kMaxBroydenRestarts = 2;

double number(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5g", v);
  return buf;
}

// A thrown solve failure (not a domain violation): ends the calibration with status solve_failed.
struct SolveFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The sine transform between GSL's unbounded x and the bounded parameter p.
double to_p(double x, const FreeParameter& f) { return f.lower + (f.upper - f.lower) * 0.5 * (1 + std::sin(x)); }
double to_x(double p, const FreeParameter& f) {
  const double s = std::clamp(2 * (p - f.lower) / (f.upper - f.lower) - 1, -1.0, 1.0);
  return std::asin(s);
}
double dp_dx(double x, const FreeParameter& f) { return (f.upper - f.lower) * 0.5 * std::cos(x); }

struct GslHandlerOff {
  gsl_error_handler_t* previous = gsl_set_error_handler_off();
  GslHandlerOff() = default;
  GslHandlerOff(const GslHandlerOff&) = delete;
  GslHandlerOff& operator=(const GslHandlerOff&) = delete;
  ~GslHandlerOff() { gsl_set_error_handler(previous); }
};

struct ContinuumError {
  double value = kNaN;
  std::string source = "none";
};

// One residual's place: a per-point target, or K_base / K_t of an orifice group.
struct ResidualSlot {
  std::string target;   // m_f, sigma_base, sigma_t, y_t, K_base, K_t
  std::size_t point = 0;            // per-point targets
  std::vector<std::size_t> group;   // K: the points of the orifice
  double dem = 0, dem_error = 0;
  // K: "D = 14", or "janssen_reduced D = 14" in a joint calibration (points of several sources),
  // and the continuum's Janssen fit error at the start (held fixed like the grid errors).
  std::string label;
  ContinuumError k_error;
};

// (J^T J)^-1, the covariance of weighted least squares; empty when J^T J is singular.
std::optional<Eigen::MatrixXd> normal_inverse(const Eigen::MatrixXd& J) {
  Eigen::FullPivLU<Eigen::MatrixXd> lu(J.transpose() * J);
  if (!lu.isInvertible()) return std::nullopt;
  return Eigen::MatrixXd(lu.inverse());
}

// A Jacobian of the residuals in p, where it was taken and how.
struct JacobianState {
  std::vector<double> p, f;
  Eigen::MatrixXd J;
  bool finite_difference = false;
};

class Calibration {
 public:
  Calibration(const std::vector<DischargePoint>& points, const DischargeCalibrationOptions& o, const BatchSolver& solve)
      : points_(points), o_(o), solve_(solve) {
    load_cache();
  }

  DischargeCalibrationResult run();

 private:
  const std::vector<DischargePoint>& points_;
  const DischargeCalibrationOptions& o_;
  const BatchSolver& solve_;
  std::map<std::string, PointSolution> cache_;
  DischargeCalibrationResult r_;
  std::vector<ResidualSlot> slots_;
  // per point and summary key: the continuum's error used in the weights
  std::vector<std::map<std::string, ContinuumError>> cont_error_;
  std::vector<double> current_f_;  // residuals at the current iterate
  std::optional<JacobianState> jac_;  // the last Jacobian handed to GSL
  std::vector<double> x0_, p0_;       // the start in GSL's coordinates and in p (p_of)
  std::exception_ptr pending_;     // an exception caught inside a GSL callback

  void say(const std::string& line) const {
    if (o_.progress) o_.progress(line);
  }
  void load_cache();
  void store(const SolveRequest& q, const PointSolution& s, const std::vector<double>& p);
  // The solutions of every point for each parameter set (cached where possible); the outer
  // vector is empty for a set outside the model's domain (its position kept).
  std::vector<std::vector<PointSolution>> solve_sets(const std::vector<std::vector<double>>& sets,
                                                     double cell_size, bool grid_error, std::vector<bool>& in_domain,
                                                     bool trial = false);
  void build_slots(const std::vector<PointSolution>& start);
  void build_errors(const std::vector<PointSolution>& start);
  std::vector<double> residuals(const std::vector<PointSolution>& sol, std::vector<ResidualEntry>* entries) const;
  double k_of(const ResidualSlot& s, const std::vector<PointSolution>& sol, double* err) const;
  std::vector<double> p_of(const gsl_vector* x) const;
  Eigen::MatrixXd jacobian_p(const std::vector<double>& p, const std::vector<double>& f0);
  // The Jacobian at p (residuals f there): the last one when taken at p, else Broyden's update of
  // it (jacobian = "broyden", and finite_difference not required), else forward differences.
  const Eigen::MatrixXd& jacobian_at(const std::vector<double>& p, const std::vector<double>& f, bool finite_difference);
  // GSL's iterations from its current state until a convergence test holds, GSL stops or `it`
  // reaches max_iterations (r_.converged, r_.gsl_reason, r_.iterations; p_last: the last iterate).
  void iterate(gsl_multifit_nlinear_workspace* w, std::vector<double>& p_last, int& it);
  // The Gauss-Newton step -(J^T J)^-1 J^T f at p, clamped to the bounds, in units of the
  // convergence test's threshold (<= 1: the test holds): the check of a Broyden solution.
  double gauss_newton_excess(const std::vector<double>& p, const std::vector<double>& f, const Eigen::MatrixXd& J,
                             const Eigen::MatrixXd& C) const;
  DischargeEvaluation evaluation(const std::vector<PointSolution>& sol, double cell_size) const;
  std::string parameters_text(const std::vector<double>& p) const;

  friend int f_callback(const gsl_vector*, void*, gsl_vector*);
  friend int df_callback(const gsl_vector*, void*, gsl_matrix*);
};

std::string Calibration::parameters_text(const std::vector<double>& p) const {
  std::string s;
  for (std::size_t j = 0; j < p.size(); ++j)
    s += (j ? ", " : "") + o_.free[j].key.substr(o_.free[j].key.find('.') + 1) + " " + short_number(p[j]);
  return s;
}

void Calibration::load_cache() {
  if (o_.cache_dir.empty() || !fs::is_directory(o_.cache_dir)) return;
  for (const auto& e : fs::directory_iterator(o_.cache_dir)) {
    if (e.path().extension() != ".json") continue;
    nlohmann::json j;
    try {
      j = read_json_file(e.path());
    } catch (const std::exception& ex) {
      throw CaseError(e.path().string(), "(calibration cache entry)",
                      std::string("is damaged (") + ex.what() + "); delete it to solve that case again");
    }
    if (!j.contains("key") || !j.contains("value") || !j["value"].is_object())
      throw CaseError(e.path().string(), "(calibration cache entry)",
                      "lacks 'key' or 'value'; delete it to solve that case again");
    PointSolution s;
    s.converged = j.value("converged", false);
    for (const auto& [k, v] : j["value"].items()) s.value[k] = v.is_number() ? v.get<double>() : kNaN;
    if (j.contains("grid_error") && j["grid_error"].is_object())
      for (const auto& [k, v] : j["grid_error"].items()) s.grid_error[k] = v.is_number() ? v.get<double>() : kNaN;
    s.wall_seconds = j.value("wall_seconds", 0.0);
    s.iterations = j.value("iterations", 0L);
    cache_[j["key"].get<std::string>()] = s;
  }
  if (!cache_.empty()) say("calibrate: " + std::to_string(cache_.size()) + " cached solve(s) in " + o_.cache_dir.string());
}

void Calibration::store(const SolveRequest& q, const PointSolution& s, const std::vector<double>& p) {
  cache_[q.key] = s;
  // Written once: by the process that made the solve (the hook), else here after the batch.
  if (o_.cache_dir.empty() || !o_.write_cache || !s.converged || fs::exists(o_.cache_dir / (q.key + ".json"))) return;
  nlohmann::json j = {{"key", q.key},
                      {"point", points_[q.point].name},
                      {"cell_size", q.c.continuum.cell_size},
                      {"grid_error_solved", q.c.continuum.grid_error},
                      {"model", q.c.rheology.model},
                      {"converged", s.converged},
                      {"wall_seconds", s.wall_seconds},
                      {"iterations", s.iterations},
                      {"git_commit", build_info().commit}};
  for (std::size_t k = 0; k < p.size(); ++k) j["parameters"][o_.free[k].key] = p[k];
  for (const auto& [k, v] : s.value) j["value"][k] = number_or_null(v);
  for (const auto& [k, v] : s.grid_error) j["grid_error"][k] = number_or_null(v);
  write_file_atomically(o_.cache_dir / (q.key + ".json"), j.dump(1) + "\n");
}

std::vector<std::vector<PointSolution>> Calibration::solve_sets(const std::vector<std::vector<double>>& sets,
                                                                double cell_size, bool grid_error,
                                                                std::vector<bool>& in_domain, bool trial) {
  std::vector<std::vector<PointSolution>> out(sets.size());
  in_domain.assign(sets.size(), true);
  std::vector<SolveRequest> misses;
  std::vector<std::size_t> miss_set;  // the parameter set of each miss
  std::vector<std::pair<std::size_t, std::size_t>> where;  // (set, point) of each miss
  std::vector<std::vector<std::string>> keys(sets.size());
  for (std::size_t s = 0; s < sets.size(); ++s) {
    std::vector<Case> cases;
    try {
      for (const auto& pt : points_) {
        Case c = calibration_case(pt, o_.model, o_.free, sets[s], cell_size, o_.fixed);
        c.continuum.grid_error = grid_error;
        cases.push_back(std::move(c));
      }
    } catch (const CaseError&) {
      in_domain[s] = false;
      continue;
    }
    out[s].resize(points_.size());
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const std::string key = solve_cache_key(cases[i], grid_error);
      DischargeCalibrationResult::SolveRecord rec{key, points_[i].name, sets[s], cases[i].continuum.cell_size};
      // A solve with its 2h companion serves a plain one too: the case-grid solution is the same.
      // Each is looked up by its key and then by the key of older caches.
      Case with_2h = cases[i];
      with_2h.continuum.grid_error = true;
      const std::vector<std::string> candidates =
          grid_error ? std::vector<std::string>{key, legacy_solve_cache_key(cases[i], true)}
                     : std::vector<std::string>{key, legacy_solve_cache_key(cases[i], false),
                                                solve_cache_key(with_2h, true), legacy_solve_cache_key(with_2h, true)};
      auto it = cache_.end();
      for (const auto& k : candidates) {
        it = cache_.find(k);
        if (it != cache_.end() && it->second.converged) break;
      }
      keys[s].push_back(it != cache_.end() && it->second.converged ? it->first : key);
      if (it != cache_.end() && it->second.converged) {
        out[s][i] = it->second;
        rec.cached = true;
        rec.converged = true;
        rec.wall_seconds = it->second.wall_seconds;
        rec.iterations = it->second.iterations;
        ++r_.solves_cached;
        r_.solves.push_back(rec);
        continue;
      }
      // The same case twice in one batch (a repeated parameter set) is solved once.
      bool duplicate = false;
      for (const auto& m : misses) duplicate = duplicate || m.key == key;
      if (!duplicate) {
        misses.push_back(SolveRequest{i, cases[i], key});
        miss_set.push_back(s);
      }
      where.emplace_back(s, i);
    }
  }
  if (!misses.empty()) {
    const auto t0 = std::chrono::steady_clock::now();
    const SolvedHook written_at_once = [&](std::size_t k, const PointSolution& sol) {
      if (k < misses.size()) store(misses[k], sol, sets[miss_set[k]]);
    };
    const std::vector<PointSolution> solved = solve_(misses, written_at_once);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (std::size_t m = 0; m < misses.size(); ++m) {
      const std::size_t s = miss_set[m];
      store(misses[m], solved[m], sets[s]);
      DischargeCalibrationResult::SolveRecord rec{misses[m].key, points_[misses[m].point].name, sets[s],
                                                  misses[m].c.continuum.cell_size};
      rec.converged = solved[m].converged;
      rec.wall_seconds = solved[m].wall_seconds;
      rec.iterations = solved[m].iterations;
      r_.solves.push_back(rec);
      ++r_.solves_made;
      if (!solved[m].converged && trial) {
        // A trial step the continuum cannot solve is rejected like one outside the domain.
        say("calibrate: the solve of " + points_[misses[m].point].name + " at " + parameters_text(sets[s]) +
            " failed (" + (solved[m].failure.empty() ? std::string("did not converge") : solved[m].failure) +
            "); the step is rejected");
        in_domain[s] = false;
      } else if (!solved[m].converged)
        throw SolveFailed("the continuum solve of " + points_[misses[m].point].name + " at " +
                          parameters_text(sets[s]) + " failed: " +
                          (solved[m].failure.empty() ? std::string("did not converge") : solved[m].failure));
    }
    say("calibrate: " + std::to_string(misses.size()) + " solve(s) in " + short_number(wall) + " s");
  }
  for (const auto& [s, i] : where)
    if (in_domain[s]) out[s][i] = cache_.at(keys[s][i]);
  for (std::size_t s = 0; s < sets.size(); ++s)
    if (!in_domain[s]) out[s].clear();
  return out;
}

void Calibration::build_slots(const std::vector<PointSolution>& start) {
  for (const std::string& t : o_.targets) {
    if (t == "K") {
      // One K_base and one K_t per source and orifice with >= kMinFitPoints fill heights.
      std::map<std::pair<std::string, double>, std::vector<std::size_t>> by_orifice;
      for (std::size_t i = 0; i < points_.size(); ++i)
        by_orifice[{points_[i].source, points_[i].c.silo.orifice}].push_back(i);
      const bool joint = std::any_of(points_.begin(), points_.end(),
                                     [&](const DischargePoint& q) { return q.source != points_.front().source; });
      bool any = false;
      for (const auto& [group, idx] : by_orifice) {
        std::set<double> heights;
        for (std::size_t i : idx) heights.insert(points_[i].c.silo.fill_height);
        if (heights.size() < 3) continue;
        for (const char* name : {"K_base", "K_t"}) {
          ResidualSlot s{name, idx.front(), idx, 0, 0, {}, {}};
          s.label = (joint ? group.first + " " : std::string()) + "D = " + short_number(group.second);
          // The DEM's K, fitted once with its standard errors (the same fit as the sweep's).
          std::vector<double> z, sig, err, phi;
          for (std::size_t i : idx) {
            const auto& d = points_[i].dem;
            const double H = points_[i].c.silo.fill_height, y_t = number(d, "y_t_axis");
            const bool base = std::string(name) == "K_base";
            z.push_back(base ? H : H - y_t);
            sig.push_back(number(d, base ? "sigma_yy_base_mean" : "sigma_yy_at_y_t_axis"));
            err.push_back(number(d, base ? "sigma_yy_base_mean_stderr" : "sigma_yy_at_y_t_axis_stderr"));
            phi.push_back(number(d, "phi_bulk"));
          }
          double gamma = 0;
          for (double v : phi) gamma += v / static_cast<double>(phi.size());
          const auto& c0 = points_[idx.front()].c;
          try {
            const JanssenFit f = fit_janssen(z, sig, gamma, c0.silo.width, c0.contact.wall_friction, err);
            if (!f.status.converged || !std::isfinite(f.K.value)) continue;
            s.dem = f.K.value;
            s.dem_error = f.K.error;
          } catch (const std::exception&) {
            continue;
          }
          slots_.push_back(s);
          any = true;
        }
      }
      if (!any)
        throw CaseError("command line", "--targets",
                        "K needs at least 3 fill heights at one orifice with DEM stresses (a Janssen sweep)");
      continue;
    }
    const std::string key = target_summary_key(t);
    bool any = false;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const double v = number(points_[i].dem, key), e = number(points_[i].dem, key + "_stderr");
      if (!std::isfinite(v) || !std::isfinite(start[i].value.at(key))) continue;
      slots_.push_back(ResidualSlot{t, i, {}, v, std::isfinite(e) ? e : 0.0, {}, {}});
      any = true;
    }
    if (!any)
      throw CaseError("command line", "--targets",
                      t + ": no point has both a DEM value (" + key + " in dem/summary.json) and a continuum one");
  }
}

void Calibration::build_errors(const std::vector<PointSolution>& start) {
  cont_error_.assign(points_.size(), {});
  for (const std::string& key : point_solution_keys()) {
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const auto it = start[i].grid_error.find(key);
      if (it != start[i].grid_error.end() && std::isfinite(it->second))
        cont_error_[i][key] = {it->second, "2h estimate"};
    }
    // Points without one borrow the relative error of the nearest point of the same fill height.
    for (std::size_t i = 0; i < points_.size(); ++i) {
      if (cont_error_[i].count(key)) continue;
      std::size_t best = points_.size();
      double best_gap = 0;
      for (std::size_t j = 0; j < points_.size(); ++j) {
        if (!cont_error_[j].count(key) || cont_error_[j][key].source != "2h estimate") continue;
        if (points_[j].c.silo.fill_height != points_[i].c.silo.fill_height) continue;
        const double gap = std::abs(points_[j].c.silo.orifice - points_[i].c.silo.orifice);
        if (best == points_.size() || gap < best_gap) best = j, best_gap = gap;
      }
      const double vi = start[i].value.count(key) ? start[i].value.at(key) : kNaN;
      const double vj = best < points_.size() ? start[best].value.at(key) : kNaN;
      if (best < points_.size() && std::isfinite(vi) && std::isfinite(vj) && vj != 0)
        cont_error_[i][key] = {std::abs(cont_error_[best][key].value / vj * vi),
                               "borrowed from " + points_[best].name + " (relative)"};
      else
        cont_error_[i][key] = {kNaN, "none"};
    }
  }
  // K: the continuum's own Janssen fit error at the start, held fixed like the others.
  for (auto& s : slots_)
    if (s.target == "K_base" || s.target == "K_t") {
      double err = kNaN;
      k_of(s, start, &err);
      s.k_error = {err, "Janssen fit error"};
    }
}

double Calibration::k_of(const ResidualSlot& s, const std::vector<PointSolution>& sol, double* err) const {
  const bool base = s.target == "K_base";
  std::vector<double> z, sig;
  double gamma = 0;
  for (std::size_t i : s.group) {
    const auto& v = sol[i].value;
    const double H = points_[i].c.silo.fill_height;
    z.push_back(base ? H : H - v.at("y_t_axis"));
    sig.push_back(v.at(base ? "sigma_yy_base_mean" : "sigma_yy_at_y_t_axis"));
    gamma += v.at("bulk_density") / static_cast<double>(s.group.size());
  }
  const auto& c0 = points_[s.point].c;
  // Unweighted, as the verdict fits the continuum's stresses (compare/sweep/sweep_fits.cpp
  // janssen_side): a continuum has no standard errors, and its grid errors |q(h) - q(2h)| are a
  // bias of one sign that varies smoothly with H, not independent noise to weight a fit by (as
  // weights they let the smallest one, often the shallowest point's, decide K_t). K's error is
  // the fit's, from the scatter of the stresses about Janssen's curve.
  try {
    const JanssenFit f = fit_janssen(z, sig, gamma, c0.silo.width, c0.contact.wall_friction, {});
    if (err) *err = f.K.error;
    return f.status.converged ? f.K.value : kNaN;
  } catch (const std::exception&) {
    return kNaN;
  }
}

std::vector<double> Calibration::residuals(const std::vector<PointSolution>& sol, std::vector<ResidualEntry>* entries) const {
  std::vector<double> f;
  for (const auto& s : slots_) {
    ResidualEntry e;
    e.target = s.target;
    e.dem = s.dem;
    e.dem_error = s.dem_error;
    if (s.target == "K_base" || s.target == "K_t") {
      e.point = s.label;
      e.continuum = k_of(s, sol, nullptr);
      e.continuum_error = s.k_error.value;
      e.continuum_error_source = s.k_error.source;
    } else {
      const std::string key = target_summary_key(s.target);
      e.point = points_[s.point].name;
      e.continuum = sol[s.point].value.at(key);
      const auto& ce = cont_error_[s.point].at(key);
      e.continuum_error = ce.value;
      e.continuum_error_source = ce.source;
    }
    const double ce = std::isfinite(e.continuum_error) ? e.continuum_error : 0.0;
    const double sigma = std::sqrt(e.dem_error * e.dem_error + ce * ce);
    // With neither error known the residual is relative to the DEM's value (1 % = 0.01), so that
    // the objective stays finite; the output's errors then say nothing (chi2 is not a chi2).
    const double scale = sigma > 0 ? sigma : std::max(std::abs(e.dem), 1e-12);
    e.residual = (e.continuum - e.dem) / scale;
    f.push_back(e.residual);
    if (entries) entries->push_back(e);
  }
  return f;
}

std::vector<double> Calibration::p_of(const gsl_vector* x) const {
  bool at_start = x->size == x0_.size();
  for (std::size_t j = 0; at_start && j < x0_.size(); ++j) at_start = gsl_vector_get(x, j) == x0_[j];
  if (at_start) return p0_;
  std::vector<double> p(o_.free.size());
  for (std::size_t j = 0; j < p.size(); ++j) p[j] = to_p(gsl_vector_get(x, j), o_.free[j]);
  return p;
}

Eigen::MatrixXd Calibration::jacobian_p(const std::vector<double>& p, const std::vector<double>& f0) {
  const std::size_t np = p.size();
  std::vector<std::vector<double>> sets;
  std::vector<double> steps;
  for (std::size_t j = 0; j < np; ++j) {
    const auto& fp = o_.free[j];
    double h = o_.relative_step * std::max(std::abs(p[j]), 0.1 * (fp.upper - fp.lower));
    if (p[j] + h > fp.upper) h = -h;  // a backward step near the upper bound
    auto q = p;
    q[j] += h;
    sets.push_back(q);
    steps.push_back(h);
  }
  std::vector<bool> ok;
  auto sol = solve_sets(sets, o_.search_cell_size, false, ok);
  // A forward step that leaves the model's domain (e.g. mu_s up to mu_2) is retried backwards.
  for (std::size_t j = 0; j < np; ++j)
    if (!ok[j]) {
      steps[j] = -steps[j];
      sets[j] = p;
      sets[j][j] += steps[j];
      std::vector<bool> ok1;
      auto s1 = solve_sets({sets[j]}, o_.search_cell_size, false, ok1);
      if (!ok1[0])
        throw SolveFailed("no finite-difference step of " + o_.free[j].key + " stays inside the model's domain at " +
                          parameters_text(p));
      sol[j] = s1[0];
    }
  Eigen::MatrixXd J(static_cast<Eigen::Index>(f0.size()), static_cast<Eigen::Index>(np));
  for (std::size_t j = 0; j < np; ++j) {
    const auto fj = residuals(sol[j], nullptr);
    for (std::size_t i = 0; i < f0.size(); ++i) {
      if (!std::isfinite(fj[i]))
        throw SolveFailed("residual " + slots_[i].target + " is not finite at the step of " + o_.free[j].key);
      J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (fj[i] - f0[i]) / steps[j];
    }
  }
  return J;
}

const Eigen::MatrixXd& Calibration::jacobian_at(const std::vector<double>& p, const std::vector<double>& f,
                                               bool finite_difference) {
  const auto np = static_cast<Eigen::Index>(p.size()), nf = static_cast<Eigen::Index>(f.size());
  if (jac_ && jac_->p == p && (jac_->finite_difference || !finite_difference)) return jac_->J;
  if (!finite_difference && o_.jacobian == "broyden" && jac_) {
    // Broyden's ("good") update J + (y - J s) s^T W / (s^T W s), s the step, y the change of the
    // residuals, W = diag(1 / range^2): the least change of J, measured in range-scaled
    // coordinates, that maps the step to the observed change.
    Eigen::VectorXd step(np), w(np), y(nf);
    for (Eigen::Index j = 0; j < np; ++j) {
      const auto& fp = o_.free[static_cast<std::size_t>(j)];
      step(j) = p[static_cast<std::size_t>(j)] - jac_->p[static_cast<std::size_t>(j)];
      w(j) = 1.0 / ((fp.upper - fp.lower) * (fp.upper - fp.lower));
    }
    for (Eigen::Index i = 0; i < nf; ++i) y(i) = f[static_cast<std::size_t>(i)] - jac_->f[static_cast<std::size_t>(i)];
    const Eigen::VectorXd ws = w.cwiseProduct(step);
    const double norm = step.dot(ws);
    if (norm > 0) {
      jac_->J += (y - jac_->J * step) * ws.transpose() / norm;
      jac_->p = p;
      jac_->f = f;
      jac_->finite_difference = false;
      ++r_.jacobians_broyden;
      say("calibrate: Jacobian at " + parameters_text(p) + " by Broyden's update (no solves)");
      return jac_->J;
    }
  }
  jac_ = JacobianState{p, f, jacobian_p(p, f), true};
  ++r_.jacobians_fd;
  return jac_->J;
}

int f_callback(const gsl_vector* x, void* data, gsl_vector* f) {
  auto& self = *static_cast<Calibration*>(data);
  try {
    const auto p = self.p_of(x);
    std::vector<bool> ok;
    const auto sol = self.solve_sets({p}, self.o_.search_cell_size, false, ok, true);
    std::vector<double> r;
    bool finite = ok[0];
    if (finite) {
      r = self.residuals(sol[0], nullptr);
      for (double v : r) finite = finite && std::isfinite(v);
    }
    if (!finite) {  // outside the model's domain, or an observable lost: a step to reject
      self.say("calibrate: trial " + self.parameters_text(p) + " is outside the model's domain or unsolvable; step rejected");
      for (std::size_t i = 0; i < f->size; ++i)
        gsl_vector_set(f, i, kDomainPenalty * (std::abs(self.current_f_[i]) + 1.0));
      return GSL_SUCCESS;
    }
    for (std::size_t i = 0; i < r.size(); ++i) gsl_vector_set(f, i, r[i]);
    return GSL_SUCCESS;
  } catch (...) {
    self.pending_ = std::current_exception();
    return GSL_EBADFUNC;
  }
}

int df_callback(const gsl_vector* x, void* data, gsl_matrix* J) {
  auto& self = *static_cast<Calibration*>(data);
  try {
    const auto p = self.p_of(x);
    std::vector<bool> ok;
    const auto sol = self.solve_sets({p}, self.o_.search_cell_size, false, ok);
    if (!ok[0]) throw SolveFailed("the Jacobian's point " + self.parameters_text(p) + " is outside the model's domain");
    const auto f0 = self.residuals(sol[0], nullptr);
    const Eigen::MatrixXd& Jp = self.jacobian_at(p, f0, false);
    for (std::size_t i = 0; i < f0.size(); ++i)
      for (std::size_t j = 0; j < p.size(); ++j)
        gsl_matrix_set(J, i, j,
                       Jp(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) * dp_dx(gsl_vector_get(x, j), self.o_.free[j]));
    return GSL_SUCCESS;
  } catch (...) {
    self.pending_ = std::current_exception();
    return GSL_EBADFUNC;
  }
}

void Calibration::iterate(gsl_multifit_nlinear_workspace* w, std::vector<double>& p_last, int& it) {
  const std::size_t np = o_.free.size();
  int info = 0;
  while (it < o_.max_iterations) {
    ++it;
    const int status = gsl_multifit_nlinear_iterate(w);
    if (pending_) std::rethrow_exception(std::exchange(pending_, nullptr));
    r_.iterations = it;
    const gsl_vector* fcur = gsl_multifit_nlinear_residual(w);
    double chi2 = 0;
    for (std::size_t i = 0; i < current_f_.size(); ++i) {
      current_f_[i] = gsl_vector_get(fcur, i);
      chi2 += current_f_[i] * current_f_[i];
    }
    const auto p = p_of(gsl_multifit_nlinear_position(w));
    say("calibrate: iteration " + std::to_string(it) + ": " + parameters_text(p) + "; chi2 " + short_number(chi2) +
        "; solves " + std::to_string(r_.solves_made) + " made, " + std::to_string(r_.solves_cached) + " cached");
    if (status == GSL_ENOPROG) {  // no step reduces chi2 any more: a minimum to the solver's precision
      r_.converged = true;
      r_.gsl_reason = "no further progress (the trust region found no step that lowers chi2)";
      return;
    }
    if (status) {
      r_.gsl_reason = gsl_strerror(status);
      return;
    }
    // Converged when the last step moved no parameter by more than x_tolerance of its bounds'
    // range (GSL's own xtol is relative to |x|, which is near 0 at mid-range), or GSL's
    // gradient test holds.
    double moved = 0;
    for (std::size_t j = 0; j < np; ++j)
      moved = std::max(moved, std::abs(p[j] - p_last[j]) / (o_.free[j].upper - o_.free[j].lower));
    const bool accepted = p != p_last;
    // The step against the parameters' statistical precision: sigma_x from (J^T J)^-1 of GSL's
    // Jacobian at the new iterate (x coordinates, as the step).
    const gsl_matrix* Jx = gsl_multifit_nlinear_jac(w);
    Eigen::MatrixXd J(static_cast<Eigen::Index>(Jx->size1), static_cast<Eigen::Index>(np));
    for (std::size_t i = 0; i < Jx->size1; ++i)
      for (std::size_t j = 0; j < np; ++j) J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = gsl_matrix_get(Jx, i, j);
    const auto Cx = normal_inverse(J);
    const gsl_vector* xn = gsl_multifit_nlinear_position(w);
    bool below_sigma = accepted && Cx.has_value();
    for (std::size_t j = 0; j < np && below_sigma; ++j) {
      const double dx = std::abs(gsl_vector_get(xn, j) - to_x(p_last[j], o_.free[j]));
      const auto jj = static_cast<Eigen::Index>(j);
      below_sigma = dx < o_.sigma_tolerance * std::sqrt(std::abs((*Cx)(jj, jj)));
    }
    p_last = p;
    if (accepted && (moved < o_.x_tolerance || below_sigma)) {
      r_.converged = true;
      r_.gsl_reason = moved < o_.x_tolerance
                          ? "small step (below " + short_number(o_.x_tolerance) + " of every parameter's range)"
                          : "small step (below " + short_number(o_.sigma_tolerance) + " standard errors in every parameter)";
      return;
    }
    if (gsl_multifit_nlinear_test(1e-12, 1e-8, 0.0, &info, w) == GSL_SUCCESS && info == 2) {
      r_.converged = true;
      r_.gsl_reason = "small gradient (gtol)";
      return;
    }
  }
  if (!r_.converged && r_.gsl_reason.empty()) r_.gsl_reason = "reached --max-iterations";
}

double Calibration::gauss_newton_excess(const std::vector<double>& p, const std::vector<double>& f,
                                        const Eigen::MatrixXd& J, const Eigen::MatrixXd& C) const {
  const Eigen::VectorXd gn = -C * (J.transpose() * Eigen::Map<const Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size())));
  double worst = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    const auto& fp = o_.free[j];
    // The step the bounds allow: a minimum beyond a bound is the bound (reported at_bound when the
    // search gets there), not a reason to search on.
    const double step = std::clamp(p[j] + gn(jj), fp.lower, fp.upper) - p[j];
    worst = std::max(worst, std::min(std::abs(step) / (o_.sigma_tolerance * std::sqrt(std::abs(C(jj, jj)))),
                                     std::abs(step) / (o_.x_tolerance * (fp.upper - fp.lower))));
  }
  return worst;
}

DischargeEvaluation Calibration::evaluation(const std::vector<PointSolution>& sol, double cell_size) const {
  DischargeEvaluation e;
  e.cell_size = cell_size;
  e.solutions = sol;
  residuals(sol, &e.residuals);
  for (const auto& x : e.residuals) e.chi2 += x.residual * x.residual;
  return e;
}

DischargeCalibrationResult Calibration::run() {
  r_.free = o_.free;
  const std::size_t np = o_.free.size();
  std::vector<double> p0(np);
  for (std::size_t j = 0; j < np; ++j) p0[j] = o_.free[j].start;
  // GSL sees the start as x0 = x(p0), whose round trip p(x0) can differ from p0 by an ulp: another
  // case (cache key), which would solve every point of the start again; p_of maps x0 back to p0.
  x0_.resize(np);
  for (std::size_t j = 0; j < np; ++j) x0_[j] = to_x(p0[j], o_.free[j]);
  p0_ = p0;
  say("calibrate: model " + o_.model + ", " + std::to_string(points_.size()) + " point(s), start " +
      parameters_text(p0) + " (" + o_.start_source + ")");
  try {
    // The start, with the 2h solves that give the continuum's discretisation error.
    std::vector<bool> ok;
    const auto start = solve_sets({p0}, o_.search_cell_size, true, ok);
    if (!ok[0]) throw CaseError("command line", "--free", "the starting parameters " + parameters_text(p0) + " are outside the model's domain");
    build_slots(start[0]);
    build_errors(start[0]);
    r_.n_residuals = slots_.size();
    r_.start = evaluation(start[0], o_.search_cell_size);
    if (slots_.size() < np) {
      r_.status = "too_few_residuals";
      r_.message = "cannot fit " + std::to_string(np) + " free parameter(s) to " + std::to_string(slots_.size()) +
                   " residual(s) (points x targets); free fewer (--free) or add targets (--targets) or points";
      r_.search = r_.start;
      return r_;
    }
    r_.dof = slots_.size() - np;
    current_f_ = residuals(start[0], nullptr);

    GslHandlerOff handler;
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    // Double dogleg: Gauss-Newton steps wherever they fit the trust region. Measured on the
    // analytic test problem: Levenberg-Marquardt's damping crawled along the valley where mu_s and
    // mu_2 trade off (10 iterations to 1e-4 of the truth, still 0.3 sigma off when the step test
    // stopped it); the dogleg is within 0.05 sigma in 3.
    params.trs = gsl_multifit_nlinear_trs_ddogleg;
    // Levenberg's scaling (D = I): the trust region is a ball in x, where every parameter spans
    // [-pi/2, pi/2] over its bounds, so the first radius (GSL: 0.3) moves no parameter by more than
    // about 15 % of its range (More's scaling let the first step jump to a corner, measured).
    params.scale = gsl_multifit_nlinear_scale_levenberg;
    gsl_multifit_nlinear_fdf fdf;
    fdf.f = f_callback;
    fdf.df = df_callback;
    fdf.fvv = nullptr;
    fdf.n = slots_.size();
    fdf.p = np;
    fdf.params = this;
    std::unique_ptr<gsl_multifit_nlinear_workspace, void (*)(gsl_multifit_nlinear_workspace*)> w(
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, slots_.size(), np), gsl_multifit_nlinear_free);
    std::unique_ptr<gsl_vector, void (*)(gsl_vector*)> x(gsl_vector_alloc(np), gsl_vector_free);
    for (std::size_t j = 0; j < np; ++j) gsl_vector_set(x.get(), j, x0_[j]);
    auto rethrow = [&](int status, const char* what) {
      if (pending_) std::rethrow_exception(std::exchange(pending_, nullptr));
      if (status) throw SolveFailed(std::string(what) + ": " + gsl_strerror(status));
    };
    double chi2 = 0;
    for (double v : current_f_) chi2 += v * v;
    say("calibrate: iteration 0: " + parameters_text(p0) + "; chi2 " + short_number(chi2) + " (" +
        std::to_string(slots_.size()) + " residuals)");
    std::vector<double> p_last = p0;
    int it = 0;
    std::optional<Eigen::MatrixXd> C;  // the covariance at the solution, in p
    std::vector<double> p;             // the solution
    std::vector<std::vector<PointSolution>> fin;  // its solves
    for (int round = 0;; ++round) {
      // (Re)started at x: GSL evaluates f and the Jacobian there (both known after a restart).
      rethrow(gsl_multifit_nlinear_init(x.get(), &fdf, w.get()), "gsl_multifit_nlinear_init");
      iterate(w.get(), p_last, it);
      // The covariance in p: (J_p^T J_p)^-1 of a finite-difference Jacobian at the solution (the
      // residuals are already weighted), never of a Broyden update.
      gsl_vector_memcpy(x.get(), gsl_multifit_nlinear_position(w.get()));
      p = p_of(x.get());
      fin = solve_sets({p}, o_.search_cell_size, false, ok);
      const auto f_final = residuals(fin[0], nullptr);
      const bool was_fd = jac_ && jac_->p == p && jac_->finite_difference;
      const Eigen::MatrixXd& J = jacobian_at(p, f_final, true);
      C = normal_inverse(J);
      if (!r_.converged || was_fd || !C || o_.jacobian != "broyden") break;
      // A solution found on updated Jacobians: is it one on the finite-difference Jacobian too?
      const double excess = gauss_newton_excess(p, f_final, J, *C);
      if (excess <= 1) {
        say("calibrate: the finite-difference Jacobian at " + parameters_text(p) + " confirms the solution");
        break;
      }
      r_.converged = false;
      if (round >= kMaxBroydenRestarts || it >= o_.max_iterations) {
        r_.gsl_reason = "the finite-difference Jacobian at the solution of the Broyden search still asks for a step " +
                        short_number(excess) + " times the convergence test's";
        break;
      }
      ++r_.broyden_restarts;
      say("calibrate: the finite-difference Jacobian at " + parameters_text(p) + " asks for a step " + short_number(excess) +
          " times the convergence test's; the search goes on from there");
      r_.gsl_reason.clear();
      current_f_ = f_final;
      p_last = p;
    }

    r_.value = p;
    const bool invertible = C.has_value();
    if (!invertible) C = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(np), static_cast<Eigen::Index>(np), kNaN);
    r_.covariance.assign(np, std::vector<double>(np));
    r_.correlation.assign(np, std::vector<double>(np));
    r_.error.resize(np);
    r_.at_bound.resize(np);
    for (std::size_t a = 0; a < np; ++a) {
      const auto ia = static_cast<Eigen::Index>(a);
      r_.error[a] = (*C)(ia, ia) >= 0 ? std::sqrt((*C)(ia, ia)) : kNaN;
      for (std::size_t b = 0; b < np; ++b) {
        const auto ib = static_cast<Eigen::Index>(b);
        r_.covariance[a][b] = (*C)(ia, ib);
        r_.correlation[a][b] = (*C)(ia, ib) / std::sqrt((*C)(ia, ia) * (*C)(ib, ib));
      }
      const auto& f = o_.free[a];
      const double tol = kAtBoundFraction * (f.upper - f.lower);
      r_.at_bound[a] = p[a] - f.lower < tol || f.upper - p[a] < tol;
    }
    r_.search = evaluation(fin[0], o_.search_cell_size);

    // The final parameters on each point's own grid, when the search used another one.
    bool other_grid = false;
    for (const auto& pt : points_) other_grid = other_grid || (o_.search_cell_size > 0 && o_.search_cell_size != pt.c.continuum.cell_size);
    if (other_grid) {
      say("calibrate: the final parameters on the cases' own grids");
      const auto fg = solve_sets({p}, 0, true, ok);
      // Their own discretisation errors weigh the final residuals.
      build_errors(fg[0]);
      r_.final_grid = evaluation(fg[0], 0);
      r_.final_resolved = true;
    } else {
      r_.final_grid = r_.search;
    }

    for (std::size_t a = 0; a < np; ++a)
      if (r_.at_bound[a]) {
        r_.status = "at_bound";
        r_.message = o_.free[a].key + " = " + short_number(p[a]) + " is at its bound [" + short_number(o_.free[a].lower) +
                     ", " + short_number(o_.free[a].upper) + "]: the fit wants it beyond (--bound " + o_.free[a].key +
                     "=LO:HI moves the bound; the model may not reproduce these targets)";
        return r_;
      }
    if (!invertible) {
      r_.status = "singular";
      r_.message = "the free parameters are not all determined by the targets (J^T J is singular): free fewer";
      return r_;
    }
    if (!r_.converged) {
      r_.status = "not_converged";
      r_.message = "the fit did not converge in " + std::to_string(r_.iterations) + " iterations (" + r_.gsl_reason +
                   "); rerun with a larger --max-iterations: the solves so far are cached";
      return r_;
    }
  } catch (const SolveFailed& e) {
    r_.status = "solve_failed";
    r_.message = e.what();
  }
  return r_;
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

const std::vector<std::string>& discharge_target_names() {
  static const std::vector<std::string> names = {"m_f", "sigma_base", "sigma_t", "y_t", "K"};
  return names;
}

std::string target_summary_key(const std::string& target) {
  if (target == "m_f") return "mass_flow_rate";
  if (target == "sigma_base") return "sigma_yy_base_mean";
  if (target == "sigma_t") return "sigma_yy_at_y_t_axis";
  if (target == "y_t") return "y_t_axis";
  throw std::invalid_argument("target_summary_key: no per-point summary key for target '" + target + "'");
}

const std::vector<std::string>& point_solution_keys() {
  static const std::vector<std::string> keys = {"mass_flow_rate", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis",
                                                "y_t_axis", "bulk_density"};
  return keys;
}

std::vector<DischargePoint> load_discharge_points(const std::vector<fs::path>& point_dirs) {
  std::vector<DischargePoint> out;
  for (const fs::path& dir : point_dirs) {
    DischargePoint p;
    p.dir = dir;
    p.name = dir.filename().string();
    const fs::path case_file = dir / "case.toml", dem_file = dir / "dem" / "summary.json";
    if (!fs::exists(case_file)) throw CaseError(case_file.string(), "(file)", "is missing: a calibration point needs the case it ran");
    if (!fs::exists(dem_file))
      throw CaseError(dem_file.string(), "(file)", "is missing: a discharge calibration needs the DEM's results (run the DEM first)");
    p.c = load_case(case_file);
    try {
      p.dem = read_json_file(dem_file);
    } catch (const std::exception& e) {
      throw CaseError(dem_file.string(), "(file)", e.what());
    }
    out.push_back(std::move(p));
  }
  if (out.empty()) throw CaseError("(directory)", "(points)", "no calibration point given");
  return out;
}

std::vector<std::string> default_free_parameters(const std::string& model) {
  // mu_2 and I0 set the friction where the flow is fast (the orifice: I ~ 0.1-1), which sets m_f;
  // mu_s sets the stagnant zones and the stresses; A the nonlocal spreading of the flow.
  if (model == "nonlocal") return {"rheology.mu_2", "rheology.nonlocal_A", "rheology.mu_s"};
  if (model == "mu_of_I_phi_of_I") return {"rheology.mu_2", "rheology.phi_min", "rheology.mu_s"};
  if (model == "mu_of_I_dilatancy") return {"rheology.mu_2", "rheology.phi_min", "rheology.dilatancy_K"};
  return {"rheology.mu_2", "rheology.mu_s", "rheology.I0"};
}

std::optional<std::pair<double, double>> default_bounds(const std::string& key) {
  static const std::map<std::string, std::pair<double, double>> b = {
      {"rheology.mu_s", {0.05, 1.0}},          {"rheology.mu_2", {0.1, 2.0}},
      {"rheology.I0", {0.01, 5.0}},            {"rheology.nonlocal_A", {0.05, 5.0}},
      {"rheology.phi_max", {0.5, 0.95}},       {"rheology.phi_min", {0.3, 0.9}},
      {"rheology.I_phi", {0.01, 5.0}},         {"rheology.bulk_friction", {0.0, 10.0}},
      {"continuum.wall_friction_limit", {0.05, 1.0}}, {"continuum.wall_slip_velocity", {0.01, 10.0}},
      {"rheology.dilatancy_K", {0.1, 100.0}}};
  if (auto it = b.find(key); it != b.end()) return it->second;
  return std::nullopt;
}

bool search_grid_fits(const Case& c, double cell_size) { return cell_grid_obstacle(c, cell_size).empty(); }

Case calibration_case(const DischargePoint& point, const std::string& model, const std::vector<FreeParameter>& free,
                      const std::vector<double>& p, double cell_size, const std::map<std::string, double>& fixed) {
  std::vector<std::string> overrides = {"rheology.model=\"" + model + "\""};
  for (const auto& [k, v] : fixed) overrides.push_back(k + "=" + format_number(v));
  for (std::size_t j = 0; j < free.size(); ++j) overrides.push_back(free[j].key + "=" + format_number(p[j]));
  // A search grid that cannot place the point's orifice (D = 9 at h = 1) leaves the point on its own.
  if (cell_size > 0 && search_grid_fits(point.c, cell_size))
    overrides.push_back("continuum.cell_size=" + format_number(cell_size));
  return parse_case(case_to_toml(point.c), point.name, overrides);
}

namespace {

std::string hex_key(const std::string& text) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a(text)));
  return buf;
}

}  // namespace

std::string solve_cache_key(const Case& c, bool grid_error) {
  return hex_key("settings\n" + case_settings_text(c) + (grid_error ? "grid_error\n" : ""));
}

std::string legacy_solve_cache_key(const Case& c, bool grid_error) {
  return hex_key(case_to_toml(c) + (grid_error ? "\ngrid_error" : ""));
}

DischargeCalibrationResult calibrate_discharge(const std::vector<DischargePoint>& points,
                                               const DischargeCalibrationOptions& options, const BatchSolver& solve) {
  if (options.free.empty()) throw CaseError("command line", "--free", "no free parameter");
  if (options.jacobian != "broyden" && options.jacobian != "fd")
    throw CaseError("command line", "--jacobian", "'" + options.jacobian + "' is neither broyden nor fd");
  for (const auto& t : options.targets)
    if (std::find(discharge_target_names().begin(), discharge_target_names().end(), t) == discharge_target_names().end())
      throw CaseError("command line", "--targets", "unknown target '" + t + "' (m_f, sigma_base, sigma_t, y_t, K)");
  for (const auto& f : options.free) {
    if (!(f.lower < f.upper)) throw CaseError("command line", "--bound " + f.key, "the lower bound must be below the upper");
    if (!(f.start > f.lower && f.start < f.upper))
      throw CaseError("command line", f.key,
                      "the start " + short_number(f.start) + " lies outside its bounds [" + short_number(f.lower) + ", " +
                          short_number(f.upper) + "] (--bound " + f.key + "=LO:HI)");
  }
  Calibration cal(points, options, solve);
  return cal.run();
}

namespace {

// Every observable of every point's solve (what the verdict tabulates), beside the residuals.
nlohmann::json evaluation_json(const DischargeEvaluation& e, std::size_t np, const std::vector<DischargePoint>& points) {
  nlohmann::json j = {{"cell_size", e.cell_size > 0 ? nlohmann::json(e.cell_size) : nlohmann::json("each point's")},
                      {"chi2", e.chi2}};
  const std::size_t n = e.residuals.size();
  j["chi2_per_dof"] = n > np ? number_or_null(e.chi2 / static_cast<double>(n - np)) : nlohmann::json(nullptr);
  j["points"] = nlohmann::json::array();
  for (std::size_t i = 0; i < e.solutions.size() && i < points.size(); ++i) {
    nlohmann::json pj = {{"point", points[i].name},
                         {"dir", points[i].dir.string()},
                         {"orifice", points[i].c.silo.orifice},
                         {"fill_height", points[i].c.silo.fill_height},
                         {"iterations", e.solutions[i].iterations}};
    for (const auto& [k, v] : e.solutions[i].value) pj["value"][k] = number_or_null(v);
    for (const auto& [k, v] : e.solutions[i].grid_error) pj["grid_error"][k] = number_or_null(v);
    j["points"].push_back(pj);
  }
  j["residuals"] = nlohmann::json::array();
  for (const auto& r : e.residuals)
    j["residuals"].push_back({{"point", r.point},
                              {"target", r.target},
                              {"dem", number_or_null(r.dem)},
                              {"dem_stderr", number_or_null(r.dem_error)},
                              {"continuum", number_or_null(r.continuum)},
                              {"continuum_error", number_or_null(r.continuum_error)},
                              {"continuum_error_source", r.continuum_error_source},
                              {"relative_difference", number_or_null(r.dem != 0 ? (r.continuum - r.dem) / r.dem : kNaN)},
                              {"residual", number_or_null(r.residual)}});
  return j;
}

}  // namespace

nlohmann::json discharge_calibration_json(const DischargeCalibrationResult& r, const DischargeCalibrationOptions& o,
                                          const std::vector<DischargePoint>& points) {
  const std::size_t np = r.free.size();
  nlohmann::json j;
  j["model"] = o.model;
  j["target"] = "discharge";
  j["targets"] = o.targets;
  j["status"] = r.status;
  j["message"] = r.message;
  j["start_from"] = o.start_source;
  j["fixed"] = nlohmann::json::object();  // keys of the start file held in every solve
  for (const auto& [k, v] : o.fixed) j["fixed"][k] = v;
  j["points"] = nlohmann::json::array();
  for (const auto& p : points) j["points"].push_back(p.dir.string());
  j["parameters"] = nlohmann::json::array();
  for (std::size_t a = 0; a < np; ++a) {
    const bool have = a < r.value.size();
    j["parameters"].push_back({{"key", r.free[a].key},
                               {"start", r.free[a].start},
                               {"lower", r.free[a].lower},
                               {"upper", r.free[a].upper},
                               {"value", have ? number_or_null(r.value[a]) : nlohmann::json(nullptr)},
                               {"stderr", a < r.error.size() ? number_or_null(r.error[a]) : nlohmann::json(nullptr)},
                               {"at_bound", a < r.at_bound.size() && r.at_bound[a]}});
  }
  auto matrix = [](const std::vector<std::vector<double>>& m) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& row : m) {
      nlohmann::json rj = nlohmann::json::array();
      for (double v : row) rj.push_back(number_or_null(v));
      out.push_back(rj);
    }
    return out;
  };
  j["covariance"] = matrix(r.covariance);
  j["correlation"] = matrix(r.correlation);
  j["errors_definition"] =
      "standard errors from (J^T J)^-1 of the weighted residuals at the solution (forward differences in the "
      "parameters); the weights are the DEM's standard errors and the continuum's discretisation error, taken at "
      "face value: multiply by sqrt(chi2_per_dof) if chi2_per_dof is well above 1";
  j["residual_definition"] = "(continuum - DEM) / sqrt(DEM stderr^2 + continuum error^2)";
  j["n_residuals"] = r.n_residuals;
  j["dof"] = r.dof;
  j["iterations"] = r.iterations;
  j["converged"] = r.converged;
  j["gsl_reason"] = r.gsl_reason;
  j["jacobian"] = {{"method", o.jacobian},
                   {"finite_difference", r.jacobians_fd},
                   {"broyden_updates", r.jacobians_broyden},
                   {"restarts_after_check", r.broyden_restarts}};
  j["start"] = evaluation_json(r.start, np, points);
  j["search"] = evaluation_json(r.search, np, points);
  j["final"] = evaluation_json(r.final_grid, np, points);
  j["final_resolved_on_case_grid"] = r.final_resolved;
  j["solves_made"] = r.solves_made;
  j["solves_cached"] = r.solves_cached;
  j["solves"] = nlohmann::json::array();
  for (const auto& s : r.solves) {
    nlohmann::json sj = {{"key", s.key},          {"point", s.point},       {"cell_size", s.cell_size},
                         {"cached", s.cached},    {"converged", s.converged}, {"wall_seconds", s.wall_seconds},
                         {"iterations", s.iterations}};
    for (std::size_t a = 0; a < np && a < s.parameters.size(); ++a) sj["parameters"][r.free[a].key] = s.parameters[a];
    j["solves"].push_back(sj);
  }
  j["provenance"] = provenance_json();
  return j;
}

std::string discharge_rheology_toml(const DischargeCalibrationResult& r, const DischargeCalibrationOptions& o,
                                    const std::vector<DischargePoint>& points) {
  const Case c = calibration_case(points.front(), o.model, r.free, r.value, 0, o.fixed);
  const nlohmann::json cj = case_to_json(c);
  std::ostringstream t;
  t << "# Discharge calibration of the " << o.model << " model (siloflow calibrate --target discharge): "
    << "targets";
  for (const auto& x : o.targets) t << " " << x;
  t << " over " << points.size() << " point(s); status " << r.status << ", chi2 " << short_number(r.final_grid.chi2)
    << " for " << r.n_residuals << " residuals.\n# Fitted:";
  for (std::size_t a = 0; a < r.free.size(); ++a)
    t << " " << r.free[a].key << " = " << short_number(r.value[a]) << " +- " << short_number(r.error[a]) << ";";
  t << "\n# The other keys are the case's. See discharge.json beside this file.\n[rheology]\n";
  for (const auto& [k, v] : cj.at("rheology").items()) t << k << " = " << v.dump() << "\n";
  bool continuum_block = false;
  for (const auto& f : r.free)
    if (f.key.rfind("continuum.", 0) == 0) {
      if (!continuum_block) t << "\n[continuum]\n";
      continuum_block = true;
      const std::string k = f.key.substr(10);
      t << k << " = " << cj.at("continuum").at(k).dump() << "\n";
    }
  return t.str();
}

}  // namespace silo
