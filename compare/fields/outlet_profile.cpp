#include "compare/fields/outlet_profile.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "compare/fields/transition_point.hpp"
#include "compare/stats/block_average.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The values of `of` in the outlet row's columns; NaN for an absent (empty) stderr.
std::vector<double> cells(const FieldGrid& g, const std::vector<double>& of,
                          const std::vector<std::size_t>& columns, std::size_t row) {
  if (of.empty()) return std::vector<double>(columns.size(), kNaN);
  if (of.size() != g.size()) throw std::invalid_argument("outlet_profile: a field does not fit the grid");
  std::vector<double> out;
  for (std::size_t i : columns) out.push_back(of[g.index(i, row)]);
  return out;
}

std::string text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

OutletProfile outlet_profile(const FieldSet& fs, double orifice, double uniform_phi,
                             const std::string& uniform_phi_source) {
  const FieldGrid& g = fs.grid;
  const std::size_t row = outlet_row(g);
  OutletProfile p;
  p.y = g.y_centre(row);
  p.dx = g.dx;
  std::vector<std::size_t> columns;
  for (std::size_t i = 0; i < g.nx; ++i)
    if (std::fabs(g.x_centre(i)) < 0.5 * orifice) {
      columns.push_back(i);
      p.x.push_back(g.x_centre(i));
    }
  const Field& vy = fs.at("vy");
  p.v_y = cells(g, vy.value, columns, row);
  p.v_y_stderr = cells(g, vy.stderr_value, columns, row);
  if (fs.has("phi")) {
    const Field& phi = fs.at("phi");
    p.phi = cells(g, phi.value, columns, row);
    p.phi_stderr = cells(g, phi.stderr_value, columns, row);
    p.phi_source = "the field phi";
  } else {
    p.phi.assign(columns.size(), uniform_phi);
    p.phi_stderr.assign(columns.size(), kNaN);
    p.phi_source = uniform_phi_source;
  }
  for (std::size_t k = 0; k < columns.size(); ++k) p.flux_density.push_back(p.phi[k] * p.v_y[k]);
  p.flux_density_stderr.assign(columns.size(), kNaN);
  return p;
}

void attach_flux_density_errors(OutletProfile& p, const std::vector<OutletProfile>& replicas) {
  std::vector<double> v;
  for (std::size_t k = 0; k < p.flux_density.size(); ++k) {
    v.clear();
    for (const OutletProfile& r : replicas)
      if (k < r.flux_density.size() && std::isfinite(r.flux_density[k])) v.push_back(r.flux_density[k]);
    p.flux_density_stderr[k] = v.size() >= 2 ? mean_across_runs(v).std_error : kNaN;
  }
}

OutletIntegrals outlet_integrals(const OutletProfile& p) {
  OutletIntegrals q;
  q.columns = p.x.size();
  q.width = static_cast<double>(q.columns) * p.dx;
  if (q.columns == 0) return q;
  double flux = 0, vel = 0;
  for (std::size_t k = 0; k < q.columns; ++k) {
    flux += p.flux_density[k] * p.dx;  // NaN propagates: a column without data leaves Q undefined
    vel += p.v_y[k] * p.dx;
  }
  q.flux = flux;
  q.velocity_integral = vel;
  q.phi_flux_weighted = vel != 0 ? flux / vel : kNaN;
  q.v_y_mean = vel / q.width;
  return q;
}

NamedTable outlet_table(const OutletProfile& p, bool errors) {
  if (!errors)
    return {"outlet", {"x", "phi", "v_y", "flux_density"}, {"d", "1", "sqrt(g d)", "rho sqrt(g d)"},
            {p.x, p.phi, p.v_y, p.flux_density}};
  return {"outlet",
          {"x", "phi", "phi_stderr", "v_y", "v_y_stderr", "flux_density", "flux_density_stderr"},
          {"d", "1", "1", "sqrt(g d)", "sqrt(g d)", "rho sqrt(g d)", "rho sqrt(g d)"},
          {p.x, p.phi, p.phi_stderr, p.v_y, p.v_y_stderr, p.flux_density, p.flux_density_stderr}};
}

nlohmann::json outlet_summary(const OutletProfile& p, const OutletIntegrals& q, const OutletErrors* e) {
  nlohmann::json j;
  const auto put = [&](const char* key, double v, double err) {
    j[key] = number_or_null(v);
    if (e != nullptr) j[std::string(key) + "_stderr"] = number_or_null(err);
  };
  put("flux", q.flux, e ? e->flux : kNaN);
  put("velocity_integral", q.velocity_integral, e ? e->velocity_integral : kNaN);
  put("phi_flux_weighted", q.phi_flux_weighted, e ? e->phi_flux_weighted : kNaN);
  put("v_y_mean", q.v_y_mean, e ? e->v_y_mean : kNaN);
  j["units"] = {{"flux", "rho g^1/2 d^3/2"}, {"velocity_integral", "d sqrt(g d)"}, {"phi_flux_weighted", "1"},
                {"v_y_mean", "sqrt(g d)"}};
  j["columns"] = q.columns;
  j["width"] = q.width;
  j["y"] = p.y;
  j["phi_source"] = p.phi_source;
  j["profile"] = "/profiles/outlet of fields.h5";
  j["definition"] = kOutletDefinition;
  return j;
}

std::vector<NullReason> outlet_null_reasons(const OutletProfile& p, const OutletIntegrals& q,
                                            const std::string& prefix) {
  std::vector<NullReason> r;
  std::string why;
  if (q.columns == 0) {
    why = "no grid column has its centre over the orifice (|x| < D/2): the silo is closed or the orifice is "
          "narrower than a cell";
  } else {
    for (std::size_t k = 0; k < q.columns && why.empty(); ++k) {
      if (!std::isfinite(p.v_y[k]))
        why = "the outlet row (y = " + text(p.y) + " d) has no v_y at x = " + text(p.x[k]) + " d (no data there)";
      else if (!std::isfinite(p.phi[k]))
        why = "the outlet row (y = " + text(p.y) + " d) has no packing fraction at x = " + text(p.x[k]) +
              " d (" + (p.phi_source.empty() ? std::string("no phi field") : p.phi_source) + ")";
    }
  }
  if (!why.empty()) {
    for (const char* k : {"flux", "velocity_integral", "phi_flux_weighted", "v_y_mean"})
      r.push_back({prefix + k, why});
  } else if (!std::isfinite(q.phi_flux_weighted)) {
    r.push_back({prefix + "phi_flux_weighted", "nothing flows through the outlet row (sum v_y dx = 0)"});
  }
  return r;
}

}  // namespace silo
