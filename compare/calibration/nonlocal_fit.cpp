// The fit of the nonlocal amplitude A; the equations, the cells and the errors are in the header.
#include "compare/calibration/nonlocal_fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "compare/io/number_text.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMinA2 = 1e-8;             // A = 1e-4 d: the search's lower end
constexpr std::size_t kScan = 240;          // logarithmic scan of A^2 before the golden section
constexpr double kGoldenTolerance = 1e-13;  // bracket in ln A^2 at the end: A^2 to ~1e-13 relative
constexpr unsigned kBootstrapSeed = 20261215;  // fixed: a rerun gives the same errors

// var(r) as a function of s = xi^2: every d r / d g is alpha + beta s, so var(r) = c0 + c1 s + c2 s^2.
struct Quadratic {
  double c0 = 0, c1 = 0, c2 = 0;
  double at(double s) const { return c0 + s * (c1 + s * c2); }
  void add(double alpha, double beta, double se) {
    c0 += alpha * alpha * se * se;
    c1 += 2 * alpha * beta * se * se;
    c2 += beta * beta * se * se;
  }
};

// A centre cell: r = y - s lap with y = g_C - g_loc, s = xi^2; x = lap / |dmu| (r = y - A^2 x
// uncapped); var: the weight's var(r), from the five cells' g (header).
struct Centre {
  std::size_t set = 0, k = 0;
  double dmu = 0, lap = 0, g_loc = 0, y = 0, x = 0;  // dmu = mu_C - mu_s (signed)
  Quadratic var;
};

bool valid_cell(const FluidityCells& f, std::size_t k) {
  return std::isfinite(f.gammadot[k]) && f.mu[k] > 0 && std::isfinite(f.mu[k]) && std::isfinite(f.P[k]);
}

// The centre at cell k with neighbours nb = {C, E, W, N, S}. var(r) from the errors of
// g_m = gammadot_m / mu_m at the five cells (gammadot_m's and mu_m's): d r / d g_m = alpha_m +
// beta_m s with C (1, 2 (ix2 + iy2)), E and W (0, -ix2), N and S (0, -iy2).
Centre make_centre(const FluidityCells& f, std::size_t set, const std::array<std::size_t, 5>& nb, double mu_s,
                   double b) {
  Centre c;
  c.set = set;
  c.k = nb[0];
  const double ix2 = 1 / (f.grid.dx * f.grid.dx), iy2 = 1 / (f.grid.dy * f.grid.dy);
  const auto g = [&](std::size_t m) { return f.g(nb[m]); };
  c.lap = (g(1) + g(2) - 2 * g(0)) * ix2 + (g(3) + g(4) - 2 * g(0)) * iy2;
  c.dmu = f.mu[c.k] - mu_s;
  c.g_loc = nonlocal_local_fluidity(f.mu[c.k], f.P[c.k], mu_s, b);
  c.y = g(0) - c.g_loc;
  c.x = c.dmu != 0 ? c.lap / std::abs(c.dmu) : 0.0;
  const std::array<double, 5> alpha{1, 0, 0, 0, 0}, beta{2 * (ix2 + iy2), -ix2, -ix2, -iy2, -iy2};
  for (std::size_t m = 0; m < 5; ++m) {
    const std::size_t k = nb[m];
    const double dg_dgd = 1 / f.mu[k], dg_dmu = -g(m) / f.mu[k];  // g = gammadot / mu
    c.var.add(alpha[m] * dg_dgd, beta[m] * dg_dgd, f.gammadot_se[k]);
    c.var.add(alpha[m] * dg_dmu, beta[m] * dg_dmu, f.mu_se[k]);
  }
  return c;
}

// The centres with a defined Laplacian, at this mu_s and b; `offered` counts the centre cells.
std::vector<Centre> centres(const std::vector<FluidityCells>& sets, double mu_s, double b, std::size_t& offered) {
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
        const std::array<std::size_t, 5> nb{k, k + 1, k - 1, k + g.nx, k - g.nx};
        bool ok = true;
        for (std::size_t m = 1; m < 5; ++m) ok = ok && f.neighbour[nb[m]] && valid_cell(f, nb[m]);
        if (ok) out.push_back(make_centre(f, s, nb, mu_s, b));
      }
  }
  return out;
}

bool capped(const Centre& c, double A2, double xi_max) {
  return c.dmu == 0 || A2 / std::abs(c.dmu) >= xi_max * xi_max;  // xi = min(A / sqrt|dmu|, xi_max)
}

// A^2 minimising chi2 (header), or NaN with `why`; `chi2_min` its chi2. weighted false: var = 1.
double minimise_chi2(const std::vector<Centre>& cs, double xi_max, bool weighted, double& chi2_min,
                     std::size_t& evaluations, std::string& why) {
  const double s_cap = xi_max * xi_max;
  const auto chi2 = [&](double A2) {
    ++evaluations;
    double sum = 0;
    for (const Centre& c : cs) {
      const bool cap = capped(c, A2, xi_max);
      const double s = cap ? s_cap : A2 / std::abs(c.dmu), res = c.y - s * c.lap;
      sum += res * res / (weighted ? c.var.at(s) : 1.0);
    }
    return sum;
  };
  // Above xi_max^2 max|dmu| every cell is capped (chi2 constant); A below 1e-4 d is no nonlocal term.
  double dmu_max = 0;
  for (const Centre& c : cs) dmu_max = std::max(dmu_max, std::abs(c.dmu));
  const double q_lo = std::log(kMinA2), q_hi = std::log(std::max(s_cap * dmu_max, 10 * kMinA2));
  std::size_t best = 0;
  double best_chi2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i <= kScan; ++i) {
    const double v = chi2(std::exp(q_lo + (q_hi - q_lo) * static_cast<double>(i) / kScan));
    if (v < best_chi2) best_chi2 = v, best = i;
  }
  if (best == 0) {
    why = "chi2 is least at A = " + shortest_decimal(std::sqrt(kMinA2)) +
          " d, the lower bound: the DEM's fluidity shows no nonlocal term on these cells";
    return kNaN;
  }
  if (best == kScan) {
    why = "chi2 is least where every cell's xi is capped at xi_max: A is not constrained";
    return kNaN;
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
  chi2_min = chi2(A2);
  return A2;
}

// One draw of the inputs from N(value, stderr^2), independently per cell and field (NaN stderr:
// left as is).
std::vector<FluidityCells> perturbed(const std::vector<FluidityCells>& sets, std::mt19937& rng) {
  std::normal_distribution<double> z(0, 1);
  std::vector<FluidityCells> out = sets;
  for (FluidityCells& f : out)
    for (std::size_t k = 0; k < f.mu.size(); ++k)
      for (auto [v, se] : {std::pair{&f.gammadot, &f.gammadot_se}, {&f.mu, &f.mu_se}, {&f.P, &f.P_se}})
        if (std::isfinite((*se)[k])) (*v)[k] += (*se)[k] * z(rng);
  return out;
}

}  // namespace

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

NonlocalFit fit_nonlocal_amplitude(const std::vector<FluidityCells>& sets, double mu_s, double b, double xi_max,
                                   std::size_t bootstrap) {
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
  const std::vector<Centre> cs = centres(sets, mu_s, b, r.centres);
  const std::size_t n = cs.size();
  if (n < 2) {
    r.message = "only " + std::to_string(n) + " flowing cells have a Laplacian (four selected neighbours)";
    return r;
  }
  r.weighted = true;
  for (const Centre& c : cs) {
    r.weighted = r.weighted && std::isfinite(c.var.c0) && c.var.c0 > 0;
    // var(lap g) is var(r)'s s^2 coefficient (d r / d g_m = alpha_m + beta_m s, beta the Laplacian's).
    if (std::abs(c.lap) > 2 * std::sqrt(c.var.c2)) ++r.laplacian_resolved;
  }
  const double A2 = minimise_chi2(cs, xi_max, r.weighted, r.chi2, r.chi2_evaluations, r.message);
  if (!std::isfinite(A2)) return r;
  r.converged = true;
  r.dof = n - 1;
  // Pure noise puts 4.55 % of the |lap g| above 2 standard errors; fewer than 3 binomial sigma
  // above that is no resolved Laplacian: A then fits noise (nonlocal_fit.hpp).
  const double nd = static_cast<double>(n), p_noise = 0.0455;
  if (static_cast<double>(r.laplacian_resolved) < nd * p_noise + 3 * std::sqrt(nd * p_noise * (1 - p_noise))) {
    r.converged = false;
    r.message = "lap g exceeds 2 standard errors on only " + std::to_string(r.laplacian_resolved) + " of " +
                std::to_string(n) + " cells, no more than noise gives: the fluidity's Laplacian is not resolved "
                "and A would fit noise";
  }
  for (const Centre& c : cs) {
    const bool cap = capped(c, A2, xi_max);
    r.cells_used += cap ? 0 : 1;
    r.cells.push_back({c.set, c.k, c.lap, c.g_loc, cap});
  }
  r.cells_capped = n - r.cells_used;
  r.A2.value = A2;
  r.A.value = std::sqrt(A2);
  if (!r.weighted) {  // no input errors: the residuals' scatter, var(A^2) = chi2/dof / sum x^2
    double S = 0;
    for (const Centre& c : cs)
      if (!capped(c, A2, xi_max)) S += c.x * c.x;
    r.A2.error = std::sqrt(r.chi2 / static_cast<double>(r.dof) / S);
    r.A.error = r.A2.error / (2 * r.A.value);
  } else if (bootstrap >= 2) {  // the input errors through the whole fit (header)
    std::mt19937 rng(kBootstrapSeed);
    double s1 = 0, s2 = 0, q1 = 0, q2 = 0;
    std::size_t ok = 0;
    for (std::size_t d = 0; d < bootstrap; ++d) {
      std::size_t unused = 0;
      std::string why;
      double chi2 = 0;
      const double a2 = minimise_chi2(centres(perturbed(sets, rng), mu_s, b, unused), xi_max, true, chi2, unused, why);
      if (!std::isfinite(a2)) continue;
      ++ok;
      s1 += a2, s2 += a2 * a2, q1 += std::sqrt(a2), q2 += a2;
    }
    r.bootstrap = bootstrap;
    r.bootstrap_failed = bootstrap - ok;
    if (ok >= 2) {
      const double m = static_cast<double>(ok);
      r.A2.error = std::sqrt(std::max(0.0, (s2 - s1 * s1 / m) / (m - 1)));
      r.A.error = std::sqrt(std::max(0.0, (q2 - q1 * q1 / m) / (m - 1)));
    }
    if (10 * r.bootstrap_failed > bootstrap)
      r.message = std::to_string(r.bootstrap_failed) + " of " + std::to_string(bootstrap) +
                  " redrawn fits failed: A is barely constrained by the cells";
  }
  r.A_stat_error = r.A.error;
  return r;
}

NonlocalFit fit_nonlocal_amplitude(const std::vector<FluidityCells>& sets, const MuOfIFit& mu_fit, double b_fixed,
                                   double xi_max, std::size_t bootstrap) {
  const auto slope = [&](const Eigen::Vector3d& t) { return b_fixed > 0 ? b_fixed : (t[1] - t[0]) / t[2]; };
  const Eigen::Vector3d theta(mu_fit.mu_s.value, mu_fit.mu_2.value, mu_fit.I0.value);
  const Eigen::Vector3d se(mu_fit.mu_s.error, mu_fit.mu_2.error, mu_fit.I0.error);
  NonlocalFit r = fit_nonlocal_amplitude(sets, theta[0], slope(theta), xi_max, bootstrap);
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
    const NonlocalFit a = fit_nonlocal_amplitude(sets, hi[0], slope(hi), xi_max, 0);
    const NonlocalFit z = fit_nonlocal_amplitude(sets, lo[0], slope(lo), xi_max, 0);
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
