// mu_of_I_dilatancy: compressible mu(I) whose packing fraction relaxes towards the critical-state
// Phi(I) of continuum/dilatancy_law.hpp by the dilatancy rate law (docs/physics.md 11.4)
//   div u = K gammadot (phi - Phi(I)),        D phi / Dt = -phi div u,
// the form of Roux & Radjai (1998) and Pailha & Pouliquen (2009): a packing denser than the
// critical state dilates when sheared, a looser one compacts, at a rate set by the shear rate, so
// phi reaches Phi(I) after a shear strain of about 1 / (K phi). K -> infinity is mu_of_I_phi_of_I's
// phi = Phi(I). The shear stress is mu_of_I's (rheology.cpp, regularisation included); the
// isotropic stress is -p alone (no bulk viscosity: the rate law, not a bulk stress, sets div u).
// The steady solver transports phi (continuum/dilatancy_transport.hpp); docs/continuum-numerics.md
// section 12 says why this converges where phi = Phi(I) does not.
#include <cmath>

#include "compare/case/case_file.hpp"
#include "continuum/dilatancy_law.hpp"
#include "continuum/rheology.hpp"
#include "continuum/rheology_model.hpp"

namespace silo::continuum {

namespace {

class DilatancyRateModel final : public RheologyModel {
 public:
  DilatancyRateModel(const Rheology& r, const DilatancyLaw& law, double K) : r_(r), law_(law), K_(K) {}

  std::string name() const override { return "mu_of_I_dilatancy"; }
  std::string description() const override {
    return "compressible mu(I) with the dilatancy rate law div u = K gammadot (phi - Phi(I)) (Roux & Radjai "
           "1998; Pailha & Pouliquen 2009), Phi(I) = phi_max - (phi_max - phi_min) I / (I_phi + I)";
  }
  double viscosity(double gammadot, double p, double /*fluidity*/) const override {
    return eta_eff(r_, gammadot, p);
  }
  double friction(double I) const override { return mu_of_I(r_, I); }
  // The critical state the field relaxes to (the solver's target; the field itself is transported).
  double packing_fraction(double I) const override { return law_.phi(I); }
  double packing_fraction_derivative(double I) const override { return law_.slope(I); }
  bool compressible() const override { return true; }
  double dilatancy_rate() const override { return K_; }
  double inertial_number(double gammadot, double p) const override {
    return silo::continuum::inertial_number(r_, gammadot, p);
  }
  nlohmann::json parameters() const override {
    nlohmann::json j = detail::compressible_parameters(name(), r_, law_);
    j["dilatancy_K"] = K_;
    return j;
  }

 private:
  Rheology r_;
  DilatancyLaw law_;
  double K_;
};

}  // namespace

namespace detail {

std::unique_ptr<RheologyModel> make_mu_of_I_dilatancy(const Case& c) {
  const Rheology shear = checked_rheology(c);
  // Phi strictly decreasing: the critical state dilates with I.
  const DilatancyLaw law = checked_dilatancy_law(c, "Phi(I) must decrease with I");
  const double K = c.rheology.dilatancy_K;
  if (!(K > 0 && std::isfinite(K))) throw CaseError(c.source_path, "rheology.dilatancy_K", "must be a finite number > 0");
  return std::make_unique<DilatancyRateModel>(shear, law, K);
}

}  // namespace detail

}  // namespace silo::continuum
