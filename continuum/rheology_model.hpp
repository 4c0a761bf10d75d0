// The rheology interface of the continuum solvers: what a model must tell the grid loops at one
// point. One model per file behind this interface, chosen by `[rheology] model = ...`
// (docs/physics.md section 11, docs/continuum-numerics.md section 10):
//   mu_of_I           local incompressible mu(I) (rheology_mu_of_I.cpp; Jop, Forterre & Pouliquen 2006)
//   mu_of_I_phi_of_I  compressible mu(I) with a dilatancy law Phi(I) (rheology_phi_of_I.cpp)
//   mu_of_I_dilatancy compressible mu(I) whose phi relaxes to Phi(I) by a dilatancy rate law
//                     (rheology_dilatancy.cpp; Roux & Radjai 1998, Pailha & Pouliquen 2009); the
//                     phi field comes from continuum/dilatancy_transport.hpp
//   nonlocal          nonlocal granular fluidity (rheology_nonlocal.cpp; Kamrin & Koval 2012,
//                     Henann & Kamrin 2013); the fluidity field comes from continuum/fluidity.hpp
// Units: d = 1, grain areal density rho = 1, g = 1; stress rho g d, shear rate sqrt(g/d),
// viscosity rho d sqrt(g d), fluidity 1 / sqrt(d/g).
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"

namespace silo::continuum {

// Boundary condition of the fluidity at the open boundaries (the top and the orifice); walls always
// have zero normal gradient (docs/continuum-numerics.md section 10).
enum class FluidityBoundary {
  neumann,  // dg/dn = 0 (no fluidity flux), key value "neumann"
  local,    // g = g_loc(mu, p) of the adjacent cell on the boundary face, key value "local"
};

// The nonlocal model's fluidity law (Kamrin & Koval 2012): the fluidity g = gammadot / mu obeys
//   g - xi(mu)^2 lap g = g_loc(mu, p).
// Only nonlocal models provide one (RheologyModel::fluidity_law).
class FluidityLaw {
 public:
  virtual ~FluidityLaw() = default;
  // g_loc(mu, p) >= 0 [1/sqrt(d/g)]: the local law's gammadot / mu at stress ratio mu and pressure p
  // (0 for mu <= mu_s or p <= 0).
  virtual double local_fluidity(double mu, double p) const = 0;
  // The cooperativity length xi(mu) > 0 [d], capped (finite at mu = mu_s).
  virtual double cooperativity_length(double mu) const = 0;
  // The condition at the top and the orifice (`rheology.fluidity_boundary`).
  virtual FluidityBoundary boundary() const = 0;
};

class RheologyModel {
 public:
  virtual ~RheologyModel() = default;

  // The `rheology.model` value and a one-line description with the references.
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;

  // Effective viscosity eta = tau / gammadot at shear rate gammadot = sqrt(2 D':D') and total
  // pressure p, regularised to [eta_min, eta_max]. `fluidity` is the nonlocal model's g at this
  // point (the solver passes NaN to local models, which ignore it).
  virtual double viscosity(double gammadot, double p, double fluidity) const = 0;

  // Bulk viscosity zeta: the isotropic stress is -p + zeta div u. Zero for the incompressible
  // models; the compressible model's zeta = mu_b p / gammadot (Heyman et al. 2017), needed for
  // its well-posedness.
  virtual double bulk_viscosity(double gammadot, double p) const {
    (void)gammadot;
    (void)p;
    return 0.0;
  }

  // The local friction law mu(I) (the nonlocal model's g_loc is built on it; figures draw it).
  virtual double friction(double I) const = 0;

  // The packing fraction phi at inertial number I: the bulk density is rho phi. Incompressible
  // models return their constant bulk density.
  virtual double packing_fraction(double I) const = 0;
  // d phi / d I (0 for the incompressible models).
  virtual double packing_fraction_derivative(double I) const {
    (void)I;
    return 0.0;
  }

  virtual bool compressible() const { return false; }
  // K of the dilatancy rate law div u = K gammadot (phi - Phi(I)) (mu_of_I_dilatancy): phi is then a
  // field transported with the grains and relaxed towards Phi(I) (dilatancy_transport.hpp), not
  // Phi(I) itself. 0 (the default) for the models whose phi is packing_fraction(I).
  virtual double dilatancy_rate() const { return 0.0; }
  virtual bool nonlocal() const { return false; }
  // The fluidity law of a nonlocal model; nullptr for local models.
  virtual const FluidityLaw* fluidity_law() const { return nullptr; }

  // I = gammadot d / sqrt(max(p, p_min) / rho), +inf for p <= 0 (unconfined).
  virtual double inertial_number(double gammadot, double p) const = 0;

  // Parameters as written to continuum/summary.json ("rheology").
  virtual nlohmann::json parameters() const = 0;
};

// The model the case names, with its parameters checked. Throws silo::CaseError naming the key
// (rheology.model for an unknown name) for a value outside the model's range or its
// well-posedness conditions. `bulk_density` is the incompressible models' rho_b / rho.
std::unique_ptr<RheologyModel> make_rheology_model(const Case& c, double bulk_density);

// Barker et al. (2015, JFM 779) criterion for incompressible mu(I) in 2D, with nu = I mu'(I) / mu(I):
// ill posed where 4 nu^2 - 4 nu + mu^2 (1 - nu/2)^2 > 0 (nu = 0, the Coulomb limit I -> 0, is ill
// posed). Returns that left-hand side: negative = well posed. For (0.32, 0.60, 0.40) it is negative
// only for 0.0137 < I < 1.816.
double barker_ill_posedness(double mu, double I_dmu_dI);

struct Rheology;  // continuum/rheology.hpp

namespace detail {
// The pointwise mu(I) law of the case (rheology.cpp's make_rheology), its failures as CaseError
// naming rheology.regularisation or rheology.barker_gray_alpha. Shared by the three models.
Rheology checked_rheology(const Case& c);
// One factory per model file (rheology_mu_of_I.cpp, rheology_phi_of_I.cpp, rheology_nonlocal.cpp);
// make_rheology_model dispatches on rheology.model. Each throws CaseError naming its key.
std::unique_ptr<RheologyModel> make_mu_of_I(const Case& c, double bulk_density);
std::unique_ptr<RheologyModel> make_phi_of_I(const Case& c);
std::unique_ptr<RheologyModel> make_mu_of_I_dilatancy(const Case& c);
std::unique_ptr<RheologyModel> make_nonlocal(const Case& c, double bulk_density);
}  // namespace detail

}  // namespace silo::continuum
