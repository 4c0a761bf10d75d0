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

// The transition height in column i of the gradient magnitude g (see the header's rule).
double column_transition(const FieldGrid& grid, const std::vector<double>& g, std::size_t i,
                         double critical, double y_max) {
  bool have_above = false;
  double g_above = 0, y_above = 0;
  for (std::size_t j = grid.ny; j-- > 0;) {
    const double y = grid.y_centre(j);
    const double gj = g[grid.index(i, j)];
    if (y > y_max || !std::isfinite(gj)) continue;
    if (have_above && g_above < critical && gj >= critical) {
      return y_above + (critical - g_above) * (y - y_above) / (gj - g_above);
    }
    have_above = true;
    g_above = gj;
    y_above = y;
  }
  return kNaN;
}

}  // namespace

TransitionPoint find_transition_point(const FieldSet& fs, double orifice_width, double critical,
                                      double y_max) {
  const FieldGrid& grid = fs.grid;
  std::vector<double> g =
      fs.has("dvy_dy") ? fs.at("dvy_dy").value : partial_y(grid, fs.at("vy").value);
  if (g.size() != grid.size()) throw std::invalid_argument("find_transition_point: wrong field size");
  for (double& v : g) v = std::abs(v);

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
