#include "compare/fits/fits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_interp.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_statistics_double.h>

namespace silo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_lengths(std::span<const double> a, std::span<const double> b,
                   std::span<const double> sigma, const char* who) {
  if (a.size() != b.size() || (!sigma.empty() && sigma.size() != a.size())) {
    throw std::invalid_argument(std::string(who) + ": data and sigma differ in length");
  }
}

FitParameter parameter(const LeastSquaresResult& r, std::size_t j) {
  return {r.value[j], r.error[j]};
}

class GslHandlerOff {
 public:
  GslHandlerOff() : previous_(gsl_set_error_handler_off()) {}
  GslHandlerOff(const GslHandlerOff&) = delete;
  GslHandlerOff& operator=(const GslHandlerOff&) = delete;
  ~GslHandlerOff() { gsl_set_error_handler(previous_); }

 private:
  gsl_error_handler_t* previous_;
};

// (1 - exp(-u)) / u and its derivative, with series near u = 0 where both cancel.
double janssen_shape(double u) {
  if (std::abs(u) < 1e-8) return 1 - 0.5 * u;
  return -std::expm1(-u) / u;
}
double janssen_shape_derivative(double u) {
  if (std::abs(u) < 1e-3) return -0.5 + u / 3 - u * u / 8 + u * u * u / 30;
  return (std::exp(-u) * (u + 1) - 1) / (u * u);
}

std::string number(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

}  // namespace

// ---- Beverloo --------------------------------------------------------------------------------------

double beverloo_rate(double D, double C, double k, double phi0) {
  return C * phi0 * std::pow(std::max(D - k, 0.0), 1.5);
}

BeverlooFit fit_beverloo(std::span<const double> D, std::span<const double> m_f,
                         std::span<const double> sigma, double phi0) {
  check_lengths(D, m_f, sigma, "fit_beverloo");
  // Start: m^(2/3) = (C' phi0)^(2/3) (D - k) is a straight line a D + b.
  std::vector<double> xs, ys, ws;
  for (std::size_t i = 0; i < D.size(); ++i) {
    if (!(std::isfinite(D[i]) && m_f[i] > 0 && std::isfinite(m_f[i]))) continue;
    if (!sigma.empty() && !(sigma[i] > 0 && std::isfinite(sigma[i]))) continue;
    xs.push_back(D[i]);
    ys.push_back(std::cbrt(m_f[i] * m_f[i]));
    // error of m^(2/3) is (2/3) m^(-1/3) sigma_m
    if (!sigma.empty()) ws.push_back(std::pow(1.5 * std::cbrt(m_f[i]) / sigma[i], 2));
  }
  double a = 1, b = 0;
  if (xs.size() >= 2) {
    const GslHandlerOff off;
    double c00 = 0, c01 = 0, c11 = 0, sumsq = 0;
    const int st = sigma.empty()
                       ? gsl_fit_linear(xs.data(), 1, ys.data(), 1, xs.size(), &b, &a, &c00, &c01,
                                        &c11, &sumsq)
                       : gsl_fit_wlinear(xs.data(), 1, ws.data(), 1, ys.data(), 1, xs.size(), &b,
                                         &a, &c00, &c01, &c11, &sumsq);
    if (st != GSL_SUCCESS || !(a > 0)) {
      a = 1;
      b = 0;
    }
  }
  std::vector<double> start{std::pow(a, 1.5) / phi0, -b / a};

  const FitModel model = [phi0](double d, std::span<const double> p, std::span<double> grad) {
    const double s = std::max(d - p[1], 0.0);
    grad[0] = phi0 * std::pow(s, 1.5);
    grad[1] = -1.5 * p[0] * phi0 * std::sqrt(s);
    return p[0] * grad[0];
  };
  const LeastSquaresResult r = least_squares_fit(model, D, m_f, sigma, std::move(start));
  BeverlooFit fit;
  fit.C = parameter(r, 0);
  fit.k = parameter(r, 1);
  fit.phi0 = phi0;
  fit.correlation = r.status.covariance[1] / (r.error[0] * r.error[1]);
  fit.status = r.status;
  return fit;
}

// ---- Janssen ---------------------------------------------------------------------------------------

double janssen_stress(double depth, double K, double gamma, double W, double mu_w) {
  // sigma = gamma z (1 - exp(-u)) / u with u = 2 mu_w K z / W
  return gamma * depth * janssen_shape(2 * mu_w * K * depth / W);
}

JanssenFit fit_janssen(std::span<const double> depth, std::span<const double> sigma_yy,
                       double gamma, double W, double mu_w, std::span<const double> sigma) {
  check_lengths(depth, sigma_yy, sigma, "fit_janssen");
  if (!(W > 0 && mu_w > 0 && gamma > 0)) {
    throw std::invalid_argument("fit_janssen: gamma, W and mu_w must be positive");
  }
  const double a = 2 * mu_w / W;
  const FitModel model = [=](double z, std::span<const double> p, std::span<double> grad) {
    const double u = a * p[0] * z;
    grad[0] = gamma * z * janssen_shape_derivative(u) * a * z;
    return gamma * z * janssen_shape(u);
  };
  const LeastSquaresResult r = least_squares_fit(model, depth, sigma_yy, sigma, {1.0});
  JanssenFit fit;
  fit.K = parameter(r, 0);
  fit.gamma = gamma;
  fit.W = W;
  fit.mu_w = mu_w;
  fit.status = r.status;
  return fit;
}

// ---- mu(I) -----------------------------------------------------------------------------------------

double mu_of_I(double I, double mu_s, double mu_2, double I0) {
  return mu_s + (mu_2 - mu_s) * I / (I0 + I);
}

MuOfIFit fit_mu_of_I(std::span<const double> I, std::span<const double> mu,
                     std::span<const double> sigma) {
  check_lengths(I, mu, sigma, "fit_mu_of_I");
  std::vector<double> xs, ys, ss;
  for (std::size_t i = 0; i < I.size(); ++i) {
    if (!(I[i] >= 0 && std::isfinite(I[i]) && std::isfinite(mu[i]))) continue;
    if (!sigma.empty() && !std::isfinite(sigma[i])) continue;
    xs.push_back(I[i]);
    ys.push_back(mu[i]);
    if (!sigma.empty()) ss.push_back(sigma[i]);
  }
  if (xs.size() < 4) throw std::invalid_argument("fit_mu_of_I: needs at least 4 finite points");
  for (double s : ss) {
    if (!(s > 0)) throw std::invalid_argument("fit_mu_of_I: sigma must be > 0");
  }
  MuOfIFit fit;
  fit.I_min = *std::min_element(xs.begin(), xs.end());
  fit.I_max = *std::max_element(xs.begin(), xs.end());

  // Start: for fixed I0 the model is linear in (mu_s, mu_2) with basis I0/(I0+I), I/(I0+I).
  const std::size_t n = xs.size();
  std::vector<double> start{kNaN, kNaN, kNaN};
  {
    const GslHandlerOff off;
    std::unique_ptr<gsl_multifit_linear_workspace, void (*)(gsl_multifit_linear_workspace*)> work(
        gsl_multifit_linear_alloc(n, 2), gsl_multifit_linear_free);
    std::unique_ptr<gsl_matrix, void (*)(gsl_matrix*)> X(gsl_matrix_alloc(n, 2), gsl_matrix_free);
    std::unique_ptr<gsl_matrix, void (*)(gsl_matrix*)> cov(gsl_matrix_alloc(2, 2), gsl_matrix_free);
    std::unique_ptr<gsl_vector, void (*)(gsl_vector*)> c(gsl_vector_alloc(2), gsl_vector_free);
    if (!work || !X || !cov || !c) throw std::bad_alloc();
    gsl_vector_view y = gsl_vector_view_array(ys.data(), n);
    std::vector<double> w(n, 1.0);
    for (std::size_t i = 0; i < ss.size(); ++i) w[i] = 1 / (ss[i] * ss[i]);
    gsl_vector_view wv = gsl_vector_view_array(w.data(), n);
    const double lo = std::log(std::max(fit.I_min, 1e-3 * fit.I_max) / 10);
    const double hi = std::log(std::max(fit.I_max, 1e-12) * 10);
    double best = std::numeric_limits<double>::infinity();
    constexpr int steps = 60;
    for (int s = 0; s <= steps; ++s) {
      const double I0 = std::exp(lo + (hi - lo) * s / steps);
      for (std::size_t i = 0; i < n; ++i) {
        gsl_matrix_set(X.get(), i, 0, I0 / (I0 + xs[i]));
        gsl_matrix_set(X.get(), i, 1, xs[i] / (I0 + xs[i]));
      }
      double chi2 = 0;
      if (gsl_multifit_wlinear(X.get(), &wv.vector, &y.vector, c.get(), cov.get(), &chi2,
                               work.get()) != GSL_SUCCESS) {
        continue;
      }
      if (chi2 < best) {
        best = chi2;
        start = {gsl_vector_get(c.get(), 0), gsl_vector_get(c.get(), 1), std::log(I0)};
      }
    }
  }
  if (!std::isfinite(start[0])) start = {ys.front(), ys.back(), std::log(0.5 * (fit.I_min + fit.I_max))};

  // Parameters (mu_s, mu_2, q = ln I0).
  const FitModel model = [](double x, std::span<const double> p, std::span<double> grad) {
    const double I0 = std::exp(p[2]);
    const double den = I0 + x;
    grad[0] = I0 / den;
    grad[1] = x / den;
    grad[2] = -(p[1] - p[0]) * x * I0 / (den * den);  // d/dq = I0 d/dI0
    return p[0] + (p[1] - p[0]) * x / den;
  };
  const LeastSquaresResult r = least_squares_fit(model, xs, ys, ss, std::move(start));
  fit.mu_s = parameter(r, 0);
  fit.mu_2 = parameter(r, 1);
  const double I0 = std::exp(r.value[2]);
  fit.I0 = {I0, I0 * r.error[2]};
  fit.status = r.status;
  // Report the covariance in (mu_s, mu_2, I0): row and column 2 scale by dI0/dq = I0.
  for (std::size_t a = 0; a < 3; ++a) {
    fit.status.covariance[a * 3 + 2] *= I0;
    fit.status.covariance[2 * 3 + a] *= I0;
  }
  return fit;
}

std::string rheology_toml(const MuOfIFit& fit) {
  const FitStatus& s = fit.status;
  std::string out = "[rheology]\n";
  out += "# mu(I) = mu_s + (mu_2 - mu_s) I / (I0 + I), least squares (GSL trust region, LM)\n";
  out += "# on " + std::to_string(s.n_points) + " points with I in [" + number(fit.I_min) + ", " +
         number(fit.I_max) + "]; chi2 = " + number(s.chi2) + " for " + std::to_string(s.dof) +
         " dof\n";
  out += s.weighted ? "# errors: from the given measurement errors, not rescaled\n"
                    : "# errors: scaled by chi2/dof (no measurement errors given)\n";
  if (!s.converged) out += "# WARNING: the fit did not converge (" + s.message + ")\n";
  const auto line = [&](const char* key, const FitParameter& p) {
    out += std::string(key) + " = " + number(p.value) + "  # +- " + number(p.error) +
           " (one standard error)\n";
  };
  line("mu_s", fit.mu_s);
  line("mu_2", fit.mu_2);
  line("I0", fit.I0);
  return out;
}

// ---- velocity-scaling collapse -----------------------------------------------------------------

CollapseQuality collapse_quality(std::span<const Curve> curves, std::span<const double> scales) {
  if (curves.size() < 2) throw std::invalid_argument("collapse_quality: needs at least 2 curves");
  if (scales.size() != curves.size()) {
    throw std::invalid_argument("collapse_quality: one scale per curve");
  }
  struct Scaled {
    std::vector<double> x, u;
  };
  std::vector<Scaled> scaled(curves.size());
  CollapseQuality q;
  q.x_min = -std::numeric_limits<double>::infinity();
  q.x_max = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const Curve& c = curves[k];
    if (c.x.size() != c.v.size()) throw std::invalid_argument("collapse_quality: x and v differ");
    if (!(std::isfinite(scales[k]) && scales[k] != 0)) {
      throw std::invalid_argument("collapse_quality: scales must be finite and non-zero");
    }
    std::vector<std::pair<double, double>> pts;
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      if (std::isfinite(c.x[i]) && std::isfinite(c.v[i])) pts.emplace_back(c.x[i], c.v[i] / scales[k]);
    }
    std::sort(pts.begin(), pts.end());
    if (pts.size() < 2) throw std::invalid_argument("collapse_quality: a curve has < 2 points");
    for (std::size_t i = 1; i < pts.size(); ++i) {
      if (pts[i].first == pts[i - 1].first) {
        throw std::invalid_argument("collapse_quality: a curve has repeated x");
      }
    }
    for (const auto& [x, u] : pts) {
      scaled[k].x.push_back(x);
      scaled[k].u.push_back(u);
    }
    q.x_min = std::max(q.x_min, scaled[k].x.front());
    q.x_max = std::min(q.x_max, scaled[k].x.back());
  }
  if (!(q.x_min <= q.x_max)) throw std::invalid_argument("collapse_quality: the curves do not overlap");

  std::vector<double> common;
  for (const Scaled& s : scaled) {
    for (double x : s.x) {
      if (x >= q.x_min && x <= q.x_max) common.push_back(x);
    }
  }
  std::sort(common.begin(), common.end());
  common.erase(std::unique(common.begin(), common.end()), common.end());

  const GslHandlerOff off;
  using Interp = std::unique_ptr<gsl_interp, void (*)(gsl_interp*)>;
  std::vector<Interp> interps;
  for (const Scaled& s : scaled) {
    Interp it(gsl_interp_alloc(gsl_interp_linear, s.x.size()), gsl_interp_free);
    if (!it || gsl_interp_init(it.get(), s.x.data(), s.u.data(), s.x.size()) != GSL_SUCCESS) {
      throw std::runtime_error("collapse_quality: cannot set up the interpolation");
    }
    interps.push_back(std::move(it));
  }
  std::vector<double> u(curves.size());
  double sum = 0;
  for (double x : common) {
    for (std::size_t k = 0; k < scaled.size(); ++k) {
      double value = kNaN;
      if (gsl_interp_eval_e(interps[k].get(), scaled[k].x.data(), scaled[k].u.data(), x, nullptr,
                            &value) != GSL_SUCCESS) {
        throw std::runtime_error("collapse_quality: interpolation failed");
      }
      u[k] = value;
    }
    const double mean = gsl_stats_mean(u.data(), 1, u.size());
    if (mean == 0) continue;
    const double r = gsl_stats_sd_m(u.data(), 1, u.size(), mean) / std::abs(mean);
    sum += r;
    q.max_relative_spread = std::max(q.max_relative_spread, r);
    ++q.n_points;
  }
  if (q.n_points > 0) {
    q.mean_relative_spread = sum / static_cast<double>(q.n_points);
  } else {
    q.mean_relative_spread = q.max_relative_spread = kNaN;
  }
  return q;
}

}  // namespace silo
