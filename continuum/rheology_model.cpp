// make_rheology_model: `rheology.model` -> one of the model files, and the Barker et al. (2015)
// well-posedness measure of incompressible mu(I) that the compressible model's docs refer to.
#include "continuum/rheology_model.hpp"

#include "compare/case/case_file.hpp"

namespace silo::continuum {

std::unique_ptr<RheologyModel> make_rheology_model(const Case& c, double bulk_density) {
  const std::string& m = c.rheology.model;
  if (m == "mu_of_I") return detail::make_mu_of_I(c, bulk_density);
  if (m == "mu_of_I_phi_of_I") return detail::make_phi_of_I(c);
  if (m == "mu_of_I_dilatancy") return detail::make_mu_of_I_dilatancy(c);
  if (m == "nonlocal") return detail::make_nonlocal(c, bulk_density);
  throw CaseError(c.source_path, "rheology.model", "unknown model \"" + m + "\" (allowed: " + rheology_model_list() + ")");
}

double barker_ill_posedness(double mu, double I_dmu_dI) {
  const double nu = I_dmu_dI / mu;
  const double q = 1.0 - 0.5 * nu;
  return 4.0 * nu * nu - 4.0 * nu + mu * mu * q * q;
}

}  // namespace silo::continuum
