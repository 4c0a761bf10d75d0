#include "compare/fields/silo_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace silo {

namespace {
constexpr double kExclusion = 3.0;    // [d] next to the orifice corners and the side walls
constexpr double kSurfaceBand = 3.0;  // [d] below the fill height, left out of the y_t search
}  // namespace

double mean_base_stress(const FieldGrid& grid, const std::vector<double>& base_profile,
                        const SiloShape& shape) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < grid.nx && i < base_profile.size(); ++i) {
    const double ax = std::fabs(grid.x_centre(i));
    if (ax >= shape.orifice / 2 + kExclusion && ax <= shape.width / 2 - kExclusion &&
        std::isfinite(base_profile[i])) {
      sum += base_profile[i];
      ++n;
    }
  }
  return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

SiloAnalysis analyse_silo(const FieldSet& fs, const std::vector<double>& base_profile,
                          const SiloShape& shape, double critical_gradient) {
  SiloAnalysis a;
  a.transition = find_transition_point(fs, shape.orifice, critical_gradient,
                                       shape.fill_height - kSurfaceBand);
  a.y_t_axis = a.transition.y_t0;
  a.sigma_yy_at_y_t_axis = sample_at_transition_axis(fs, "sigma_yy", a.transition);
  a.vy_at_transition = sample_along_transition(fs, "vy", a.transition);
  a.sigma_yy_at_transition = sample_along_transition(fs, "sigma_yy", a.transition);
  const std::size_t outlet = outlet_row(fs.grid);
  const auto& vy = fs.at("vy").value;
  for (std::size_t col : a.transition.column) a.vy_outlet.push_back(vy[fs.grid.index(col, outlet)]);
  a.sigma_yy_base_mean = mean_base_stress(fs.grid, base_profile, shape);

  const double y_lo = std::isfinite(a.y_t_axis) ? std::max(a.y_t_axis + 5, shape.fill_height / 3)
                                                : shape.fill_height / 3;
  const double y_hi = shape.fill_height - 5;
  if (!fs.has("phi")) {  // the continuum has no packing fraction
    a.phi_bulk = std::numeric_limits<double>::quiet_NaN();
    return a;
  }
  const auto& phi = fs.at("phi").value;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t j = 0; j < fs.grid.ny; ++j) {
    const double y = fs.grid.y_centre(j);
    if (y < y_lo || y > y_hi) continue;
    for (std::size_t i = 0; i < fs.grid.nx; ++i) {
      if (std::fabs(fs.grid.x_centre(i)) > shape.width / 2 - kExclusion) continue;
      const double v = phi[fs.grid.index(i, j)];
      if (std::isfinite(v)) {
        sum += v;
        ++n;
      }
    }
  }
  a.phi_bulk = n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
  return a;
}

SiloAnalysisErrors analysis_errors_from_fields(const FieldSet& fs, const SiloAnalysis& a,
                                               const SiloShape& shape, double critical_gradient) {
  SiloAnalysisErrors e;
  e.y_t_axis = transition_axis_stderr(fs, critical_gradient, shape.fill_height - kSurfaceBand);
  e.sigma_yy_at_y_t_axis = std::numeric_limits<double>::quiet_NaN();
  if (!fs.has("sigma_yy") || !std::isfinite(a.y_t_axis)) return e;
  const Field& s = fs.at("sigma_yy");
  if (s.stderr_value.size() != fs.grid.size()) return e;
  FieldSet se;  // the stderr as a field, to sample it by the same rule
  se.grid = fs.grid;
  se.fields["se"] = Field{s.unit, "", s.stderr_value, {}};
  const double y = a.y_t_axis, h = fs.grid.dy;
  const double slope = (sample_on_axis(fs, "sigma_yy", y + 0.5 * h) - sample_on_axis(fs, "sigma_yy", y - 0.5 * h)) / h;
  e.sigma_yy_at_y_t_axis = std::hypot(sample_on_axis(se, "se", y), slope * e.y_t_axis);
  return e;
}

NamedTable transition_table(const SiloAnalysis& a) {
  return {"transition",
          {"x", "y_t", "v_y_at_y_t", "v_y_outlet", "sigma_yy_at_y_t"},
          {"d", "d", "sqrt(g d)", "sqrt(g d)", "rho g d"},
          {a.transition.x, a.transition.y_t, a.vy_at_transition, a.vy_outlet, a.sigma_yy_at_transition}};
}

}  // namespace silo
