// Phi(I) through the mu(I) fit; why that is the same fit is in the header.
#include "compare/calibration/dilatancy_fit.hpp"

namespace silo {

double dilatancy_phi(double I, double phi_max, double phi_min, double I_phi) {
  return mu_of_I(I, phi_max, phi_min, I_phi);  // phi_max + (phi_min - phi_max) I / (I_phi + I)
}

DilatancyFit fit_dilatancy(std::span<const double> I, std::span<const double> phi, std::span<const double> sigma) {
  const MuOfIFit f = fit_mu_of_I(I, phi, sigma);
  return {f.mu_s, f.mu_2, f.I0, f.I_min, f.I_max, f.status};
}

}  // namespace silo
