// Phi(I) through the mu(I) fit; why that is the same fit is in the header.
#include "compare/calibration/dilatancy_fit.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace silo {

double dilatancy_phi(double I, double phi_max, double phi_min, double I_phi) {
  return mu_of_I(I, phi_max, phi_min, I_phi);  // phi_max + (phi_min - phi_max) I / (I_phi + I)
}

DilatancyFit fit_dilatancy(std::span<const double> I, std::span<const double> phi, std::span<const double> sigma) {
  const MuOfIFit f = fit_mu_of_I(I, phi, sigma);
  DilatancyFit d{f.mu_s, f.mu_2, f.I0, {}, f.I_min, f.I_max, f.status};
  const double span = d.phi_max.value - d.phi_min.value, Ip = d.I_phi.value;
  d.slope_at_0.value = -span / Ip;
  if (d.status.covariance.size() == 9) {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> C(d.status.covariance.data());
    const Eigen::Vector3d J(-1 / Ip, 1 / Ip, span / (Ip * Ip));  // d slope / d (phi_max, phi_min, I_phi)
    d.slope_at_0.error = std::sqrt(J.dot(C * J));
  }
  return d;
}

}  // namespace silo
