// The critical-state packing fraction of the compressible models (docs/physics.md 11.2):
//   Phi(I) = phi_max - (phi_max - phi_min) I / (I_phi + I),
// linear at small I, Phi ~ phi_max - a I with a = (phi_max - phi_min) / I_phi (the form da Cruz et
// al. 2005 measured for 2D disks), and bounded by phi_min at large I where a linear law would go
// negative. mu_of_I_phi_of_I sets phi = Phi(I) (rheology_phi_of_I.cpp); mu_of_I_dilatancy relaxes
// phi towards it (rheology_dilatancy.cpp, dilatancy_transport.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

namespace silo {
struct Case;
}

namespace silo::continuum {

struct Rheology;  // continuum/rheology.hpp

struct DilatancyLaw {
  double phi_max = 0.84, phi_min = 0.60, I_phi = 0.8;
  double phi(double I) const {
    if (!(I > 0)) return phi_max;
    if (std::isinf(I)) return phi_min;
    return phi_max - (phi_max - phi_min) * I / (I_phi + I);
  }
  // dPhi/dI = -(phi_max - phi_min) I_phi / (I_phi + I)^2 < 0 for phi_min < phi_max.
  double slope(double I) const {
    if (std::isinf(I)) return 0.0;
    const double s = I_phi + std::max(I, 0.0);
    return -(phi_max - phi_min) * I_phi / (s * s);
  }
};

namespace detail {
// The case's Phi(I) (rheology.phi_max, phi_min, I_phi), each checked, and phi_min < phi_max
// (Phi strictly decreasing); `why` ends the message of that last check. Throws CaseError naming
// the key.
DilatancyLaw checked_dilatancy_law(const Case& c, const std::string& why);
// The keys both compressible models write to summary.json's "rheology": the shear law's and Phi's.
nlohmann::json compressible_parameters(const std::string& model, const Rheology& r, const DilatancyLaw& law);
}  // namespace detail

}  // namespace silo::continuum
