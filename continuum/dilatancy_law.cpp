// The compressible models' shared Phi(I) checks and parameters (dilatancy_law.hpp).
#include "continuum/dilatancy_law.hpp"

#include <sstream>

#include "compare/case/case_file.hpp"
#include "continuum/rheology.hpp"

namespace silo::continuum::detail {

DilatancyLaw checked_dilatancy_law(const Case& c, const std::string& why) {
  const RheologySpec& s = c.rheology;
  const std::string& f = c.source_path;
  if (!(s.phi_max > 0 && s.phi_max <= 1)) throw CaseError(f, "rheology.phi_max", "must be in (0, 1]");
  if (!(s.phi_min > 0 && s.phi_min <= 1)) throw CaseError(f, "rheology.phi_min", "must be in (0, 1]");
  if (!(s.I_phi > 0)) throw CaseError(f, "rheology.I_phi", "must be > 0");
  if (!(s.phi_min < s.phi_max)) {
    std::ostringstream m;
    m << "must be below rheology.phi_max (" << s.phi_max << "): " << why;
    throw CaseError(f, "rheology.phi_min", m.str());
  }
  return DilatancyLaw{s.phi_max, s.phi_min, s.I_phi};
}

nlohmann::json compressible_parameters(const std::string& model, const Rheology& r, const DilatancyLaw& law) {
  return {{"model", model},
          {"mu_s", r.mu_s},
          {"mu_2", r.mu_2},
          {"I0", r.I0},
          {"eta_min", r.eta_min},
          {"eta_max", r.eta_max},
          {"p_min", r.p_min},
          {"regularisation", r.barker_gray ? "barker_gray" : "clamp"},
          {"phi_max", law.phi_max},
          {"phi_min", law.phi_min},
          {"I_phi", law.I_phi},
          {"dilatancy_slope_at_0", law.slope(0.0)}};
}

}  // namespace silo::continuum::detail
