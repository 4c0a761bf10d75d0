// nonlocal: the nonlocal granular fluidity model (Kamrin & Koval 2012; Henann & Kamrin 2013),
// docs/physics.md 11.3. The fluidity g = gammadot / mu solves
//   g - xi(mu)^2 lap g = g_loc(mu, p)                               (continuum/fluidity.cpp)
//   g_loc = sqrt(p / (rho d^2)) (mu - mu_s) / (b mu)  for mu > mu_s, else 0
//   xi(mu) = min(A d / sqrt(|mu - mu_s|), xi_max)
// g_loc inverts the linear local law mu = mu_s + b I (Henann & Kamrin's form; finite for every mu,
// unlike the inverted Jop law, which diverges at mu_2). The stress follows from tau = mu p =
// gammadot p / g: eta = p / g, clamped to [eta_min, eta_max].
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "compare/case/case_file.hpp"
#include "continuum/nonlocal_law.hpp"
#include "continuum/rheology.hpp"
#include "continuum/rheology_model.hpp"

namespace silo::continuum {

namespace {

struct NonlocalParameters {
  double mu_s = 0.32, b = 0.7, A = 0.48, xi_max = 10.0;
  FluidityBoundary boundary = FluidityBoundary::neumann;
};

class NonlocalModel final : public RheologyModel, public FluidityLaw {
 public:
  NonlocalModel(const Rheology& r, const NonlocalParameters& q, double bulk_density)
      : r_(r), q_(q), rho_b_(bulk_density) {}

  std::string name() const override { return "nonlocal"; }
  std::string description() const override {
    return "nonlocal granular fluidity g - xi^2 lap g = g_loc (Kamrin & Koval 2012; Henann & Kamrin "
           "2013), local law mu = mu_s + b I";
  }
  // eta = p / g (tau = mu p and gammadot = g mu), regularised like the local models: unconfined
  // (p <= 0) eta_min, no fluidity (g <= 0: static) eta_max.
  double viscosity(double /*gammadot*/, double p, double fluidity) const override {
    if (std::isnan(fluidity))
      throw std::invalid_argument("nonlocal rheology: viscosity needs the fluidity g (got NaN)");
    if (!(p > 0)) return r_.eta_min;
    const double pc = std::max(p, r_.p_min);
    if (fluidity * r_.eta_max <= pc) return r_.eta_max;
    return std::clamp(pc / fluidity, r_.eta_min, r_.eta_max);
  }
  double friction(double I) const override {
    if (!(I > 0)) return q_.mu_s;
    return q_.mu_s + q_.b * I;
  }
  double packing_fraction(double /*I*/) const override { return rho_b_; }
  bool nonlocal() const override { return true; }
  const FluidityLaw* fluidity_law() const override { return this; }
  double inertial_number(double gammadot, double p) const override {
    return silo::continuum::inertial_number(r_, gammadot, p);
  }

  // g_loc and xi: continuum/nonlocal_law.hpp; g_loc at max(p, p_min) like the shear law.
  double local_fluidity(double mu, double p) const override {
    if (!(p > 0)) return 0.0;
    return nonlocal_local_fluidity(mu, std::max(p, r_.p_min), q_.mu_s, q_.b, r_.grain_density, r_.grain_diameter);
  }
  double cooperativity_length(double mu) const override {
    return nonlocal_cooperativity_length(mu, q_.mu_s, q_.A, q_.xi_max, r_.grain_diameter);
  }
  FluidityBoundary boundary() const override { return q_.boundary; }

  nlohmann::json parameters() const override {
    return {{"model", name()},
            {"mu_s", q_.mu_s},
            {"b", q_.b},
            {"A", q_.A},
            {"xi_max", q_.xi_max},
            {"fluidity_boundary", q_.boundary == FluidityBoundary::local ? "local" : "neumann"},
            {"eta_min", r_.eta_min},
            {"eta_max", r_.eta_max},
            {"p_min", r_.p_min},
            {"bulk_density", rho_b_}};
  }

 private:
  Rheology r_;
  NonlocalParameters q_;
  double rho_b_;
};

}  // namespace

namespace detail {

std::unique_ptr<RheologyModel> make_nonlocal(const Case& c, double bulk_density) {
  const RheologySpec& s = c.rheology;
  const std::string& f = c.source_path;
  if (s.regularisation != "clamp")
    throw CaseError(f, "rheology.regularisation",
                    "must be \"clamp\" for the nonlocal model (the Barker-Gray branch regularises the "
                    "local mu(I) models; the nonlocal model is regularised by its own gradient term)");
  const Rheology r = checked_rheology(c);
  NonlocalParameters q;
  q.mu_s = s.mu_s;
  if (!(s.nonlocal_b >= 0)) throw CaseError(f, "rheology.nonlocal_b", "must be >= 0 (0: (mu_2 - mu_s) / I0)");
  q.b = s.nonlocal_b > 0 ? s.nonlocal_b : (s.mu_2 - s.mu_s) / s.I0;
  if (!(q.b > 0))
    throw CaseError(f, "rheology.nonlocal_b", "the derived slope (mu_2 - mu_s) / I0 must be > 0");
  if (!(s.nonlocal_A > 0)) throw CaseError(f, "rheology.nonlocal_A", "must be > 0");
  q.A = s.nonlocal_A;
  if (!(s.nonlocal_xi_max > 0)) throw CaseError(f, "rheology.nonlocal_xi_max", "must be > 0");
  q.xi_max = s.nonlocal_xi_max;
  if (s.fluidity_boundary == "neumann") q.boundary = FluidityBoundary::neumann;
  else if (s.fluidity_boundary == "local") q.boundary = FluidityBoundary::local;
  else throw CaseError(f, "rheology.fluidity_boundary", "must be \"neumann\" or \"local\"");
  return std::make_unique<NonlocalModel>(r, q, bulk_density);
}

}  // namespace detail

}  // namespace silo::continuum
