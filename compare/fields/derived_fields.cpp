#include "compare/fields/derived_fields.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace silo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Derivative along one axis: n cells per line, `stride` between neighbours, spacing h.
double difference(const std::vector<double>& f, std::size_t k, std::size_t pos, std::size_t n,
                  std::size_t stride, double h) {
  const double centre = f[k];
  if (!std::isfinite(centre)) return kNaN;
  const bool has_lo = pos > 0 && std::isfinite(f[k - stride]);
  const bool has_hi = pos + 1 < n && std::isfinite(f[k + stride]);
  if (has_lo && has_hi) return (f[k + stride] - f[k - stride]) / (2 * h);
  if (has_hi) return (f[k + stride] - centre) / h;
  if (has_lo) return (centre - f[k - stride]) / h;
  return kNaN;
}

void check_size(const FieldGrid& grid, const std::vector<double>& f) {
  if (f.size() != grid.size()) {
    throw std::invalid_argument("derived fields: a field has " + std::to_string(f.size()) +
                                " values, the grid " + std::to_string(grid.size()) + " cells");
  }
}

struct Overlap {
  std::size_t index;  // source cell along this axis
  double length;      // overlap with the target cell [d]
};

// For each target cell [t0 + k dt, t0 + (k+1) dt] the source cells [s0 + i ds, ...) it overlaps.
std::vector<std::vector<Overlap>> overlaps_1d(double s0, double ds, std::size_t ns, double t0,
                                              double dt, std::size_t nt) {
  const double sliver = 1e-9 * std::min(ds, dt);
  std::vector<std::vector<Overlap>> out(nt);
  for (std::size_t k = 0; k < nt; ++k) {
    const double a = t0 + static_cast<double>(k) * dt;
    const double b = t0 + static_cast<double>(k + 1) * dt;
    // Candidate source cells, widened by one on each side against round-off in the division.
    const double n = static_cast<double>(ns);
    const auto lo = static_cast<std::size_t>(std::clamp(std::floor((a - s0) / ds) - 1, 0.0, n));
    const auto hi = static_cast<std::size_t>(std::clamp(std::ceil((b - s0) / ds) + 1, 0.0, n));
    for (std::size_t i = lo; i < hi; ++i) {
      const double len = std::min(b, s0 + static_cast<double>(i + 1) * ds) -
                         std::max(a, s0 + static_cast<double>(i) * ds);
      if (len > sliver) out[k].push_back({i, len});
    }
  }
  return out;
}

}  // namespace

std::vector<double> partial_x(const FieldGrid& grid, const std::vector<double>& f) {
  check_size(grid, f);
  std::vector<double> out(grid.size());
  for (std::size_t j = 0; j < grid.ny; ++j) {
    for (std::size_t i = 0; i < grid.nx; ++i) {
      out[grid.index(i, j)] = difference(f, grid.index(i, j), i, grid.nx, 1, grid.dx);
    }
  }
  return out;
}

std::vector<double> partial_y(const FieldGrid& grid, const std::vector<double>& f) {
  check_size(grid, f);
  std::vector<double> out(grid.size());
  for (std::size_t j = 0; j < grid.ny; ++j) {
    for (std::size_t i = 0; i < grid.nx; ++i) {
      out[grid.index(i, j)] = difference(f, grid.index(i, j), j, grid.ny, grid.nx, grid.dy);
    }
  }
  return out;
}

bool has_velocity_gradient_fields(const FieldSet& fs) {
  return fs.has("dvx_dx") && fs.has("dvx_dy") && fs.has("dvy_dx") && fs.has("dvy_dy");
}

VelocityGradient velocity_gradient(const FieldSet& fs) {
  if (has_velocity_gradient_fields(fs))
    return {fs.at("dvx_dx").value, fs.at("dvx_dy").value, fs.at("dvy_dx").value, fs.at("dvy_dy").value};
  const auto& vx = fs.at("vx").value;
  const auto& vy = fs.at("vy").value;
  return {partial_x(fs.grid, vx), partial_y(fs.grid, vx), partial_x(fs.grid, vy),
          partial_y(fs.grid, vy)};
}

StrainRate strain_rate(const VelocityGradient& grad) {
  const std::size_t n = grad.dvx_dx.size();
  StrainRate d{std::vector<double>(n), std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t k = 0; k < n; ++k) {
    d.xx[k] = grad.dvx_dx[k];
    d.xy[k] = 0.5 * (grad.dvx_dy[k] + grad.dvy_dx[k]);
    d.yy[k] = grad.dvy_dy[k];
  }
  return d;
}

// G = D - tr(D)/2 I has G_xx = -G_yy = (D_xx - D_yy)/2 and G_xy = D_xy, so
// 2 G:G = 4 (((D_xx - D_yy)/2)^2 + D_xy^2).
double shear_rate(double d_xx, double d_xy, double d_yy) {
  return 2 * std::hypot(0.5 * (d_xx - d_yy), d_xy);
}

double mean_pressure(double sigma_xx, double sigma_yy) { return 0.5 * (sigma_xx + sigma_yy); }

double deviatoric_stress_norm(double sigma_xx, double sigma_xy, double sigma_yy) {
  return std::hypot(0.5 * (sigma_xx - sigma_yy), sigma_xy);
}

double inertial_number(double gammadot, double pressure) {
  if (!(pressure > 0)) return kNaN;  // also NaN for a NaN pressure
  return gammadot / std::sqrt(pressure);
}

double effective_friction(double sigma_xx, double sigma_xy, double sigma_yy) {
  const double p = mean_pressure(sigma_xx, sigma_yy);
  if (!(p > 0)) return kNaN;
  return deviatoric_stress_norm(sigma_xx, sigma_xy, sigma_yy) / p;
}

double granular_fluidity(double shear_rate, double mu) {
  if (!(mu > 0) || !std::isfinite(mu)) return kNaN;
  return shear_rate / mu;
}

std::vector<double> shear_rate(const StrainRate& d) {
  std::vector<double> out(d.xx.size());
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = shear_rate(d.xx[k], d.xy[k], d.yy[k]);
  return out;
}

void add_derived_fields(FieldSet& fs) {
  const std::size_t n = fs.grid.size();
  const bool velocity = fs.has("vx") && fs.has("vy");
  const bool normal = fs.has("sigma_xx") && fs.has("sigma_yy");
  const bool full_stress = normal && fs.has("sigma_xy");

  std::vector<double> gammadot;
  if (velocity) {
    const VelocityGradient grad = velocity_gradient(fs);
    gammadot = shear_rate(strain_rate(grad));
    if (!has_velocity_gradient_fields(fs))  // a kernel's gradient (and its stderr) stays as it is
      fs.fields["dvy_dy"] = Field{"sqrt(g/d)", "d v_y / d y, central differences", grad.dvy_dy, {}};
    fs.fields["shear_rate"] =
        Field{"sqrt(g/d)", "gammadot = sqrt(2 G:G), G the deviator of D = (grad v + grad v^T)/2",
              gammadot, {}};
  }
  if (normal) {
    const auto& sxx = fs.at("sigma_xx").value;
    const auto& syy = fs.at("sigma_yy").value;
    check_size(fs.grid, sxx);
    check_size(fs.grid, syy);
    std::vector<double> p(n);
    for (std::size_t k = 0; k < n; ++k) p[k] = mean_pressure(sxx[k], syy[k]);
    if (velocity) {
      std::vector<double> inertial(n);
      for (std::size_t k = 0; k < n; ++k) inertial[k] = inertial_number(gammadot[k], p[k]);
      fs.fields["inertial_number"] =
          Field{"1", "I = gammadot d / sqrt(P / rho), NaN where P <= 0", std::move(inertial), {}};
    }
    fs.fields["pressure"] = Field{"rho g d", "P = (sigma_xx + sigma_yy) / 2", std::move(p), {}};
  }
  if (full_stress) {
    const auto& sxx = fs.at("sigma_xx").value;
    const auto& sxy = fs.at("sigma_xy").value;
    const auto& syy = fs.at("sigma_yy").value;
    check_size(fs.grid, sxy);
    std::vector<double> mu(n);
    for (std::size_t k = 0; k < n; ++k) mu[k] = effective_friction(sxx[k], sxy[k], syy[k]);
    fs.fields["mu_effective"] =
        Field{"1", "mu = sqrt(((sigma_xx - sigma_yy)/2)^2 + sigma_xy^2) / P, NaN where P <= 0",
              std::move(mu), {}};
  }
  add_gammadot_over_mu(fs);
}

void add_gammadot_over_mu(FieldSet& fs) {
  if (!fs.has("shear_rate") || !fs.has("mu_effective")) return;
  const auto& gd = fs.at("shear_rate").value;
  const auto& mu = fs.at("mu_effective").value;
  check_size(fs.grid, gd);
  check_size(fs.grid, mu);
  std::vector<double> g(gd.size());
  for (std::size_t k = 0; k < g.size(); ++k) g[k] = granular_fluidity(gd[k], mu[k]);
  fs.fields["gammadot_over_mu"] =
      Field{"sqrt(g/d)", "granular fluidity g = gammadot / mu_effective, NaN where mu_effective <= 0", std::move(g), {}};
}

FieldSet resample_to_grid(const FieldSet& source, const FieldGrid& target) {
  const FieldGrid& s = source.grid;
  if (!(s.dx > 0 && s.dy > 0 && target.dx > 0 && target.dy > 0)) {
    throw std::invalid_argument("resample_to_grid: cell sides must be positive");
  }
  const auto ox = overlaps_1d(s.x0, s.dx, s.nx, target.x0, target.dx, target.nx);
  const auto oy = overlaps_1d(s.y0, s.dy, s.ny, target.y0, target.dy, target.ny);

  FieldSet out;
  out.grid = target;
  for (const auto& [name, field] : source.fields) {
    check_size(s, field.value);
    const bool with_err = !field.stderr_value.empty();
    if (with_err) check_size(s, field.stderr_value);
    Field f{field.unit, field.description, std::vector<double>(target.size(), kNaN), {}};
    if (with_err) f.stderr_value.assign(target.size(), kNaN);
    for (std::size_t tj = 0; tj < target.ny; ++tj) {
      for (std::size_t ti = 0; ti < target.nx; ++ti) {
        double weight = 0, sum = 0, err_sum = 0;
        for (const Overlap& y : oy[tj]) {
          for (const Overlap& x : ox[ti]) {
            const std::size_t k = s.index(x.index, y.index);
            const double v = field.value[k];
            if (!std::isfinite(v)) continue;
            const double w = x.length * y.length;
            weight += w;
            sum += w * v;
            if (with_err) err_sum += w * field.stderr_value[k];
          }
        }
        if (weight > 0) {
          f.value[target.index(ti, tj)] = sum / weight;
          if (with_err) f.stderr_value[target.index(ti, tj)] = err_sum / weight;
        }
      }
    }
    out.fields.emplace(name, std::move(f));
  }
  return out;
}

std::size_t column_index(const FieldGrid& grid, double x) {
  const double u = (x - grid.x0) / grid.dx;
  if (!(u >= 0 && u <= static_cast<double>(grid.nx)) || grid.nx == 0) {
    throw std::out_of_range("x = " + std::to_string(x) + " is outside the field grid");
  }
  return std::min(static_cast<std::size_t>(u), grid.nx - 1);
}

std::size_t row_index(const FieldGrid& grid, double y) {
  const double u = (y - grid.y0) / grid.dy;
  if (!(u >= 0 && u <= static_cast<double>(grid.ny)) || grid.ny == 0) {
    throw std::out_of_range("y = " + std::to_string(y) + " is outside the field grid");
  }
  return std::min(static_cast<std::size_t>(u), grid.ny - 1);
}

std::vector<double> column_profile(const FieldSet& fs, const std::string& name, double x) {
  const auto& v = fs.at(name).value;
  check_size(fs.grid, v);
  const std::size_t i = column_index(fs.grid, x);
  std::vector<double> out(fs.grid.ny);
  for (std::size_t j = 0; j < fs.grid.ny; ++j) out[j] = v[fs.grid.index(i, j)];
  return out;
}

std::vector<double> row_profile(const FieldSet& fs, const std::string& name, double y) {
  const auto& v = fs.at(name).value;
  check_size(fs.grid, v);
  const std::size_t j = row_index(fs.grid, y);
  return {v.begin() + static_cast<std::ptrdiff_t>(fs.grid.index(0, j)),
          v.begin() + static_cast<std::ptrdiff_t>(fs.grid.index(0, j) + fs.grid.nx)};
}

}  // namespace silo
