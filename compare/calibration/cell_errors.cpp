// Linear error propagation for mu and gammadot; the formulas are in the header.
#include "compare/calibration/cell_errors.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The weights of one derivative at a cell: up to two samples (index, weight). The same choice of
// stencil as derived_fields.cpp's difference(), which these weights reproduce exactly.
struct Stencil {
  std::array<std::size_t, 2> index{};
  std::array<double, 2> weight{};
  bool defined = false;
};

Stencil stencil(const std::vector<double>& f, std::size_t k, std::size_t pos, std::size_t n,
                std::size_t stride, double h) {
  Stencil s;
  if (!std::isfinite(f[k])) return s;
  const bool has_lo = pos > 0 && std::isfinite(f[k - stride]);
  const bool has_hi = pos + 1 < n && std::isfinite(f[k + stride]);
  if (has_lo && has_hi) s = {{k + stride, k - stride}, {0.5 / h, -0.5 / h}, true};
  else if (has_hi) s = {{k + stride, k}, {1 / h, -1 / h}, true};
  else if (has_lo) s = {{k, k - stride}, {1 / h, -1 / h}, true};
  return s;
}

double apply(const Stencil& s, const std::vector<double>& f) {
  return s.weight[0] * f[s.index[0]] + s.weight[1] * f[s.index[1]];
}

// sum over the samples of (coefficient * stderr)^2 for the combination cx * (x stencil) + cy * (y
// stencil) of one velocity component; the centre may appear in both stencils, so the coefficients
// are summed per sample before squaring.
double combined_variance(const Stencil& sx, const Stencil& sy, double cx, double cy,
                         const std::vector<double>& se) {
  std::array<std::size_t, 4> idx{sx.index[0], sx.index[1], sy.index[0], sy.index[1]};
  std::array<double, 4> coef{cx * sx.weight[0], cx * sx.weight[1], cy * sy.weight[0], cy * sy.weight[1]};
  for (std::size_t a = 0; a < 4; ++a)
    for (std::size_t b = a + 1; b < 4; ++b)
      if (coef[b] != 0 && idx[b] == idx[a]) {
        coef[a] += coef[b];
        coef[b] = 0;
      }
  double v = 0;
  for (std::size_t a = 0; a < 4; ++a)
    if (coef[a] != 0) v += coef[a] * coef[a] * se[idx[a]] * se[idx[a]];
  return v;
}

}  // namespace

double mu_stderr(double sxx, double sxy, double syy, double exx, double exy, double eyy) {
  const double a = 0.5 * (sxx - syy), P = 0.5 * (sxx + syy);
  const double tau = std::hypot(a, sxy), mu = tau / P;
  if (!(tau > 0)) return kNaN;
  const double gxx = (a / tau - mu) / (2 * P), gyy = (-a / tau - mu) / (2 * P), gxy = sxy / (tau * P);
  return std::sqrt(gxx * gxx * exx * exx + gyy * gyy * eyy * eyy + gxy * gxy * exy * exy);
}

std::vector<double> shear_rate_stderr(const FieldSet& fs) {
  const Field &fvx = fs.at("vx"), &fvy = fs.at("vy");
  const FieldGrid& g = fs.grid;
  if (fvx.stderr_value.size() != g.size() || fvy.stderr_value.size() != g.size())
    throw std::invalid_argument("shear_rate_stderr: vx and vy need stderr fields (vx_stderr, vy_stderr)");
  const auto &vx = fvx.value, &vy = fvy.value;
  const auto &evx = fvx.stderr_value, &evy = fvy.stderr_value;
  std::vector<double> out(g.size(), kNaN);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const Stencil xx = stencil(vx, k, i, g.nx, 1, g.dx), xy = stencil(vx, k, j, g.ny, g.nx, g.dy);
      const Stencil yx = stencil(vy, k, i, g.nx, 1, g.dx), yy = stencil(vy, k, j, g.ny, g.nx, g.dy);
      if (!(xx.defined && xy.defined && yx.defined && yy.defined)) continue;
      const double a = 0.5 * (apply(xx, vx) - apply(yy, vy)), b = 0.5 * (apply(xy, vx) + apply(yx, vy));
      const double r = std::hypot(a, b);
      double var = 0;
      if (r > 0) {
        const double c = a / r, s = b / r;
        var = combined_variance(xx, xy, c, s, evx) + combined_variance(yx, yy, s, -c, evy);
      } else {  // direction average: E[c^2] = E[s^2] = 1/2, E[c s] = 0
        var = 0.5 * (combined_variance(xx, xy, 1, 0, evx) + combined_variance(xx, xy, 0, 1, evx) +
                     combined_variance(yx, yy, 1, 0, evy) + combined_variance(yx, yy, 0, 1, evy));
      }
      out[k] = std::sqrt(var);  // NaN when a sample's stderr is NaN
    }
  return out;
}

}  // namespace silo
