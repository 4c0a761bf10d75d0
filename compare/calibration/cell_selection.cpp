// The cell quantities and the selection of a calibration; the rules are in the header.
#include "compare/calibration/cell_selection.hpp"

#include <cmath>
#include <limits>

#include "compare/calibration/cell_errors.hpp"
#include "compare/case/case_file.hpp"
#include "compare/fields/derived_fields.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double at(const std::vector<double>& v, std::size_t k) { return k < v.size() ? v[k] : kNaN; }

void require(const FieldSet& fs, const std::string& source, const std::string& name, const std::string& why) {
  if (!fs.has(name)) throw CaseError(source, "fields/" + name, "is missing (" + why + ")");
}

}  // namespace

CellFields derive_cell_fields(const FieldSet& fields, const std::string& source,
                              const FlowingCellOptions& o, bool need_velocity_stderr) {
  for (const char* name : {"vx", "vy", "sigma_xx", "sigma_xy", "sigma_yy"})
    require(fields, source, name, "needed for mu and I");
  if (!fields.has("phi") && !fields.has("density"))
    throw CaseError(source, "fields/phi", "is missing, and so is fields/density (the packing selection needs one)");
  if (need_velocity_stderr)
    for (const char* name : {"vx", "vy"})
      if (fields.at(name).stderr_value.size() != fields.grid.size())
        throw CaseError(source, "fields/" + std::string(name) + "_stderr",
                        "is missing (the shear-rate significance needs the velocity's standard error)");
  FieldSet fs = fields;
  add_derived_fields(fs);  // pressure, shear_rate, inertial_number, mu_effective by one definition
  CellFields c;
  c.source = source;
  c.grid = fs.grid;
  const FieldGrid& g = fs.grid;
  const std::size_t n = g.size();
  c.I = fs.at("inertial_number").value;
  c.mu = fs.at("mu_effective").value;
  c.P = fs.at("pressure").value;
  c.gammadot = fs.at("shear_rate").value;
  const Field& packing = fs.has("phi") ? fs.at("phi") : fs.at("density");
  c.phi = packing.value;
  c.phi_se.assign(n, kNaN);
  for (std::size_t k = 0; k < n; ++k) c.phi_se[k] = at(packing.stderr_value, k);
  const bool velocity_se = fs.at("vx").stderr_value.size() == n && fs.at("vy").stderr_value.size() == n;
  c.gammadot_se = velocity_se ? shear_rate_stderr(fs) : std::vector<double>(n, kNaN);
  const Field &sxx = fs.at("sigma_xx"), &sxy = fs.at("sigma_xy"), &syy = fs.at("sigma_yy");
  c.mu_se.assign(n, kNaN);
  c.P_se.assign(n, kNaN);
  c.candidate.assign(n, 0);
  c.flowing.assign(n, 0);
  const double x_lo = g.x0, x_hi = g.x0 + static_cast<double>(g.nx) * g.dx, y_lo = g.y0;
  const double k_sig = o.min_shear_significance;
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const double exx = at(sxx.stderr_value, k), exy = at(sxy.stderr_value, k), eyy = at(syy.stderr_value, k);
      c.mu_se[k] = mu_stderr(sxx.value[k], sxy.value[k], syy.value[k], exx, exy, eyy);
      c.P_se[k] = 0.5 * std::hypot(exx, eyy);  // P = (sigma_xx + sigma_yy) / 2
      const double x = g.x_centre(i), y = g.y_centre(j);
      const CalibrationOptions& b = o.base;
      if (x - x_lo < b.wall_margin || x_hi - x < b.wall_margin || y - y_lo < b.wall_margin) continue;
      if (!(c.phi[k] > b.min_phi) || !(c.P[k] > b.min_pressure)) continue;
      if (!(std::isfinite(c.I[k]) && c.I[k] >= b.min_I && c.I[k] <= b.max_I)) continue;
      if (!(std::isfinite(c.mu[k]) && c.mu[k] > 0)) continue;
      c.candidate[k] = 1;
      ++c.candidates;
      if (std::isfinite(k_sig) && std::isfinite(c.gammadot_se[k]) && c.gammadot[k] > k_sig * c.gammadot_se[k]) {
        c.flowing[k] = 1;
        ++c.flowing_cells;
      }
    }
  return c;
}

}  // namespace silo
