// The fit of the nonlocal amplitude A; the equations, the cells and the errors are in the header.
#include "compare/calibration/nonlocal_fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "compare/io/number_text.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMinA2 = 1e-8;           // A = 1e-4 d: the search's lower end
constexpr std::size_t kScan = 240;        // logarithmic scan of A^2 before the golden section
constexpr double kGoldenTolerance = 1e-13;  // bracket in ln A^2 at the end: A^2 to ~1e-13 relative

// A centre cell with its stencil: nb = {C, E, W, N, S} (cell indices in its grid).
struct Centre {
  std::size_t set = 0, offset = 0;  // grid and the first cell of that grid among all grids' cells
  std::array<std::size_t, 5> nb{};
  double dmu = 0, lap = 0, g_loc = 0, y = 0, x = 0;  // dmu = mu_C - mu_s (signed)
};

// The sources of error: gammadot, mu and p of every cell of every grid.
enum Source : std::size_t { kGammadot = 0, kMu = 1, kPressure = 2 };
std::size_t source(const Centre& c, std::size_t cell, Source what) { return 3 * (c.offset + cell) + what; }

struct Term {
  std::size_t source;
  double coef;
};

// d r / d e for r = g_C - g_loc - s lap g, s = xi^2 (A^2 / |dmu| uncapped, xi_max^2 capped), for the
// 11 inputs e of the stencil: g_m = gammadot_m / mu_m at the five cells, mu_C also through g_loc
// and (uncapped) s, p_C through g_loc.
std::array<Term, 12> residual_terms(const Centre& c, const FluidityCells& f, double s, bool cap, double mu_s,
                                    double b) {
  const double ix2 = 1 / (f.grid.dx * f.grid.dx), iy2 = 1 / (f.grid.dy * f.grid.dy);
  const std::array<double, 5> dr_dg{1 + 2 * s * (ix2 + iy2), -s * ix2, -s * ix2, -s * iy2, -s * iy2};
  std::array<Term, 12> t{};
  for (std::size_t m = 0; m < 5; ++m) {
    const std::size_t k = c.nb[m];
    t[2 * m] = {source(c, k, kGammadot), dr_dg[m] / f.mu[k]};
    t[2 * m + 1] = {source(c, k, kMu), -dr_dg[m] * f.g(k) / f.mu[k]};
  }
  const std::size_t kc = c.nb[0];
  const double mu = f.mu[kc], p = f.P[kc];
  const bool local = mu > mu_s && p > 0;
  const double dgl_dmu = local ? std::sqrt(p) * mu_s / (b * mu * mu) : 0.0;
  const double dgl_dp = local ? c.g_loc / (2 * p) : 0.0;
  // d s / d mu = -s / dmu, so -(d s / d mu) lap g = s lap g / dmu.
  t[10] = {source(c, kc, kMu), -dgl_dmu + (cap ? 0.0 : s * c.lap / c.dmu)};
  t[11] = {source(c, kc, kPressure), -dgl_dp};
  return t;
}

double source_stderr(const std::vector<FluidityCells>& sets, const std::vector<std::size_t>& offsets,
                     std::size_t src) {
  const std::size_t cell = src / 3;
  const std::size_t set = static_cast<std::size_t>(
      std::upper_bound(offsets.begin(), offsets.end(), cell) - offsets.begin() - 1);
  const FluidityCells& f = sets[set];
  const std::size_t k = cell - offsets[set];
  switch (src % 3) {
    case kGammadot: return f.gammadot_se[k];
    case kMu: return f.mu_se[k];
    default: return f.P_se[k];
  }
}

bool valid_cell(const FluidityCells& f, std::size_t k) {
  return std::isfinite(f.gammadot[k]) && f.mu[k] > 0 && std::isfinite(f.mu[k]) && std::isfinite(f.P[k]);
}

// The centres with a defined Laplacian, at this mu_s and b.
std::vector<Centre> centres(const std::vector<FluidityCells>& sets, const std::vector<std::size_t>& offsets,
                            double mu_s, double b, std::size_t& offered) {
  std::vector<Centre> out;
  offered = 0;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const FluidityCells& f = sets[s];
    const FieldGrid& g = f.grid;
    for (std::size_t j = 0; j < g.ny; ++j)
      for (std::size_t i = 0; i < g.nx; ++i) {
        const std::size_t k = g.index(i, j);
        if (!f.centre[k]) continue;
        ++offered;
        if (i == 0 || j == 0 || i + 1 == g.nx || j + 1 == g.ny || !valid_cell(f, k)) continue;
        Centre c;
        c.set = s;
        c.offset = offsets[s];
        c.nb = {k, k + 1, k - 1, k + g.nx, k - g.nx};
        bool ok = true;
        for (std::size_t m = 1; m < 5; ++m) ok = ok && f.neighbour[c.nb[m]] && valid_cell(f, c.nb[m]);
        if (!ok) continue;
        const auto gv = [&](std::size_t m) { return f.g(c.nb[m]); };
        c.lap = (gv(1) + gv(2) - 2 * gv(0)) / (g.dx * g.dx) + (gv(3) + gv(4) - 2 * gv(0)) / (g.dy * g.dy);
        c.dmu = f.mu[k] - mu_s;
        c.g_loc = nonlocal_local_fluidity(f.mu[k], f.P[k], mu_s, b);
        c.y = gv(0) - c.g_loc;
        c.x = c.dmu != 0 ? c.lap / std::abs(c.dmu) : 0.0;
        out.push_back(c);
      }
  }
  return out;
}

bool capped(const Centre& c, double A2, double xi_max) {
  return c.dmu == 0 || A2 / std::abs(c.dmu) >= xi_max * xi_max;  // xi = min(A / sqrt|dmu|, xi_max)
}

}  // namespace

double nonlocal_local_fluidity(double mu, double p, double mu_s, double b) {
  if (!(p > 0) || !(mu > mu_s)) return 0.0;
  return std::sqrt(p) * (mu - mu_s) / (b * mu);
}

double nonlocal_cooperativity_length(double mu, double mu_s, double A, double xi_max) {
  const double dmu = std::abs(mu - mu_s);
  if (!(dmu > 0)) return xi_max;
  return std::min(A / std::sqrt(dmu), xi_max);
}

FluidityCells fluidity_cells(const CellFields& c) {
  FluidityCells f;
  f.grid = c.grid;
  f.gammadot = c.gammadot;
  f.gammadot_se = c.gammadot_se;
  f.mu = c.mu;
  f.mu_se = c.mu_se;
  f.P = c.P;
  f.P_se = c.P_se;
  f.centre = c.flowing;
  f.neighbour = c.candidate;
  return f;
}

NonlocalFit fit_nonlocal_amplitude(const std::vector<FluidityCells>& sets, double mu_s, double b, double xi_max) {
  NonlocalFit r;
  r.mu_s = mu_s;
  r.b = b;
  r.xi_max = xi_max;
  r.b_derived = {b, 0.0};
  r.A_mu_error = 0;
  if (!(b > 0) || !(xi_max > 0)) {
    r.message = "b and xi_max must be > 0";
    return r;
  }
  std::vector<std::size_t> offsets{0};
  for (const auto& f : sets) offsets.push_back(offsets.back() + f.grid.size());
  const std::vector<Centre> cs = centres(sets, offsets, mu_s, b, r.centres);
  const std::size_t n = cs.size();
  if (n < 2) {
    r.message = "only " + std::to_string(n) + " flowing cells have a Laplacian (four selected neighbours)";
    return r;
  }
  const auto variance = [&](const Centre& c, double s, bool cap) {
    double v = 0;
    for (const Term& t : residual_terms(c, sets[c.set], s, cap, mu_s, b)) {
      const double se = source_stderr(sets, offsets, t.source);
      v += t.coef * t.coef * se * se;
    }
    return v;
  };
  r.weighted = true;
  for (const Centre& c : cs) {
    const double v = variance(c, 0.0, false);
    r.weighted = r.weighted && std::isfinite(v) && v > 0;
  }
  // chi2(A^2) = sum r^2 / var(r) with s = min(A^2 / |dmu|, xi_max^2): continuous in A^2.
  const auto chi2 = [&](double A2) {
    ++r.iterations;
    double sum = 0;
    for (const Centre& c : cs) {
      const bool cap = capped(c, A2, xi_max);
      const double s = cap ? xi_max * xi_max : A2 / std::abs(c.dmu);
      const double res = c.y - s * c.lap;
      sum += res * res / (r.weighted ? variance(c, s, cap) : 1.0);
    }
    return sum;
  };
  // A^2 beyond xi_max^2 max|dmu| caps every cell (chi2 constant); A below 1e-4 d is no nonlocal term.
  double dmu_max = 0;
  for (const Centre& c : cs) dmu_max = std::max(dmu_max, std::abs(c.dmu));
  const double q_lo = std::log(kMinA2), q_hi = std::log(std::max(xi_max * xi_max * dmu_max, 10 * kMinA2));
  std::size_t best = 0;
  std::vector<double> scan(kScan + 1);
  for (std::size_t i = 0; i <= kScan; ++i) {
    scan[i] = chi2(std::exp(q_lo + (q_hi - q_lo) * static_cast<double>(i) / kScan));
    if (scan[i] < scan[best]) best = i;
  }
  if (best == 0) {
    r.message = "chi2 is least at A = " + shortest_decimal(std::sqrt(kMinA2)) +
                " d, the lower bound: the DEM's fluidity shows no nonlocal term on these cells";
    return r;
  }
  if (best == kScan) {
    r.message = "chi2 is least where every cell's xi is capped at xi_max: A is not constrained";
    return r;
  }
  // Golden section in ln A^2 within the scan's bracket.
  const double step = (q_hi - q_lo) / kScan, phi = 0.5 * (std::sqrt(5.0) - 1);
  double a = q_lo + step * static_cast<double>(best - 1), d = q_lo + step * static_cast<double>(best + 1);
  double u = d - phi * (d - a), v = a + phi * (d - a);
  double fu = chi2(std::exp(u)), fv = chi2(std::exp(v));
  while (d - a > kGoldenTolerance) {
    if (fu < fv) {
      d = v, v = u, fv = fu;
      u = d - phi * (d - a);
      fu = chi2(std::exp(u));
    } else {
      a = u, u = v, fu = fv;
      v = a + phi * (d - a);
      fv = chi2(std::exp(v));
    }
  }
  const double A2 = std::exp(0.5 * (a + d));
  r.converged = true;
  r.chi2 = chi2(A2);
  r.dof = n - 1;
  // The statistical error: first-order propagation through the estimating equation (header).
  double S = 0;
  std::vector<double> acc(3 * offsets.back(), 0.0);
  for (const Centre& c : cs) {
    if (capped(c, A2, xi_max)) continue;
    ++r.cells_used;
    // The noise-free x the first-order formula needs, from the model at the fit: y / A^2 (y holds
    // one cell's g, x its Laplacian, several times noisier; with the noisy x the cancellation
    // between neighbouring equations that share a cell is lost and the error overestimated).
    const double s = A2 / std::abs(c.dmu), w = r.weighted ? 1 / variance(c, s, false) : 1.0, x = c.y / A2;
    S += w * x * x;
    if (r.weighted)
      for (const Term& t : residual_terms(c, sets[c.set], s, false, mu_s, b)) acc[t.source] += w * x * t.coef;
  }
  r.cells_capped = n - r.cells_used;
  double var_A2 = 0;
  if (r.weighted) {
    for (std::size_t src = 0; src < acc.size(); ++src)
      if (acc[src] != 0) {
        const double se = source_stderr(sets, offsets, src);
        var_A2 += acc[src] * acc[src] * se * se;
      }
    var_A2 /= S * S;
  } else {
    var_A2 = r.chi2 / static_cast<double>(r.dof) / S;
  }
  r.A2 = {A2, std::sqrt(var_A2)};
  r.A = {std::sqrt(A2), r.A2.error / (2 * std::sqrt(A2))};
  r.A_stat_error = r.A.error;
  r.cells.reserve(n);
  for (const Centre& c : cs) r.cells.push_back({c.set, c.nb[0], c.lap, c.g_loc, capped(c, A2, xi_max)});
  return r;
}

NonlocalFit fit_nonlocal_amplitude(const std::vector<FluidityCells>& sets, const MuOfIFit& mu_fit, double b_fixed,
                                   double xi_max) {
  const auto slope = [&](const Eigen::Vector3d& t) { return b_fixed > 0 ? b_fixed : (t[1] - t[0]) / t[2]; };
  const Eigen::Vector3d theta(mu_fit.mu_s.value, mu_fit.mu_2.value, mu_fit.I0.value);
  const Eigen::Vector3d se(mu_fit.mu_s.error, mu_fit.mu_2.error, mu_fit.I0.error);
  NonlocalFit r = fit_nonlocal_amplitude(sets, theta[0], slope(theta), xi_max);
  Eigen::Matrix3d C = Eigen::Matrix3d::Constant(kNaN);
  if (mu_fit.status.covariance.size() == 9)
    C = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(mu_fit.status.covariance.data());
  if (b_fixed > 0) {
    r.b_derived = {b_fixed, 0.0};
  } else {  // b = (mu_2 - mu_s) / I0
    const Eigen::Vector3d db(-1 / theta[2], 1 / theta[2], -(theta[1] - theta[0]) / (theta[2] * theta[2]));
    r.b_derived = {r.b, std::sqrt(db.dot(C * db))};
  }
  if (!r.converged) return r;
  Eigen::Vector3d J = Eigen::Vector3d::Zero();
  for (int p = 0; p < 3; ++p) {
    if (b_fixed > 0 && p > 0) break;  // a fixed b: A depends on mu_s only
    if (!(std::isfinite(se[p]) && se[p] > 0)) {
      r.A_mu_error = kNaN;
      r.message = "the mu(I) fit has no finite standard error: A's error from mu(I) is unknown";
      r.A.error = kNaN;
      return r;
    }
    Eigen::Vector3d hi = theta, lo = theta;
    hi[p] += se[p];
    lo[p] -= se[p];
    const NonlocalFit a = fit_nonlocal_amplitude(sets, hi[0], slope(hi), xi_max);
    const NonlocalFit z = fit_nonlocal_amplitude(sets, lo[0], slope(lo), xi_max);
    if (!a.converged || !z.converged) {
      r.A_mu_error = kNaN;
      r.A.error = kNaN;
      r.message = "the A fit at mu(I) parameter " + std::to_string(p) + " +- one standard error failed (" +
                  (a.converged ? z.message : a.message) + "): A's error from mu(I) is unknown";
      return r;
    }
    J[p] = (a.A2.value - z.A2.value) / (2 * se[p]);
  }
  if (b_fixed > 0) {  // only J[0] is set: keep NaN-free zeros elsewhere
    C.block<2, 3>(1, 0).setZero();
    C.block<3, 2>(0, 1).setZero();
  }
  const double var_mu_A2 = J.dot(C * J);
  r.A_mu_error = std::sqrt(var_mu_A2) / (2 * r.A.value);
  r.A.error = std::hypot(r.A_stat_error, r.A_mu_error);
  return r;
}

}  // namespace silo
