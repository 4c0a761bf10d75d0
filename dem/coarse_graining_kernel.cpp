#include "dem/coarse_graining_kernel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace silo::dem {
namespace {

// 8-point Gauss-Legendre on [-1, 1]: nodes +-x_k, weights w_k (exact for polynomials of degree 15).
constexpr std::array<double, 4> kGLx{0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                     0.9602898564975363};
constexpr std::array<double, 4> kGLw{0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                     0.1012285362903763};

// int_u^v W(|a + s r|) ds, a = p - r_c.
double line_integral(const CgKernel& k, double ax, double ay, double rx, double ry, double u, double v) {
  if (!(v > u)) return 0;
  const double half = 0.5 * (v - u), mid = 0.5 * (u + v);
  double sum = 0;
  for (std::size_t n = 0; n < kGLx.size(); ++n)
    for (const double sgn : {-1.0, 1.0}) {
      const double s = mid + sgn * half * kGLx[n];
      const double x = ax + s * rx, y = ay + s * ry;
      sum += kGLw[n] * k.value(std::sqrt(x * x + y * y));  // not hypot: 5x slower, and no overflow here
    }
  return half * sum;
}

// Index range [lo, hi] of the cells whose centres lie within (centre - reach, centre + reach)
// along one axis; empty (lo > hi) when none does.
void centre_range(double a, double b, double origin, double h, std::size_t n, long& lo, long& hi) {
  lo = std::max(0L, static_cast<long>(std::ceil((a - origin) / h - 0.5)));
  hi = std::min(static_cast<long>(n) - 1, static_cast<long>(std::floor((b - origin) / h - 0.5)));
}

void add_kernel_branch(CoarseSums& sums, const CgKernel& k, double px, double py, double qx,
                       double qy, double fx, double fy) {
  const FieldGrid& g = sums.grid;
  const double rx = qx - px, ry = qy - py, c = k.cutoff();
  if (rx == 0 && ry == 0) return;  // no branch, no virial
  long i0, i1, j0, j1;
  centre_range(std::min(px, qx) - c, std::max(px, qx) + c, g.x0, g.dx, g.nx, i0, i1);
  centre_range(std::min(py, qy) - c, std::max(py, qy) + c, g.y0, g.dy, g.ny, j0, j1);
  for (long j = j0; j <= j1; ++j) {
    for (long i = i0; i <= i1; ++i) {
      const std::size_t cell = g.index(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
      const double psi = branch_weight(k, g.x_centre(static_cast<std::size_t>(i)),
                                       g.y_centre(static_cast<std::size_t>(j)), px, py, qx, qy);
      if (psi == 0) continue;
      sums.at(kConXX, cell) += psi * fx * rx;
      sums.at(kConXY, cell) += psi * fx * ry;
      sums.at(kConYX, cell) += psi * fy * rx;
      sums.at(kConYY, cell) += psi * fy * ry;
    }
  }
}

}  // namespace

double branch_weight(const CgKernel& k, double cx, double cy, double px, double py, double qx,
                     double qy) {
  // |a + s r|^2 < c^2 on the interval (s_-, s_+) around the closest approach s_0 = -a.r / r.r.
  const double ax = px - cx, ay = py - cy, rx = qx - px, ry = qy - py, c = k.cutoff();
  const double rr = rx * rx + ry * ry, b = ax * rx + ay * ry;
  if (rr == 0) return k.value(std::hypot(ax, ay));
  const double disc = b * b - rr * (ax * ax + ay * ay - c * c);
  if (disc <= 0) return 0;
  const double root = std::sqrt(disc);
  const double lo = std::max(0.0, (-b - root) / rr), hi = std::min(1.0, (-b + root) / rr);
  if (!(hi > lo)) return 0;
  const double s0 = std::clamp(-b / rr, lo, hi);
  return line_integral(k, ax, ay, rx, ry, lo, s0) + line_integral(k, ax, ay, rx, ry, s0, hi);
}

void accumulate_kernel_snapshot(const SiloSystem& s, const CgKernel& k, CoarseSums& sums) {
  if (sums.layout != SumsLayout::kernel)
    throw std::invalid_argument("accumulate_kernel_snapshot: the sums were made for Heaviside cells");
  const Particles& p = s.particles();
  const FieldGrid& g = sums.grid;
  const double c = k.cutoff();
  for (std::size_t n = 0; n < p.size(); ++n) {
    const double x = p.x[n], y = p.y[n], m = p.mass[n], vx = p.vx[n], vy = p.vy[n];
    long i0, i1, j0, j1;
    centre_range(x - c, x + c, g.x0, g.dx, g.nx, i0, i1);
    centre_range(y - c, y + c, g.y0, g.dy, g.ny, j0, j1);
    for (long j = j0; j <= j1; ++j) {
      const double sy = g.y_centre(static_cast<std::size_t>(j)) - y;
      for (long i = i0; i <= i1; ++i) {
        const double sx = g.x_centre(static_cast<std::size_t>(i)) - x;
        const double r2 = sx * sx + sy * sy;
        if (r2 >= c * c) continue;
        const double r = std::sqrt(r2);
        const std::size_t cell = g.index(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
        const double mw = m * k.value(r);
        const double mg = m * k.derivative_over_r(r);  // m grad W = mg (sx, sy)
        sums.at(kMass, cell) += mw;
        sums.at(kArea, cell) += mw;  // rho = 1: a grain's mass equals its area
        sums.at(kMomX, cell) += mw * vx;
        sums.at(kMomY, cell) += mw * vy;
        sums.at(kKinXX, cell) += mw * vx * vx;
        sums.at(kKinXY, cell) += mw * vx * vy;
        sums.at(kKinYY, cell) += mw * vy * vy;
        sums.at(kDMassDx, cell) += mg * sx;
        sums.at(kDMassDy, cell) += mg * sy;
        sums.at(kDMomXDx, cell) += mg * sx * vx;
        sums.at(kDMomXDy, cell) += mg * sy * vx;
        sums.at(kDMomYDx, cell) += mg * sx * vy;
        sums.at(kDMomYDy, cell) += mg * sy * vy;
      }
    }
  }
  for (const PairContactRecord& pc : s.pair_contacts())
    add_kernel_branch(sums, k, p.x[pc.j], p.y[pc.j], p.x[pc.i], p.y[pc.i], pc.fx, pc.fy);
  for (const WallContactRecord& wc : s.wall_contacts())
    add_kernel_branch(sums, k, wc.px, wc.py, p.x[wc.i], p.y[wc.i], wc.fx, wc.fy);
  accumulate_wall_records(s, sums);
}

void add_kernel_velocity_gradient(const CoarseSums& sums, FieldSet& fs) {
  const std::size_t n = sums.grid.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Component {
    const char* name;
    std::size_t mom, dmom, dmass;
    const char* description;
  };
  for (const Component& comp : {Component{"dvx_dx", kMomX, kDMomXDx, kDMassDx, "d v_x / d x"},
                                 Component{"dvx_dy", kMomX, kDMomXDy, kDMassDy, "d v_x / d y"},
                                 Component{"dvy_dx", kMomY, kDMomYDx, kDMassDx, "d v_y / d x"},
                                 Component{"dvy_dy", kMomY, kDMomYDy, kDMassDy, "d v_y / d y"}}) {
    Field& f = fs.fields[comp.name];
    f.unit = "sqrt(g/d)";
    f.description = std::string(comp.description) +
                    ", from the kernel's derivative: (d p / d x - V d rho / d x) / rho";
    f.value.assign(n, nan);
    f.stderr_value.clear();
    for (std::size_t cell = 0; cell < n; ++cell) {
      const double mass = sums.at(kMass, cell);
      if (!(mass > 0)) continue;
      // The snapshot count divides numerator and denominator alike.
      const double v = sums.at(comp.mom, cell) / mass;
      f.value[cell] = (sums.at(comp.dmom, cell) - v * sums.at(comp.dmass, cell)) / mass;
    }
  }
}

}  // namespace silo::dem
