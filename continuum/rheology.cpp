#include "continuum/rheology.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace silo::continuum {

double mu_jop(const Rheology& r, double I) {
  if (!(I > 0)) return r.mu_s;
  if (std::isinf(I)) return r.mu_2;
  return r.mu_s + (r.mu_2 - r.mu_s) * I / (r.I0 + I);
}

namespace {

double mu_bg(const Rheology& r, double I) {
  if (!(I > 0)) return 0.0;
  return std::sqrt(r.alpha / std::log(r.A / I));
}

// Slope mismatch at a candidate junction I1: d/dI of the Barker-Gray branch through (I1, mu(I1))
// minus the Jop slope. BG branch: mu = sqrt(alpha / L), L = ln(A/I), dmu/dI = mu^3 / (2 alpha I).
double slope_mismatch(const Rheology& r, double I1) {
  const double m = mu_jop(r, I1);
  const double bg = m * m * m / (2.0 * r.alpha * I1);
  const double jop = (r.mu_2 - r.mu_s) * r.I0 / ((r.I0 + I1) * (r.I0 + I1));
  return bg - jop;
}

}  // namespace

Rheology make_rheology(const RheologySpec& spec) {
  Rheology r;
  r.mu_s = spec.mu_s;
  r.mu_2 = spec.mu_2;
  r.I0 = spec.I0;
  r.eta_min = spec.eta_min;
  r.eta_max = spec.eta_max;
  r.p_min = spec.p_min;
  r.alpha = spec.barker_gray_alpha;
  if (spec.regularisation == "barker_gray") {
    r.barker_gray = true;
    // The BG slope mu^3/(2 alpha I) diverges as I -> 0 and the Jop slope stays finite: the mismatch
    // is positive at small I. Scan up for the first sign change, then bisect.
    double lo = 1e-12, hi = lo;
    bool found = false;
    for (int k = 0; k < 400; ++k) {
      hi = lo * 1.1;
      if (slope_mismatch(r, lo) > 0 && slope_mismatch(r, hi) <= 0) {
        found = true;
        break;
      }
      lo = hi;
      if (lo > 10.0) break;
    }
    if (!found) throw std::invalid_argument("no C^1 Barker-Gray junction for these mu(I) parameters");
    for (int k = 0; k < 200; ++k) {
      const double mid = 0.5 * (lo + hi);
      (slope_mismatch(r, mid) > 0 ? lo : hi) = mid;
    }
    r.I1 = 0.5 * (lo + hi);
    const double m1 = mu_jop(r, r.I1);
    r.A = r.I1 * std::exp(r.alpha / (m1 * m1));
  } else if (spec.regularisation != "clamp") {
    throw std::invalid_argument("unknown regularisation '" + spec.regularisation + "'");
  }
  return r;
}

double mu_of_I(const Rheology& r, double I) {
  if (r.barker_gray && I < r.I1) return mu_bg(r, I);
  return mu_jop(r, I);
}

double inertial_number(const Rheology& r, double gammadot, double p) {
  if (!(p > 0)) return std::numeric_limits<double>::infinity();
  const double pc = std::max(p, r.p_min);
  return std::abs(gammadot) * r.grain_diameter / std::sqrt(pc / r.grain_density);
}

double eta_eff(const Rheology& r, double gammadot, double p) {
  if (!(p > 0)) return r.eta_min;  // unconfined
  const double pc = std::max(p, r.p_min);
  const double gd = std::abs(gammadot);
  // mu(I) p / gammadot >= mu_min p / gammadot: when that exceeds eta_max already, clamp.
  if (gd * r.eta_max <= r.mu_s * pc && !r.barker_gray) return r.eta_max;
  if (!(gd > 0)) return r.eta_max;
  const double I = inertial_number(r, gd, pc);
  const double eta = mu_of_I(r, I) * pc / gd;
  return std::clamp(eta, r.eta_min, r.eta_max);
}

}  // namespace silo::continuum
