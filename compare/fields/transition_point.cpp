#include "compare/fields/transition_point.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "compare/fields/derived_fields.hpp"

namespace silo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Columns that give the axis value: f(0) = (1 - w) f(left) + w f(right).
struct AxisColumns {
  std::size_t left = 0, right = 0;
  double w = 0;
};

AxisColumns axis_columns(const FieldGrid& g) {
  if (g.nx == 0) throw std::invalid_argument("the field grid has no columns");
  // Position of x = 0 in units of cells, measured from the centre of column 0.
  const double u = (0.0 - g.x_centre(0)) / g.dx;
  const double last = static_cast<double>(g.nx - 1);
  const double nearest = std::round(u);
  if (std::abs(u - nearest) < 1e-9 && nearest >= 0 && nearest <= last) {
    const auto i = static_cast<std::size_t>(nearest);
    return {i, i, 0};
  }
  if (!(u > 0 && u < last)) {
    throw std::invalid_argument("the cell centres of the field grid do not span x = 0");
  }
  const auto i = static_cast<std::size_t>(std::floor(u));
  return {i, i + 1, u - std::floor(u)};
}

double on_axis(const AxisColumns& a, double left, double right) {
  return a.left == a.right ? left : (1 - a.w) * left + a.w * right;
}

// The crossing in column i of the gradient magnitude g (see the header's rule): the top of the
// gradient region that starts at the outlet row, between the cells `below` and `above`.
struct Crossing {
  double y = kNaN;
  std::size_t below = 0, above = 0;  // grid indices of the two cells interpolated between
  double dy = 0;                     // the distance of their centres
};

Crossing column_crossing(const FieldGrid& grid, const std::vector<double>& g, std::size_t i,
                         double critical, double y_max) {
  bool have_below = false;
  double g_below = 0, y_below = 0;
  std::size_t k_below = 0;
  for (std::size_t j = outlet_row(grid); j < grid.ny; ++j) {
    const double y = grid.y_centre(j);
    if (y > y_max) break;
    const std::size_t k = grid.index(i, j);
    const double gj = g[k];
    if (!std::isfinite(gj)) continue;
    if (!have_below && gj < critical) return {};  // no gradient region at the outlet
    if (have_below && g_below >= critical && gj < critical) {
      return {y_below + (critical - g_below) * (y - y_below) / (gj - g_below), k_below, k, y - y_below};
    }
    have_below = true;
    g_below = gj;
    y_below = y;
    k_below = k;
  }
  return {};
}

double column_transition(const FieldGrid& grid, const std::vector<double>& g, std::size_t i,
                         double critical, double y_max) {
  return column_crossing(grid, g, i, critical, y_max).y;
}

std::vector<double> gradient_magnitude(const FieldSet& fs) {
  std::vector<double> g = fs.has("dvy_dy") ? fs.at("dvy_dy").value : partial_y(fs.grid, fs.at("vy").value);
  if (g.size() != fs.grid.size()) throw std::invalid_argument("find_transition_point: wrong field size");
  for (double& v : g) v = std::abs(v);
  return g;
}

}  // namespace

TransitionPoint find_transition_point(const FieldSet& fs, double orifice_width, double critical,
                                      double y_max) {
  const FieldGrid& grid = fs.grid;
  const std::vector<double> g = gradient_magnitude(fs);

  TransitionPoint tp;
  tp.critical = critical;
  for (std::size_t i = 0; i < grid.nx; ++i) {
    const double x = grid.x_centre(i);
    if (std::abs(x) < 0.5 * orifice_width) {
      tp.column.push_back(i);
      tp.x.push_back(x);
      tp.y_t.push_back(column_transition(grid, g, i, critical, y_max));
    }
  }
  const AxisColumns a = axis_columns(grid);
  tp.y_t0 = on_axis(a, column_transition(grid, g, a.left, critical, y_max),
                    column_transition(grid, g, a.right, critical, y_max));
  return tp;
}

double transition_axis_stderr(const FieldSet& fs, double critical, double y_max) {
  if (!fs.has("dvy_dy")) return kNaN;
  const Field& f = fs.at("dvy_dy");
  if (f.stderr_value.size() != fs.grid.size()) return kNaN;
  const std::vector<double> g = gradient_magnitude(fs);
  const auto& se = f.stderr_value;
  // y_t = y_b + dy (c - g_b) / s with s = g_a - g_b: dy_t/dg_b = dy (c - g_a) / s^2 and
  // dy_t/dg_a = -dy (c - g_b) / s^2; the cells' errors are independent (and err(|g|) = err(g)).
  auto column_variance = [&](std::size_t i) {
    const Crossing c = column_crossing(fs.grid, g, i, critical, y_max);
    if (!std::isfinite(c.y)) return kNaN;
    const double gb = g[c.below], ga = g[c.above], s = ga - gb, dy = c.dy;
    const double db = dy * (critical - ga) / (s * s), da = -dy * (critical - gb) / (s * s);
    return db * db * se[c.below] * se[c.below] + da * da * se[c.above] * se[c.above];
  };
  const AxisColumns a = axis_columns(fs.grid);
  if (a.left == a.right) return std::sqrt(column_variance(a.left));
  return std::sqrt((1 - a.w) * (1 - a.w) * column_variance(a.left) + a.w * a.w * column_variance(a.right));
}

double sample_in_column(const FieldSet& fs, const std::string& name, std::size_t column, double y) {
  const FieldGrid& g = fs.grid;
  const auto& v = fs.at(name).value;
  if (column >= g.nx || v.size() != g.size()) {
    throw std::out_of_range("sample_in_column: column or field '" + name + "' does not fit the grid");
  }
  if (!std::isfinite(y)) return kNaN;
  const double top = g.y0 + static_cast<double>(g.ny) * g.dy;
  if (y < g.y0 || y > top) return kNaN;
  // Position in units of cells from the centre of row 0, clamped to the end centres.
  const double u = std::clamp((y - g.y_centre(0)) / g.dy, 0.0, static_cast<double>(g.ny - 1));
  const auto j = std::min(static_cast<std::size_t>(u), g.ny - 1);
  const double w = u - static_cast<double>(j);
  const double lo = v[g.index(column, j)];
  if (w == 0) return lo;
  return (1 - w) * lo + w * v[g.index(column, j + 1)];
}

double sample_on_axis(const FieldSet& fs, const std::string& name, double y) {
  const AxisColumns a = axis_columns(fs.grid);
  return on_axis(a, sample_in_column(fs, name, a.left, y), sample_in_column(fs, name, a.right, y));
}

std::vector<double> sample_along_transition(const FieldSet& fs, const std::string& name,
                                            const TransitionPoint& tp) {
  std::vector<double> out(tp.column.size());
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = sample_in_column(fs, name, tp.column[k], tp.y_t[k]);
  return out;
}

double sample_at_transition_axis(const FieldSet& fs, const std::string& name,
                                 const TransitionPoint& tp) {
  return sample_on_axis(fs, name, tp.y_t0);
}

std::size_t outlet_row(const FieldGrid& grid) {
  // The first row whose lower edge y0 + j dy is >= 0 (with round-off slack).
  const double u = std::ceil((0.0 - grid.y0) / grid.dy - 1e-9);
  const double j = std::max(u, 0.0);
  if (!(j < static_cast<double>(grid.ny))) throw std::invalid_argument("the field grid lies below y = 0");
  return static_cast<std::size_t>(j);
}

double outlet_value(const FieldSet& fs, const std::string& name) {
  const FieldGrid& g = fs.grid;
  const auto& v = fs.at(name).value;
  if (v.size() != g.size()) throw std::invalid_argument("outlet_value: wrong size of field " + name);
  const std::size_t j = outlet_row(g);
  const AxisColumns a = axis_columns(g);
  return on_axis(a, v[g.index(a.left, j)], v[g.index(a.right, j)]);
}

}  // namespace silo
