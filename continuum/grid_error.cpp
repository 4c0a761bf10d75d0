#include "continuum/grid_error.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "compare/case/case_file.hpp"
#include "continuum/continuum_run.hpp"

namespace silo::continuum {

namespace {

constexpr const char* kEstimate =
    "abs(q(h) - q(2h)): the plain difference to the grid of twice the cell size (Richardson's "
    "estimate of the error of q(h) for order 1; y_t0 and the stresses near the yield surface "
    "converge at about first order); for m_f, combined in quadrature with the band of Q of a solve accepted "
    "in a limit cycle (continuum/summary.json stall, either grid)";

double number_or_nan(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

// The relative band of Q of a solve accepted in a limit cycle (0 for a converged one).
double stall_band(const nlohmann::json& summary) {
  const auto it = summary.find("stall");
  return it != summary.end() && it->is_object() ? it->value("q_band_relative", 0.0) : 0.0;
}

}  // namespace

Case coarse_grid_case(const Case& c) {
  Case coarse = c;
  coarse.continuum.cell_size = 2 * c.continuum.cell_size;
  coarse.continuum.grid_error = false;
  return coarse;
}

std::string coarse_grid_obstacle(const Case& c) {
  // The grid rules are validate()'s (continuum_run.cpp), applied to the coarse case.
  const Case coarse = coarse_grid_case(c);
  try {
    validate(coarse);
  } catch (const CaseError& e) {
    // what() is "file: key 'K': reason"; keep the key and the reason.
    const std::string w = e.what();
    const auto at = w.find("': ");
    std::ostringstream s;
    s << "no grid of twice continuum.cell_size (" << coarse.continuum.cell_size << "): " << e.key() << " "
      << (at == std::string::npos ? w : w.substr(at + 3));
    return s.str();
  }
  return "";
}

std::optional<Case> starting_case(const Case& c) {
  Case start = coarse_grid_case(c);
  const double q = 2 * start.continuum.cell_size;  // D' / 2 must be a multiple of the 2h cell
  start.silo.orifice = q * std::round(c.silo.orifice / q);
  if (!(start.silo.orifice > 0)) return std::nullopt;
  try {
    validate(start);
  } catch (const CaseError&) {
    return std::nullopt;
  }
  return start;
}

nlohmann::json grid_error_from(const nlohmann::json& fine, const nlohmann::json& coarse) {
  nlohmann::json g;
  g["cell_size_coarse"] = coarse.at("cell_size");
  g["estimate"] = kEstimate;
  g["reason"] = nullptr;
  g["coarse_converged"] = coarse.at("converged");
  g["coarse_wall_seconds"] = coarse.at("wall_seconds");
  g["coarse_steps"] = coarse.at("steps");
  nlohmann::json q = nlohmann::json::object();
  for (const char* key : kComparedQuantities) {
    const double f = number_or_nan(fine, key), c2 = number_or_nan(coarse, key);
    double error = std::abs(f - c2);
    // A solve accepted in a limit cycle (summary "stall") adds its band of Q to the error of m_f.
    if (std::string(key) == "mass_flow_rate")
      error = std::hypot(error, stall_band(fine) * f, stall_band(coarse) * c2);
    q[key] = {{"coarse", num(c2)}, {"difference", num(f - c2)}, {"error", num(error)}};
  }
  g["quantities"] = q;
  return g;
}

nlohmann::json grid_error_unavailable(const std::string& reason) {
  nlohmann::json g;
  g["cell_size_coarse"] = nullptr;
  g["estimate"] = kEstimate;
  g["reason"] = reason;
  nlohmann::json q = nlohmann::json::object();
  for (const char* key : kComparedQuantities)
    q[key] = {{"coarse", nullptr}, {"difference", nullptr}, {"error", nullptr}};
  g["quantities"] = q;
  return g;
}

}  // namespace silo::continuum
