// mu_of_I_phi_of_I: compressible mu(I) with phi = Phi(I) (docs/physics.md 11.2; the law in
// continuum/dilatancy_law.hpp).
// Shear stress from the same mu(I) as mu_of_I (rheology.cpp, regularisation included); the isotropic
// stress gets the bulk viscosity zeta = mu_b p / gammadot of Heyman et al. (2017), whose bound on mu_b
// (with any strictly decreasing Phi) makes the compressible equations well posed.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "compare/case/case_file.hpp"
#include "continuum/dilatancy_law.hpp"
#include "continuum/rheology.hpp"
#include "continuum/rheology_model.hpp"

namespace silo::continuum {

namespace {

class PhiOfIModel final : public RheologyModel {
 public:
  PhiOfIModel(const Rheology& r, const DilatancyLaw& law, double mu_b) : r_(r), law_(law), mu_b_(mu_b) {}

  std::string name() const override { return "mu_of_I_phi_of_I"; }
  std::string description() const override {
    return "compressible mu(I) with Phi(I) = phi_max - (phi_max - phi_min) I / (I_phi + I) (da Cruz "
           "et al. 2005) and bulk viscosity mu_b p / gammadot (Heyman et al. 2017)";
  }
  double viscosity(double gammadot, double p, double /*fluidity*/) const override {
    return eta_eff(r_, gammadot, p);
  }
  // zeta = mu_b max(p, p_min) / gammadot, capped at eta_max like eta (rest: the cap); 0 where
  // unconfined (p <= 0), as eta drops to eta_min there.
  double bulk_viscosity(double gammadot, double p) const override {
    if (!(p > 0) || mu_b_ == 0) return 0.0;
    const double pc = std::max(p, r_.p_min);
    const double gd = std::abs(gammadot);
    if (gd * r_.eta_max <= mu_b_ * pc) return r_.eta_max;
    return mu_b_ * pc / gd;
  }
  double friction(double I) const override { return mu_of_I(r_, I); }
  double packing_fraction(double I) const override { return law_.phi(I); }
  double packing_fraction_derivative(double I) const override { return law_.slope(I); }
  bool compressible() const override { return true; }
  double inertial_number(double gammadot, double p) const override {
    return silo::continuum::inertial_number(r_, gammadot, p);
  }
  nlohmann::json parameters() const override {
    nlohmann::json j = detail::compressible_parameters(name(), r_, law_);
    j["bulk_friction"] = mu_b_;
    j["bulk_friction_bound"] = 2.0 * (1.0 - (r_.barker_gray ? 0.0 : r_.mu_s));
    return j;
  }

 private:
  Rheology r_;
  DilatancyLaw law_;
  double mu_b_;
};

std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

}  // namespace

namespace detail {

std::unique_ptr<RheologyModel> make_phi_of_I(const Case& c) {
  const RheologySpec& s = c.rheology;
  const std::string& f = c.source_path;
  const Rheology shear = checked_rheology(c);
  // Well-posedness (docs/physics.md 11.2). (1) Compressibility: Phi strictly decreasing, so that
  // the pressure depends on phi through I = Phi^-1(phi). With phi_min = phi_max the model is the
  // incompressible mu(I), ill posed for I outside its window (about 0.014 < I < 1.8 for the
  // literature parameters; Barker et al. 2015).
  const DilatancyLaw law = checked_dilatancy_law(
      c, "the dilatancy slope must be negative for compressibility to regularise mu(I) (Heyman et al. 2017)");
  // (2) Heyman et al. (2017) in 2D: well posed when the bulk friction mu_b > 2 (1 - mu) at every
  // mu the law takes: mu >= mu_s for the Jop law, mu -> 0 as I -> 0 with the Barker-Gray branch.
  const double mu_low = s.regularisation == "barker_gray" ? 0.0 : s.mu_s;
  const double bound = 2.0 * (1.0 - mu_low);
  if (!(s.bulk_friction > bound))
    throw CaseError(f, "rheology.bulk_friction",
                    "must exceed 2 (1 - min mu) = " + num(bound) +
                        " (min mu = " + num(mu_low) +
                        "; Heyman et al. 2017, well-posedness of compressible mu(I) in 2D)");
  return std::make_unique<PhiOfIModel>(shear, law, s.bulk_friction);
}

}  // namespace detail

}  // namespace silo::continuum
