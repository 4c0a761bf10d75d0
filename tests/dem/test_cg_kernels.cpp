// The smooth coarse-graining kernels (physics.md section 6.1, dem/cg_kernel*.{hpp,cpp},
// dem/coarse_graining_kernel.{hpp,cpp}) against closed forms: normalisation, derivative, mass,
// momentum and virial balances, uniform and sheared lattices, a compressed lattice and one
// contact's line integral.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dem/cg_kernel.hpp"
#include "dem/cg_kernel_gaussian.hpp"
#include "dem/cg_kernel_lucy.hpp"
#include "dem/coarse_graining_kernel.hpp"
#include "dem_test_support.hpp"

namespace silo::dem {
namespace {

using testing::GrainInit;
using testing::make_grains;

struct NamedKernel {
  std::string name;
  std::shared_ptr<const CgKernel> k;
};

// The defaults of the case keys and a narrower/wider variant of each.
std::vector<NamedKernel> kernels() {
  return {{"lucy c=1.5", std::make_shared<LucyKernel>(1.5)},
          {"lucy c=1", std::make_shared<LucyKernel>(1.0)},
          {"gaussian sigma=0.5 n=3", std::make_shared<GaussianKernel>(0.5, 3.0)},
          {"gaussian sigma=0.35 n=2.5", std::make_shared<GaussianKernel>(0.35, 2.5)}};
}

// Adaptive Simpson to an absolute tolerance: an independent reference for the kernel's
// Gauss-Legendre line integrals (it refines where the integrand has a kink, e.g. the cutoff).
double adaptive_simpson(const std::function<double(double)>& f, double a, double b, double tol,
                        int depth = 40) {
  const double m = 0.5 * (a + b), fa = f(a), fb = f(b), fm = f(m);
  std::function<double(double, double, double, double, double, double, double, int)> rec =
      [&](double lo, double hi, double flo, double fmid, double fhi, double whole, double eps,
          int d) -> double {
    const double mid = 0.5 * (lo + hi), l = 0.5 * (lo + mid), r = 0.5 * (mid + hi);
    const double fl = f(l), fr = f(r);
    const double left = (mid - lo) / 6 * (flo + 4 * fl + fmid), right = (hi - mid) / 6 * (fmid + 4 * fr + fhi);
    if (d <= 0 || std::fabs(left + right - whole) <= 15 * eps)
      return left + right + (left + right - whole) / 15;
    return rec(lo, mid, flo, fl, fmid, left, eps / 2, d - 1) + rec(mid, hi, fmid, fr, fhi, right, eps / 2, d - 1);
  };
  return rec(a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), tol, depth);
}

TEST(CgKernels, IntegrateToOne) {
  for (const auto& [name, k] : kernels()) {
    // Radially, 2 pi int_0^c W r dr: the integrand is smooth on [0, c] (a polynomial for Lucy),
    // so adaptive Simpson at 1e-14 is exact to round-off.
    const double c = k->cutoff();
    const double radial = adaptive_simpson([&](double r) { return 2 * std::numbers::pi * r * k->value(r); }, 0, c, 1e-15);
    EXPECT_NEAR(radial, 1.0, 1e-12) << name;
    // On a Cartesian grid (the midpoint rule of the 2D integral, with no radial formula): its
    // error is the aliasing sum of the kernel's Fourier transform at 2 pi / h, dominated by the
    // kernels' least smooth points: the Gaussian's kink at the cutoff (~ (h/c)^2.5), Lucy's
    // r^3 term at the origin (~ (h/c)^5). At h = c / 200 both are below 1e-6 (measured 4e-8).
    const double h = c / 200;
    double sum = 0;
    for (int j = -200; j < 200; ++j)
      for (int i = -200; i < 200; ++i) sum += k->value(std::hypot((i + 0.5) * h, (j + 0.5) * h));
    EXPECT_NEAR(sum * h * h, 1.0, 1e-6) << name;
    EXPECT_EQ(k->value(c), 0.0) << name;
    EXPECT_EQ(k->value(1.01 * c), 0.0) << name;
    EXPECT_GT(k->value(0), 0.0) << name;
  }
}

TEST(CgKernels, DerivativeMatchesFiniteDifferences) {
  for (const auto& [name, k] : kernels()) {
    const double c = k->cutoff(), h = 1e-6 * c;
    // Central differences: truncation h^2 W''' / 6 ~ 1e-12 W(0) / c^3, round-off eps W / h ~
    // 1e-10 W(0) / c: the tolerance 1e-8 W(0) / c is 100 times the larger one.
    const double scale = k->value(0) / c;
    for (int n = 1; n < 200; ++n) {
      const double r = c * n / 200.0;
      const double fd = (k->value(r + h) - k->value(r - h)) / (2 * h);
      EXPECT_NEAR(k->derivative_over_r(r) * r, fd, 1e-8 * scale) << name << " r = " << r;
    }
    EXPECT_TRUE(std::isfinite(k->derivative_over_r(0))) << name;
    EXPECT_EQ(k->derivative_over_r(c), 0.0) << name;
  }
}

Case box_case(double width, double height) { return testing::lattice_box_case(width, height); }

// A box of grains without contacts (diameter 0.2, spaced >= 0.25), random velocities.
std::vector<GrainInit> random_gas(int n, double width, double height, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-width / 2 + 0.2, width / 2 - 0.2), uy(0.2, height - 0.2),
      uv(-2, 2);
  std::vector<GrainInit> g;
  while (static_cast<int>(g.size()) < n) {
    const double x = ux(rng), y = uy(rng);
    bool free = true;
    for (const auto& o : g) free = free && std::hypot(o.x - x, o.y - y) > 0.25;
    if (free) g.push_back({x, y, 0.2, uv(rng), uv(rng)});
  }
  return g;
}

// A grid of spacing h whose cells cover the box [-W/2, W/2] x [0, H] widened by `margin`.
FieldGrid covering_grid(double width, double height, double margin, double h) {
  FieldGrid g;
  g.x0 = -width / 2 - margin;
  g.y0 = -margin;
  g.dx = g.dy = h;
  g.nx = static_cast<std::size_t>(std::ceil((width + 2 * margin) / h));
  g.ny = static_cast<std::size_t>(std::ceil((height + 2 * margin) / h));
  return g;
}

// The largest error of the midpoint rule of one kernel on a grid of spacing h, over offsets of
// the kernel's centre against the grid: the quadrature error of any grid integral of the fields.
double grid_sum_error(const CgKernel& k, double h) {
  const int n = static_cast<int>(std::ceil(k.cutoff() / h)) + 1;
  double worst = 0;
  for (double ox : {0.0, 0.13, 0.5, 0.77})
    for (double oy : {0.0, 0.31, 0.5}) {
      double sum = 0;
      for (int j = -n; j <= n; ++j)
        for (int i = -n; i <= n; ++i) sum += k.value(std::hypot((i + ox) * h, (j + oy) * h));
      worst = std::max(worst, std::fabs(sum * h * h - 1));
    }
  return worst;
}

double grid_integral(const CoarseSums& sums, std::size_t ch) {
  double sum = 0;
  for (std::size_t cell = 0; cell < sums.grid.size(); ++cell) sum += sums.at(ch, cell);
  return sum * sums.grid.dx * sums.grid.dy;
}

TEST(KernelCoarseGraining, MassAndMomentumIntegralsAreTheTotals) {
  // int rho dA = sum m_i and int p dA = sum m_i v_i over a grid enclosing every grain's support:
  // each grain contributes its mass times the kernel's grid sum, so the balance holds to the
  // kernel's midpoint-rule error (grid_sum_error, ~1e-6 at h = 0.05) times the largest |m v|.
  const double W = 8, H = 6;
  const Case c = box_case(W, H);
  SiloSystem s(c, make_grains(random_gas(300, W, H, 5)), 1);
  s.set_gravity(0, 0);
  const Particles& p = s.particles();
  double mass = 0, px = 0, py = 0, abs_p = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mass += p.mass[i];
    px += p.mass[i] * p.vx[i];
    py += p.mass[i] * p.vy[i];
    abs_p += p.mass[i] * std::hypot(p.vx[i], p.vy[i]);
  }
  for (const auto& [name, k] : kernels()) {
    const double h = 0.05;
    CoarseSums sums(covering_grid(W, H, k->cutoff() + h, h), SumsLayout::kernel);
    accumulate_kernel_snapshot(s, *k, sums);
    const double e = grid_sum_error(*k, h);
    EXPECT_LT(e, 1e-4) << name;
    std::printf("%s: midpoint error of the kernel at h = %g: %.2g\n", name.c_str(), h, e);
    EXPECT_NEAR(grid_integral(sums, kMass), mass, e * mass + 1e-13 * mass) << name;
    EXPECT_NEAR(grid_integral(sums, kArea), mass, e * mass + 1e-13 * mass) << name;
    EXPECT_NEAR(grid_integral(sums, kMomX), px, e * abs_p + 1e-13 * abs_p) << name;
    EXPECT_NEAR(grid_integral(sums, kMomY), py, e * abs_p + 1e-13 * abs_p) << name;
  }
}

TEST(KernelCoarseGraining, GradientChannelsAreTheDerivativeOfTheFields) {
  // The accumulated sum m grad W at each cell centre against central differences of the
  // accumulated sum m W on two grids shifted by +-h: h^2 W''' truncation and eps W / h round-off,
  // both below 1e-7 of the largest density gradient at h = 1e-5.
  const double W = 6, H = 5;
  const Case c = box_case(W, H);
  SiloSystem s(c, make_grains(random_gas(150, W, H, 9)), 1);
  for (const auto& [name, k] : kernels()) {
    const FieldGrid g = covering_grid(W, H, 0.5, 0.37);
    const double h = 1e-5;
    auto sums_at = [&](double sx, double sy) {
      FieldGrid shifted = g;
      shifted.x0 += sx;
      shifted.y0 += sy;
      CoarseSums sums(shifted, SumsLayout::kernel);
      accumulate_kernel_snapshot(s, *k, sums);
      return sums;
    };
    const CoarseSums centre = sums_at(0, 0), xp = sums_at(h, 0), xm = sums_at(-h, 0),
                     yp = sums_at(0, h), ym = sums_at(0, -h);
    double scale = 0;
    for (std::size_t cell = 0; cell < g.size(); ++cell)
      scale = std::max({scale, std::fabs(centre.at(kDMassDx, cell)), std::fabs(centre.at(kDMomXDy, cell))});
    ASSERT_GT(scale, 0) << name;
    for (std::size_t cell = 0; cell < g.size(); ++cell) {
      EXPECT_NEAR(centre.at(kDMassDx, cell), (xp.at(kMass, cell) - xm.at(kMass, cell)) / (2 * h), 1e-7 * scale);
      EXPECT_NEAR(centre.at(kDMassDy, cell), (yp.at(kMass, cell) - ym.at(kMass, cell)) / (2 * h), 1e-7 * scale);
      EXPECT_NEAR(centre.at(kDMomXDy, cell), (yp.at(kMomX, cell) - ym.at(kMomX, cell)) / (2 * h), 1e-7 * scale);
      EXPECT_NEAR(centre.at(kDMomYDx, cell), (xp.at(kMomY, cell) - xm.at(kMomY, cell)) / (2 * h), 1e-7 * scale);
    }
  }
}

// A square lattice of spacing a with grain centres at (-W/2 + a/2 + i a, a/2 + j a), velocities
// from v(x, y); on the unit grid of the case (w = 1) every cell centre is a centre of symmetry
// of the lattice (midway between lattice rows and columns, a = 1/4).
std::vector<GrainInit> lattice(double width, double height, double a, double diameter,
                               const std::function<std::pair<double, double>(double, double)>& v) {
  std::vector<GrainInit> g;
  for (double y = a / 2; y < height; y += a)
    for (double x = -width / 2 + a / 2; x < width / 2; x += a) {
      const auto [vx, vy] = v(x, y);
      g.push_back({x, y, diameter, vx, vy});
    }
  return g;
}

// Closed forms of an infinite lattice of spacing a sampled at a centre of symmetry r_c (offsets
// (i + 1/2) a): the density a^-2 a^2 sum W -> S0 = a^2 sum W, and the shear response
// S2 = -a^2 sum s_y^2 W'(s)/s (both 1 for the continuum, by Poisson summation up to the kernel's
// Fourier transform at the reciprocal lattice vectors 2 pi / a (m, n)).
struct LatticeSums {
  double S0 = 0, S2 = 0;
};
LatticeSums lattice_sums(const CgKernel& k, double a) {
  LatticeSums out;
  const int n = static_cast<int>(std::ceil(k.cutoff() / a)) + 1;
  for (int j = -n; j < n; ++j)
    for (int i = -n; i < n; ++i) {
      const double sx = (i + 0.5) * a, sy = (j + 0.5) * a, r = std::hypot(sx, sy);
      out.S0 += a * a * k.value(r);
      out.S2 -= a * a * sy * sy * k.derivative_over_r(r);
    }
  return out;
}

TEST(KernelCoarseGraining, UniformVelocityHasZeroGradientWhereverThereAreGrains) {
  // V = p / rho = U exactly, and by the product rule (grad p - U grad rho) / rho = 0: to round-off
  // also at the lattice's edges, where grad rho is large (tolerance: 1e-12 of |U| |grad rho| /
  // rho, the cancellation's scale, in cells whose density is above 1e-6 of the bulk's).
  const double W = 8, H = 6, a = 0.125, Ux = 0.7, Uy = -1.3;
  Case c = box_case(W, H);
  SiloSystem s(c, make_grains(lattice(W, H, a, 0.1, [&](double, double) { return std::pair{Ux, Uy}; })), 1);
  for (const auto& [name, k] : kernels()) {
    CoarseSums sums(covering_grid(W, H, 0, 1.0), SumsLayout::kernel);
    accumulate_kernel_snapshot(s, *k, sums);
    const FieldSet f = fields_from_sums(sums);
    const double bulk = disk_mass(0.1) / (a * a);
    std::size_t tested = 0;
    for (std::size_t cell = 0; cell < sums.grid.size(); ++cell) {
      const double rho = f.at("density").value[cell];
      if (!(rho > 1e-6 * bulk)) continue;
      ++tested;
      const double grad = std::hypot(sums.at(kDMassDx, cell), sums.at(kDMassDy, cell)) / sums.at(kMass, cell);
      const double tol = 1e-12 * (std::hypot(Ux, Uy) * grad + 1);
      EXPECT_NEAR(f.at("vx").value[cell], Ux, 1e-13) << name;
      EXPECT_NEAR(f.at("vy").value[cell], Uy, 1e-13) << name;
      for (const char* g : {"dvx_dx", "dvx_dy", "dvy_dx", "dvy_dy", "shear_rate"})
        EXPECT_NEAR(f.at(g).value[cell], 0.0, tol) << name << " " << g << " cell " << cell;
      // A moving lattice has no velocity fluctuations: zero kinetic stress (round-off of
      // <m v v> - rho V V, ~1e-16 of rho U^2).
      EXPECT_NEAR(f.at("sigma_k_yy").value[cell], 0.0, 1e-13 * rho * Uy * Uy) << name;
    }
    EXPECT_EQ(tested, sums.grid.size()) << name;  // the lattice fills the box
  }
}

TEST(KernelCoarseGraining, LinearShearGivesTheShearRate) {
  // v_x = gamma y on the lattice: at a centre of symmetry V_x = gamma y_c exactly, and
  //   dV_x/dy = (d p_x/dy - V_x d rho/dy) / rho = gamma S2 / S0
  // (lattice_sums) to round-off. S2 / S0 is 1 up to the lattice's aliasing error, set by the
  // smoothness of s_y^2 W'(s)/s: Lucy's vanishes with its derivative at the cutoff (4e-5 at
  // a = c/12, 4e-4 at c/8), the shifted Gaussian's jumps there (W'(c) != 0), which decays only as
  // (a/c)^1.5 (2.3e-3 at a = c/12, 7e-3 at c/7): tolerance 1e-2, while a derivative off by a factor
  // or a sign is off by O(1). A disordered packing averages the aliasing out.
  // Interior cells only: the sums need the lattice on every side within the cutoff.
  const double W = 10, H = 8, a = 0.125, gamma = 0.8;
  Case c = box_case(W, H);
  SiloSystem s(c, make_grains(lattice(W, H, a, 0.1, [&](double, double y) { return std::pair{gamma * y, 0.0}; })), 1);
  for (const auto& [name, k] : kernels()) {
    const LatticeSums ls = lattice_sums(*k, a);
    std::printf("%s: lattice a = %g: S0 - 1 = %.2g, S2 - 1 = %.2g\n", name.c_str(), a, ls.S0 - 1, ls.S2 - 1);
    EXPECT_NEAR(ls.S0, 1.0, 1e-3) << name;
    EXPECT_NEAR(ls.S2, 1.0, 1e-2) << name;
    CoarseSums sums(covering_grid(W, H, 0, 1.0), SumsLayout::kernel);
    accumulate_kernel_snapshot(s, *k, sums);
    const FieldSet f = fields_from_sums(sums);
    const FieldGrid& g = f.grid;
    const double edge = k->cutoff() + a;
    std::size_t tested = 0;
    for (std::size_t j = 0; j < g.ny; ++j)
      for (std::size_t i = 0; i < g.nx; ++i) {
        const double x = g.x_centre(i), y = g.y_centre(j);
        if (std::fabs(x) > W / 2 - edge || y < edge || y > H - edge) continue;
        ++tested;
        const std::size_t cell = g.index(i, j);
        EXPECT_NEAR(f.at("vx").value[cell], gamma * y, 1e-12) << name;
        EXPECT_NEAR(f.at("vy").value[cell], 0.0, 1e-14) << name;
        EXPECT_NEAR(f.at("dvx_dy").value[cell], gamma * ls.S2 / ls.S0, 1e-11) << name;
        EXPECT_NEAR(f.at("dvx_dy").value[cell], gamma, 1e-2 * gamma) << name;
        EXPECT_NEAR(f.at("dvx_dx").value[cell], 0.0, 1e-11) << name;
        EXPECT_NEAR(f.at("dvy_dx").value[cell], 0.0, 1e-14) << name;
        EXPECT_NEAR(f.at("dvy_dy").value[cell], 0.0, 1e-14) << name;
        // The derived fields use the kernel's gradient, not differences of the cells.
        EXPECT_NEAR(f.at("shear_rate").value[cell], gamma * ls.S2 / ls.S0, 1e-11) << name;
      }
    EXPECT_GT(tested, 10u) << name;
  }
}

TEST(KernelCoarseGraining, OneContactsStressIsItsForceTimesTheBranchLineIntegral) {
  // Two overlapping grains at an angle, no gravity: the recorded force f and branch r give
  // sigma^c(r_c) = f (x) r psi(r_c) at every cell centre, psi the kernel's line integral along the
  // branch, here against adaptive Simpson (1e-13): the Gauss-Legendre quadrature's error, below
  // 1e-6 of the peak psi (measured: Gaussian 1e-11, Lucy 2e-7, limited by its r^3 term, which is
  // nearly |t - t0|^3 along a branch passing close to r_c; 1e-7 of a contact's stress). Its
  // integral over a grid enclosing the branch's support is the contact's virial f (x) r (to the
  // kernel's midpoint-rule error), and the total stress is symmetric.
  const double W = 8, H = 6;
  Case c = box_case(W, H);
  const double angle = 0.6, dist = 0.999;
  SiloSystem s(c, make_grains({{0.1, 3.0, 1.0}, {0.1 + dist * std::cos(angle), 3.0 + dist * std::sin(angle), 1.0}}), 1);
  s.set_gravity(0, 0);
  s.advance_and_record(c.dem.dt);
  ASSERT_EQ(s.pair_contacts().size(), 1u);
  ASSERT_TRUE(s.wall_contacts().empty());
  const auto& pc = s.pair_contacts().front();
  const Particles& p = s.particles();
  const double px = p.x[pc.j], py = p.y[pc.j], qx = p.x[pc.i], qy = p.y[pc.i];
  const double rx = qx - px, ry = qy - py;
  for (const auto& [name, k] : kernels()) {
    const double h = 0.05;
    CoarseSums sums(covering_grid(W, H, 0, h), SumsLayout::kernel);
    accumulate_kernel_snapshot(s, *k, sums);
    const FieldGrid& g = sums.grid;
    double worst = 0, peak = 0;
    // The largest psi: about W(0), the kernel's peak (the branch is shorter than the support).
    const double peak_psi = k->value(0);
    for (std::size_t j = 0; j < g.ny; j += 3)
      for (std::size_t i = 0; i < g.nx; i += 3) {
        const double cx = g.x_centre(i), cy = g.y_centre(j);
        const double psi = adaptive_simpson(
            [&](double t) { return k->value(std::hypot(px + t * rx - cx, py + t * ry - cy)); }, 0, 1, 1e-13);
        const std::size_t cell = g.index(i, j);
        peak = std::max(peak, psi);
        worst = std::max(worst, std::fabs(branch_weight(*k, cx, cy, px, py, qx, qy) - psi));
        EXPECT_NEAR(sums.at(kConXY, cell), pc.fx * ry * psi, 1e-6 * std::fabs(pc.fx * ry) * peak_psi);
        EXPECT_NEAR(sums.at(kConYY, cell), pc.fy * ry * psi, 1e-6 * std::fabs(pc.fy * ry) * peak_psi);
      }
    EXPECT_LT(worst, 1e-6 * peak) << name << ": the line quadrature's error";
    std::printf("%s: line quadrature error %.2g of the peak psi\n", name.c_str(), worst / peak);
    const double e = grid_sum_error(*k, h);
    EXPECT_NEAR(grid_integral(sums, kConXX), pc.fx * rx, (e + 1e-6) * std::fabs(pc.fx * rx)) << name;
    EXPECT_NEAR(grid_integral(sums, kConXY), pc.fx * ry, (e + 1e-6) * std::fabs(pc.fx * ry)) << name;
    EXPECT_NEAR(grid_integral(sums, kConYX), pc.fy * rx, (e + 1e-6) * std::fabs(pc.fy * rx)) << name;
    EXPECT_NEAR(grid_integral(sums, kConYY), pc.fy * ry, (e + 1e-6) * std::fabs(pc.fy * ry)) << name;
  }
}

TEST(KernelCoarseGraining, CompressedLatticeGivesTheIsotropicVirialStress) {
  // Grains of diameter a (1 + eps) on a square lattice of spacing a = 1/8 filling a closed box:
  // every interior contact carries the same f, so the virial stress is sigma_xx = sigma_yy =
  // f a / a^2 = f / a, sigma_xy = 0. Sampled at the unit grid's centres (centres of symmetry of
  // the lattice), a smooth kernel gives that to the lattice's aliasing error, <= |S0 - 1| < 1e-3
  // (the branch line integral only smooths further); sigma_xy = 0 by symmetry, to round-off.
  const double W = 10, H = 8, a = 0.125, eps = 1e-3;
  Case c = box_case(W, H);
  SiloSystem s(c, make_grains(lattice(W, H, a, a * (1 + eps), [](double, double) { return std::pair{0.0, 0.0}; })), 1);
  s.set_gravity(0, 0);
  s.advance_and_record(c.dem.dt);
  const Particles& p = s.particles();
  // The interior contacts' force (all equal after one step from rest: to 1e-9).
  double f = 0;
  for (const auto& pc : s.pair_contacts())
    if (std::fabs(p.x[pc.i]) < W / 2 - 1 && p.y[pc.i] > 1 && p.y[pc.i] < H - 1) f = std::hypot(pc.fx, pc.fy);
  ASSERT_GT(f, 0);
  for (const auto& pc : s.pair_contacts())
    if (std::fabs(p.x[pc.i]) < W / 2 - 1 && p.y[pc.i] > 1 && p.y[pc.i] < H - 1) {
      ASSERT_NEAR(std::hypot(pc.fx, pc.fy), f, 1e-9 * f);
    }
  for (const auto& [name, k] : kernels()) {
    CoarseSums sums(covering_grid(W, H, 0, 1.0), SumsLayout::kernel);
    accumulate_kernel_snapshot(s, *k, sums);
    const FieldSet fs = fields_from_sums(sums);
    const FieldGrid& g = fs.grid;
    const double edge = k->cutoff() + 2 * a;
    std::size_t tested = 0;
    for (std::size_t j = 0; j < g.ny; ++j)
      for (std::size_t i = 0; i < g.nx; ++i) {
        if (std::fabs(g.x_centre(i)) > W / 2 - edge || g.y_centre(j) < edge || g.y_centre(j) > H - edge) continue;
        ++tested;
        const std::size_t cell = g.index(i, j);
        EXPECT_NEAR(fs.at("sigma_c_xx").value[cell] / (f / a), 1.0, 1e-3) << name;
        EXPECT_NEAR(fs.at("sigma_c_yy").value[cell] / (f / a), 1.0, 1e-3) << name;
        EXPECT_NEAR(fs.at("sigma_c_xy").value[cell] / (f / a), 0.0, 1e-10) << name;
        EXPECT_NEAR(fs.at("phi").value[cell] / (std::numbers::pi * a * a * (1 + eps) * (1 + eps) / 4 / (a * a)), 1.0, 1e-3)
            << name;
      }
    EXPECT_GT(tested, 5u) << name;
  }
}

TEST(KernelCoarseGraining, SumsOfDifferentLayoutsDoNotMix) {
  CoarseSums heaviside(covering_grid(4, 4, 0, 1)), kernel(covering_grid(4, 4, 0, 1), SumsLayout::kernel);
  EXPECT_EQ(kernel.cells.size(), kKernelChannels * kernel.grid.size());
  EXPECT_THROW(heaviside.add(kernel), std::invalid_argument);
  const Case c = box_case(4, 4);
  SiloSystem s(c, make_grains({{0, 2, 1}}), 1);
  EXPECT_THROW(accumulate_snapshot(s, kernel), std::invalid_argument);
  EXPECT_THROW(accumulate_kernel_snapshot(s, LucyKernel(1), heaviside), std::invalid_argument);
}

}  // namespace
}  // namespace silo::dem
