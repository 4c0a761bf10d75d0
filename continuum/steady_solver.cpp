// Steady solver (steady_solver.hpp; docs/continuum-numerics.md section 10).
//
// Unknowns X = (u, v, p) on one DMStag (faces and cells). The steady residual is the transient
// solver's right-hand side at a fixed point, so both solvers solve the same discrete problem:
//   R_u = -(rho_b f_E(u, p) + L(eta(u, p)) u)      f_E = -div(u u) - grad p / rho_b + g (van Leer)
//   R_p = -div u
// Each iteration solves the linearised (Picard) system with a pseudo-time term,
//   [ rho_b / dtau + rho_b A(u^k) - L(eta^k)    G ] [du]   [R_u]
//   [ -div                                      0 ] [dp] = [R_p],      X <- X - (du, dp),
// A(u^k) the first-order upwind advection with the advecting velocity frozen at u^k, eta and the
// wall friction lagged at (u^k, p^k). The residual keeps the limited (van Leer) fluxes: the matrix
// is only the iteration's approximation (defect correction), so the converged X solves the
// second-order discrete problem. dtau grows geometrically from a CFL-like step to "infinity".
#include "continuum/steady_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <petscksp.h>

#include "continuum/anderson.hpp"
#include "continuum/dilatancy_transport.hpp"
#include "continuum/fluidity.hpp"
#include "continuum/mac_grid.hpp"
#include "continuum/stall_detector.hpp"
#include "continuum/viscous_tangent.hpp"

namespace silo::continuum {

namespace {

using namespace mac;

struct SteadyCtx : MacGrid {
  DM dmS = nullptr;                 // u, v on faces and p on cells: the coupled unknowns
  PetscInt tU = 0, tV = 0, tP = 0;  // their slots in dmS
  Vec X = nullptr, Xl = nullptr, R = nullptr, Rl = nullptr, dX = nullptr, dXl = nullptr;
  Vec F = nullptr, LU = nullptr, LUl = nullptr;  // f_E(u) and L u on dmV
  Mat A = nullptr;
  KSP ksp = nullptr;
  double newton_alpha = 0.7;     // weight of the viscous tangent (alpha = 1 diverges: section 13)
  bool newton_pressure = true;   // with its d eta / d p columns
  bool newton_walls = true;      // and the wall traction's derivatives
  // The compressible model's mass flux with the donor cell's density (-steady_mass_flux upwind,
  // the default; `central` for the face mean): FaceDensity::flux_u.
  bool donor_mass_flux = false;
};

PetscErrorCode create(SteadyCtx& c) {
  PetscFunctionBeginUser;
  PetscCall(create_grid(c));
  PetscCall(DMStagCreateCompatibleDMStag(c.dmV, 0, 1, 1, 0, &c.dmS));
  PetscCall(DMSetUp(c.dmS));
  PetscCall(DMStagGetLocationSlot(c.dmS, DMSTAG_LEFT, 0, &c.tU));
  PetscCall(DMStagGetLocationSlot(c.dmS, DMSTAG_DOWN, 0, &c.tV));
  PetscCall(DMStagGetLocationSlot(c.dmS, DMSTAG_ELEMENT, 0, &c.tP));
  PetscCall(DMCreateGlobalVector(c.dmS, &c.X));
  PetscCall(DMCreateLocalVector(c.dmS, &c.Xl));
  PetscCall(VecDuplicate(c.X, &c.R));
  PetscCall(VecDuplicate(c.X, &c.dX));
  PetscCall(DMCreateLocalVector(c.dmS, &c.Rl));
  PetscCall(DMCreateLocalVector(c.dmS, &c.dXl));
  PetscCall(VecDuplicate(c.U, &c.F));
  PetscCall(VecDuplicate(c.U, &c.LU));
  PetscCall(DMCreateLocalVector(c.dmV, &c.LUl));
  PetscCall(DMSetMatrixPreallocateOnly(c.dmS, PETSC_TRUE));
  PetscCall(DMCreateMatrix(c.dmS, &c.A));
  // The upwind switches and the Newton tangent add entries the first assembly did not have.
  PetscCall(MatSetOption(c.A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  PetscCall(KSPCreate(c.comm, &c.ksp));
  PetscCall(KSPSetOptionsPrefix(c.ksp, "steady_"));
  PetscCall(KSPSetOperators(c.ksp, c.A, c.A));
  PetscCall(KSPSetFromOptions(c.ksp));
  PetscFunctionReturn(0);
}

PetscErrorCode destroy(SteadyCtx& c) {
  PetscFunctionBeginUser;
  PetscCall(KSPDestroy(&c.ksp));
  PetscCall(MatDestroy(&c.A));
  Vec* vecs[] = {&c.X, &c.Xl, &c.R, &c.Rl, &c.dX, &c.dXl, &c.F, &c.LU, &c.LUl};
  for (Vec* v : vecs) PetscCall(VecDestroy(v));
  PetscCall(DMDestroy(&c.dmS));
  PetscCall(destroy_grid(c));
  PetscFunctionReturn(0);
}

// Copies between the coupled vector X and the grid's U, P (both with ghosts refreshed).
PetscErrorCode pack(SteadyCtx& c) {
  PetscFunctionBeginUser;
  Arr x, a, p;
  PetscCall(DMStagVecGetArray(c.dmS, c.Xl, &x));
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (j < c.ys + c.ym) x[j][i][c.tU] = a[j][i][c.sU];
      if (i < c.xs + c.xm) x[j][i][c.tV] = a[j][i][c.sV];
      if (i < c.xs + c.xm && j < c.ys + c.ym) x[j][i][c.tP] = p[j][i][c.sP];
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecRestoreArray(c.dmS, c.Xl, &x));
  PetscCall(DMLocalToGlobal(c.dmS, c.Xl, INSERT_VALUES, c.X));
  PetscFunctionReturn(0);
}

PetscErrorCode unpack(SteadyCtx& c) {
  PetscFunctionBeginUser;
  PetscCall(DMGlobalToLocal(c.dmS, c.X, INSERT_VALUES, c.Xl));
  Arr x, a, p;
  PetscCall(DMStagVecGetArrayRead(c.dmS, c.Xl, &x));
  PetscCall(DMStagVecGetArray(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArray(c.dmP, c.Pl, &p));
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (j < c.ys + c.ym) a[j][i][c.sU] = x[j][i][c.tU];
      if (i < c.xs + c.xm) a[j][i][c.sV] = x[j][i][c.tV];
      if (i < c.xs + c.xm && j < c.ys + c.ym) p[j][i][c.sP] = x[j][i][c.tP];
    }
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArray(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecRestoreArrayRead(c.dmS, c.Xl, &x));
  PetscCall(refresh_state(c));
  PetscFunctionReturn(0);
}

// Bilinear interpolation of samples v[jy * mx + ix] at (ox + ix H, oy + jy H), clamped to the
// samples' extent (the silo's walls and base are sample lines of both grids).
double bilinear(const std::vector<double>& v, int mx, int my, double ox, double oy, double H, double x, double y) {
  const double fx = std::clamp((x - ox) / H, 0.0, static_cast<double>(mx - 1));
  const double fy = std::clamp((y - oy) / H, 0.0, static_cast<double>(my - 1));
  const int ix = std::min(static_cast<int>(fx), std::max(0, mx - 2)), iy = std::min(static_cast<int>(fy), std::max(0, my - 2));
  const int ix1 = std::min(ix + 1, mx - 1), iy1 = std::min(iy + 1, my - 1);
  const double tx = fx - ix, ty = fy - iy;
  auto at = [&](int a, int b) { return v[static_cast<std::size_t>(b) * static_cast<std::size_t>(mx) + static_cast<std::size_t>(a)]; };
  return (1 - ty) * ((1 - tx) * at(ix, iy) + tx * at(ix1, iy)) + ty * ((1 - tx) * at(ix, iy1) + tx * at(ix1, iy1));
}

// U, P (and the nonlocal model's fluidity) interpolated from a steady state on another grid of the
// same silo (SolverConfig::initial); wall faces and closed base faces stay 0. A transported phi
// (mu_of_I_dilatancy) starts afresh: interpolated too, it cost the demo at h = 0.25 280
// iterations against 243 (docs/performance.md).
PetscErrorCode start_from(SteadyCtx& c, const SolverOutput& s) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h, H = s.h;
  Arr a, p, g;
  PetscCall(DMStagVecGetArray(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArray(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArray(c.dmP, c.Gl, &g));
  const bool fluidity = c.cfg.model && c.cfg.model->nonlocal() && s.fluidity.size() == s.p.size();
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      const double xf = c.cfg.x0 + static_cast<double>(i) * h, yf = c.cfg.y0 + static_cast<double>(j) * h;
      const double xc = xf + 0.5 * h, yc = yf + 0.5 * h;
      if (j < c.ys + c.ym)
        a[j][i][c.sU] = c.u_wall(i) ? 0.0 : bilinear(s.u_faces, s.nux, s.ny, s.x0, s.y0 + 0.5 * H, H, xf, yc);
      if (i < c.xs + c.xm)
        a[j][i][c.sV] = (j == 0 && !c.base_open(i)) ? 0.0
                                                     : bilinear(s.v_faces, s.nx, s.ny + 1, s.x0 + 0.5 * H, s.y0, H, xc, yf);
      if (i < c.xs + c.xm && j < c.ys + c.ym) {
        p[j][i][c.sP] = bilinear(s.p, s.nx, s.ny, s.x0 + 0.5 * H, s.y0 + 0.5 * H, H, xc, yc);
        if (fluidity) g[j][i][c.sP] = bilinear(s.fluidity, s.nx, s.ny, s.x0 + 0.5 * H, s.y0 + 0.5 * H, H, xc, yc);
      }
    }
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Gl, &g));
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArray(c.dmV, c.Ul, &a));
  PetscCall(refresh_state(c));
  PetscCall(refresh_cells(c, c.Gl));
  PetscFunctionReturn(0);
}

struct Residual {
  double momentum = 0;    // max |R_u| / (rho_b |g|)
  double divergence = 0;  // max |div u| h / max |u|
};

// Face densities rho phi_f (grain density rho = 1): the mean of the two cells' packing fraction,
// the adjacent cell's on open boundary faces. Equal to rho_b everywhere for incompressible models.
struct FaceDensity {
  const SteadyCtx& c;
  Arr phi;
  double u(PetscInt i, PetscInt j) const {
    if (c.u_wall(i)) return phi[j][i == 0 ? 0 : c.cfg.nx - 1][c.sP];  // no cell beyond a side wall
    return 0.5 * (phi[j][i - 1][c.sP] + phi[j][i][c.sP]);
  }
  double v(PetscInt i, PetscInt j) const {
    if (j == 0) return phi[0][i][c.sP];
    if (j == c.cfg.ny) return phi[c.cfg.ny - 1][i][c.sP];
    return 0.5 * (phi[j - 1][i][c.sP] + phi[j][i][c.sP]);
  }
  // The density of the mass flux phi_f u through a face with velocity uf: with `donor`, the
  // upstream cell's phi (first-order upwind, the donor cell); else the mean above. The mean makes
  // div(phi_f u) a central difference of u . grad phi, blind to a phi that alternates from cell to
  // cell along the flow: that mode is what the lagged Phi(I) excites in the fast outlet column
  // (docs/continuum-numerics.md section 12). Open base and top faces have one cell either way.
  bool donor = false;
  double flux_u(PetscInt i, PetscInt j, double uf) const {
    if (!donor || c.u_wall(i)) return u(i, j);
    return uf >= 0 ? phi[j][i - 1][c.sP] : phi[j][i][c.sP];
  }
  double flux_v(PetscInt i, PetscInt j, double vf) const {
    if (!donor || j == 0 || j == c.cfg.ny) return v(i, j);
    return vf >= 0 ? phi[j - 1][i][c.sP] : phi[j][i][c.sP];
  }
};


// R = (R_u, R_p) at the current U, P with the eta and L of this iteration (header comment), with
// the face density rho phi_f: R_u = rho phi_f (div(u u) - u div u - g) + grad p - L u and
// R_p = -div(phi_f u). The u div u term turns the conservative div(u u) into (u . grad) u, as
// div(rho phi u u) = rho phi (u . grad) u when div(phi u) = 0; it vanishes for incompressible flow.
PetscErrorCode residual(SteadyCtx& c, Residual& out) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h, irho = 1.0 / c.cfg.rho_b;
  const PetscInt ny = c.cfg.ny;
  const bool compressible = c.cfg.model && c.cfg.model->compressible();
  PetscCall(rhs_explicit(c, c.U, c.F));  // leaves f_E on the owned entries of c.Fl too
  PetscCall(MatMult(c.L, c.U, c.LU));
  PetscCall(DMGlobalToLocal(c.dmV, c.LU, INSERT_VALUES, c.LUl));
  Arr f, lu, a, r, p, phi;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Fl, &f));
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.LUl, &lu));
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecGetArray(c.dmS, c.Rl, &r));
  const FaceDensity rf{c, phi, c.donor_mass_flux};
  double rmax = 0, dmax = 0;
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (j < c.ys + c.ym) {
        double ru = 0;
        if (!c.u_wall(i)) {
          // f_E + grad p / rho_b is -div(u u) + g: rescaled by the face density.
          const double gp = (p[j][i][c.sP] - p[j][i - 1][c.sP]) / h;
          double adv_g = f[j][i][c.sU] + irho * gp;
          if (compressible)
            adv_g += a[j][i][c.sU] * 0.5 * (cell_div(c, a, i - 1, j) + cell_div(c, a, i, j));
          ru = -rf.u(i, j) * adv_g + gp - lu[j][i][c.sU];
        }
        r[j][i][c.tU] = ru;
        rmax = std::max(rmax, std::abs(ru));
      }
      if (i < c.xs + c.xm) {
        double rv = 0;
        if (j > 0 || c.base_open(i)) {
          double gp, dv;
          if (j == 0) {
            gp = 2 * p[0][i][c.sP] / h;
            dv = cell_div(c, a, i, 0);
          } else if (j == ny) {
            gp = -2 * p[ny - 1][i][c.sP] / h;
            dv = cell_div(c, a, i, ny - 1);
          } else {
            gp = (p[j][i][c.sP] - p[j - 1][i][c.sP]) / h;
            dv = 0.5 * (cell_div(c, a, i, j - 1) + cell_div(c, a, i, j));
          }
          double adv_g = f[j][i][c.sV] + irho * gp;
          if (compressible) adv_g += a[j][i][c.sV] * dv;
          rv = -rf.v(i, j) * adv_g + gp - lu[j][i][c.sV];
        }
        r[j][i][c.tV] = rv;
        rmax = std::max(rmax, std::abs(rv));
      }
      if (i < c.xs + c.xm && j < c.ys + c.ym) {
        const double ue = a[j][i + 1][c.sU], uw = a[j][i][c.sU], vn = a[j + 1][i][c.sV], vs = a[j][i][c.sV];
        const double div = (rf.flux_u(i + 1, j, ue) * ue - rf.flux_u(i, j, uw) * uw + rf.flux_v(i, j + 1, vn) * vn -
                            rf.flux_v(i, j, vs) * vs) / h;
        r[j][i][c.tP] = -div;
        dmax = std::max(dmax, std::abs(div));
      }
    }
  PetscCall(DMStagVecRestoreArray(c.dmS, c.Rl, &r));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.LUl, &lu));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Fl, &f));
  PetscCall(DMLocalToGlobal(c.dmS, c.Rl, INSERT_VALUES, c.R));
  double loc[2] = {rmax, dmax}, glob[2];
  PetscCallMPI(MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_MAX, c.comm));
  double umax = 0;
  PetscCall(VecNorm(c.U, NORM_INFINITY, &umax));
  out.momentum = glob[0] / (c.cfg.rho_b * std::hypot(c.cfg.gx, c.cfg.gy));
  out.divergence = umax > 0 ? glob[1] * h / umax : 0.0;
  PetscFunctionReturn(0);
}

// Mass fluxes rho phi v out of the orifice and in through the top [rho g^1/2 d^3/2].
PetscErrorCode mass_fluxes(SteadyCtx& c, double& out, double& in) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h;
  const PetscInt ny = c.cfg.ny;
  Arr a, phi;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Phil, &phi));
  double loc[2] = {0, 0}, glob[2];
  for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
    if (c.ys == 0 && c.base_open(i)) loc[0] -= phi[0][i][c.sP] * a[0][i][c.sV] * h;
    if (c.ey) loc[1] -= phi[ny - 1][i][c.sP] * a[ny][i][c.sV] * h;
  }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCallMPI(MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, c.comm));
  out = glob[0];
  in = glob[1];
  PetscFunctionReturn(0);
}

// How the nonlocal model's fluidity follows the state (docs/continuum-numerics.md section 12).
enum class FluidityUpdate {
  shear_rate,    // solved at the cells' shear rates, mu following g (FluiditySolver::solve_at_shear_rate)
  stress_ratio,  // solved at the cells' stress ratios mu = tau / p, the earlier rule, under-relaxed
};

// The nonlocal model's fluidity from the current state, on every rank (continuum/fluidity.hpp):
// tau of each cell from the stresses the momentum rows carry (mac::cell_shear_stress), with the eta
// of the last coefficients. `stress_ratio` solves at mu = tau / p; `shear_rate` at the shear rate
// tau / eta_c (which the top cell's tau makes right where the vertex-averaged rate is halved by the
// free surface's S = 0), from the current g by Newton's method. g goes into Gl under-relaxed by
// `relax`; `change` is max |g_target - g| / max g_target.
PetscErrorCode update_fluidity(SteadyCtx& c, FluiditySolver& solver, FluidityUpdate rule, double newton_rtol,
                               PetscInt newton_max_it, double relax, double& change) {
  PetscFunctionBeginUser;
  const PetscInt nx = c.cfg.nx;
  const std::size_t nc = static_cast<std::size_t>(nx * c.cfg.ny);
  std::vector<double> loc(3 * nc, 0.0), glob(3 * nc);
  Arr a, p, e, g0;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArrayRead(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Gl, &g0));
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      const std::size_t q = static_cast<std::size_t>(j * nx + i);
      const double pc = p[j][i][c.sP];
      const double tau = cell_shear_stress(c, a, p, e, i, j);
      if (rule == FluidityUpdate::stress_ratio)
        loc[q] = pc > 0 ? tau / pc : 0.0;
      else
        loc[q] = tau / e[j][i][c.sEc];
      loc[nc + q] = std::max(pc, 0.0);
      loc[2 * nc + q] = g0[j][i][c.sP];
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Gl, &g0));
  PetscCall(DMStagVecRestoreArrayRead(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCallMPI(MPI_Allreduce(loc.data(), glob.data(), static_cast<int>(glob.size()), MPI_DOUBLE, MPI_SUM, c.comm));
  const auto block = [&](std::size_t b) {
    return std::vector<double>(glob.begin() + static_cast<std::ptrdiff_t>(b * nc),
                               glob.begin() + static_cast<std::ptrdiff_t>((b + 1) * nc));
  };
  std::vector<double> g;
  if (rule == FluidityUpdate::stress_ratio) {
    PetscCallCXX(g = solver.solve(*c.cfg.model, block(0), block(1)));
  } else {
    PetscCallCXX(g = solver.solve_at_shear_rate(*c.cfg.model, block(0), block(1), block(2), newton_rtol,
                                                static_cast<int>(newton_max_it)));
  }
  Arr gl;
  double dmax = 0;
  const double gmax = std::max(1e-300, *std::max_element(g.begin(), g.end()));
  PetscCall(DMStagVecGetArray(c.dmP, c.Gl, &gl));
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      const double d = g[static_cast<std::size_t>(j * nx + i)] - gl[j][i][c.sP];
      dmax = std::max(dmax, std::abs(d));
      gl[j][i][c.sP] += relax * d;
    }
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Gl, &gl));
  PetscCall(refresh_cells(c, c.Gl));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &dmax, 1, MPI_DOUBLE, MPI_MAX, c.comm));
  change = dmax / gmax;
  PetscFunctionReturn(0);
}

// mu_of_I_dilatancy: the packing fraction transported and relaxed towards Phi(I) (PhiEql, from
// compute_coefficients: the shear rate the viscosity was computed from), on every rank from the
// gathered state. Phil holds the previous iterate's phi on entry (the relaxation term's lagged
// factor; compute_coefficients leaves a transported phi alone) and the transported phi on return.
PetscErrorCode transport_dilatancy(SteadyCtx& c, double K, DilatancyTransport& out) {
  PetscFunctionBeginUser;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  const std::size_t snx = static_cast<std::size_t>(nx), sny = static_cast<std::size_t>(ny);
  const std::size_t nu = (snx + 1) * sny, nv = snx * (sny + 1), nc = snx * sny;
  std::vector<double> loc(nu + nv + 3 * nc, 0.0), glob(loc.size());
  double* const uf = loc.data();
  double* const vf = uf + nu;
  double* const gd = vf + nv;
  double* const lag = gd + nc;
  double* const eq = lag + nc;
  Arr a, p, e, phi, phi_eq;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArrayRead(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.PhiEql, &phi_eq));
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      const std::size_t si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j);
      if (j < c.ys + c.ym) uf[sj * (snx + 1) + si] = a[j][i][c.sU];
      if (i < c.xs + c.xm) vf[sj * snx + si] = a[j][i][c.sV];
      if (i < c.xs + c.xm && j < c.ys + c.ym) {
        const std::size_t q = sj * snx + si;
        gd[q] = cell_shear_rate(c, a, p, e, i, j);
        lag[q] = phi[j][i][c.sP];
        eq[q] = phi_eq[j][i][c.sP];
      }
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.PhiEql, &phi_eq));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecRestoreArrayRead(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCallMPI(MPI_Allreduce(loc.data(), glob.data(), static_cast<int>(glob.size()), MPI_DOUBLE, MPI_SUM, c.comm));
  DilatancyInput in;
  const auto take = [&](std::size_t from, std::size_t n) {
    return std::vector<double>(glob.begin() + static_cast<std::ptrdiff_t>(from),
                               glob.begin() + static_cast<std::ptrdiff_t>(from + n));
  };
  in.u_faces = take(0, nu);
  if (c.periodic())  // no face at i = nx: it is face 0
    for (std::size_t j = 0; j < sny; ++j) in.u_faces[j * (snx + 1) + snx] = in.u_faces[j * (snx + 1)];
  in.v_faces = take(nu, nv);
  in.shear_rate = take(nu + nv, nc);
  in.phi_lag = take(nu + nv + nc, nc);
  in.phi_eq = take(nu + nv + 2 * nc, nc);
  in.K = K;
  PetscCallCXX(out = transport_packing(DilatancyGrid{static_cast<int>(nx), static_cast<int>(ny), c.cfg.h, c.periodic()}, in));
  Arr w;
  PetscCall(DMStagVecGetArray(c.dmP, c.Phil, &w));
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) w[j][i][c.sP] = out.phi[static_cast<std::size_t>(j * nx + i)];
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Phil, &w));
  PetscCall(refresh_cells(c, c.Phil));
  PetscFunctionReturn(0);
}

// The iteration matrix of the header comment at the current U, P, eta (rows of dmS).
// With `newton`, plus the viscous tangent (viscous_tangent.hpp): Newton's matrix for the viscous
// part, Picard's for the rest.
PetscErrorCode assemble_iteration_matrix(SteadyCtx& c, double dtau, bool newton) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  const bool per = c.periodic();
  PetscCall(MatZeroEntries(c.A));
  PetscCall(add_viscous_rows(c, c.dmS, c.A, -1.0));
  if (newton) PetscCall(add_viscous_tangent_rows(c, c.dmS, c.A, -c.newton_alpha, c.newton_pressure, c.newton_walls));
  Arr a, phi;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Phil, &phi));
  const FaceDensity rf{c, phi, c.donor_mass_flux};
  auto u = [&](PetscInt i, PetscInt j) { return a[j][i][c.sU]; };
  auto v = [&](PetscInt i, PetscInt j) { return a[j][i][c.sV]; };
  auto identity = [&](DMStagStencilLocation loc, PetscInt i, PetscInt j) -> PetscErrorCode {
    PetscFunctionBeginUser;
    DMStagStencil row{loc, i, j, 0, 0};
    const PetscScalar one = 1.0;
    PetscCall(DMStagMatSetValuesStencil(c.dmS, c.A, 1, &row, 1, &row, &one, ADD_VALUES));
    PetscFunctionReturn(0);
  };
  // x-momentum rows: rho [fxx(i) - fxx(i - 1) + fxy(j + 1) - fxy(j)] / h, first-order upwind
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (c.u_wall(i)) {
        PetscCall(identity(DMSTAG_LEFT, i, j));
        continue;
      }
      Row R{&c, {}, {}, 0};
      const double rho = rf.u(i, j);
      R.add_u(i, j, rho / dtau);
      auto fxx = [&](PetscInt ci, double sgn) {
        const double U = 0.5 * (u(ci, j) + u(ci + 1, j));
        R.add_u(U >= 0 ? ci : ci + 1, j, sgn * rho * U / h);
      };
      fxx(i, 1.0);
      fxx(i - 1, -1.0);
      auto fxy = [&](PetscInt jv, double sgn) {
        const double V = 0.5 * (v(i - 1, jv) + v(i, jv));
        const PetscInt jq = jv == 0 ? 0 : jv == ny ? ny - 1 : (V >= 0 ? jv - 1 : jv);
        R.add_u(i, jq, sgn * rho * V / h);
      };
      fxy(j + 1, 1.0);
      fxy(j, -1.0);
      R.add_p(i, j, 1.0 / h);
      R.add_p(i - 1, j, -1.0 / h);
      DMStagStencil row{DMSTAG_LEFT, i, j, 0, 0};
      PetscCall(DMStagMatSetValuesStencil(c.dmS, c.A, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  // y-momentum rows
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      if (j == 0 && !c.base_open(i)) {
        PetscCall(identity(DMSTAG_DOWN, i, j));
        continue;
      }
      Row R{&c, {}, {}, 0};
      const double rho = rf.v(i, j);
      R.add_v(i, j, rho / dtau);
      // fyy(i, cj) = V q at the cell centre, weight w
      auto fyy = [&](PetscInt cj, double w) {
        const double V = 0.5 * (v(i, cj) + v(i, cj + 1));
        R.add_v(i, V >= 0 ? cj : cj + 1, w * V);
      };
      // fyx(iv, j) = U q at the vertex, U the given advecting velocity, weight w
      auto fyx = [&](PetscInt iv, double U, double w) {
        if (!per && (iv == 0 || iv == nx)) return;
        R.add_v(U >= 0 ? iv - 1 : iv, j, w * U);
      };
      if (j == 0 || j == ny) {
        // Open face, half-cell balance: sgn (2/h) (fyy(jc) - v_b v_b) + [fyx(i + 1) - fyx(i)] / h
        // with the vertex advecting velocity u(iv, jc); pressure sgn (2/h) p(jc).
        const PetscInt jc = j == 0 ? 0 : ny - 1;
        const double sgn = j == 0 ? 1.0 : -1.0;
        fyy(jc, sgn * rho * 2 / h);
        R.add_v(i, j, -sgn * rho * (2 / h) * v(i, j));
        fyx(i + 1, u(i + 1, jc), rho / h);
        fyx(i, u(i, jc), -rho / h);
        R.add_p(i, jc, sgn * 2 / h);
      } else {
        fyy(j, rho / h);
        fyy(j - 1, -rho / h);
        fyx(i + 1, 0.5 * (u(i + 1, j - 1) + u(i + 1, j)), rho / h);
        fyx(i, 0.5 * (u(i, j - 1) + u(i, j)), -rho / h);
        R.add_p(i, j, 1.0 / h);
        R.add_p(i, j - 1, -1.0 / h);
      }
      DMStagStencil row{DMSTAG_DOWN, i, j, 0, 0};
      PetscCall(DMStagMatSetValuesStencil(c.dmS, c.A, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  // continuity rows: -div(phi_f u) (for constant phi, the negative transpose of the gradient
  // columns times rho_b)
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      Row R{&c, {}, {}, 0};
      R.add_p(i, j, 0.0);  // the (zero) diagonal keeps the pattern of the saddle-point matrix
      // (Picard: the donor cell chosen by the sign of u^k)
      R.add_u(i + 1, j, -rf.flux_u(i + 1, j, u(i + 1, j)) / h);
      R.add_u(i, j, rf.flux_u(i, j, u(i, j)) / h);
      R.add_v(i, j + 1, -rf.flux_v(i, j + 1, v(i, j + 1)) / h);
      R.add_v(i, j, rf.flux_v(i, j, v(i, j)) / h);
      DMStagStencil row{DMSTAG_ELEMENT, i, j, 0, 0};
      PetscCall(DMStagMatSetValuesStencil(c.dmS, c.A, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCall(MatAssemblyBegin(c.A, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(c.A, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

struct Settings {
  double dtau0 = 1e12;      // first pseudo-time step [sqrt(d/g)] (default: none, plain Picard)
  double growth = 1.5;      // dtau_{k+1} = growth dtau_k ...
  double dtau_max = 1e12;   // ... up to this (effectively a plain Picard step)
  PetscInt refactor = 10;   // factorise the iteration matrix every this many iterations
  PetscInt max_linear = 40; // and whenever a reused factorisation needed more Krylov iterations
  PetscInt anderson = 3;    // depth of the Anderson mixing of the Picard iterates (0: none)
  double relax_phi = 1.0;   // under-relaxation of the compressible model's Phi(I) per iteration
  double relax_g = 0.1;     // and of the nonlocal model's fluidity (docs/continuum-numerics.md section 12),
  double relax_g_min = 0.02;   // halved down to this when the fluidity stops converging
  double relax_g_grow = 1.0;   // and multiplied by this (up to relax_g) after 10 iterations of steady decrease (1: never)
  FluidityUpdate fluidity_update = FluidityUpdate::shear_rate;
  double fluidity_newton_rtol = 1e-6;  // the shear-rate update's Newton iterations: to max |dg| / max g ...
  PetscInt fluidity_newton_max_it = 20;  // ... or this many
  // A stalled iteration is accepted when Q stays in a band of this relative width (0: never;
  // stall_detector.hpp): 1e-3, a tenth of the smallest grid error of m_f measured at h = 0.5
  // (1.4 %, validation.md 5.4), so the band adds < 1 % to the error the comparison uses.
  double stall_tolerance = 1e-3;
  PetscInt stall_window = 50;
  PetscBool newton = PETSC_FALSE;  // the viscous Newton tangent (section 13) once du/u < newton_switch
  double newton_switch = 1e-2;
  bool profile = false;
};

// The nonlocal model's fluidity relaxation, adapted (docs/continuum-numerics.md section 12):
// halved (down to relax_g_min) whenever the fluidity change has not fallen at all over the last 10
// iterations (measured: 0.1 converges the demo in 79 iterations, the H = 250 silo needs 0.02-0.05,
// and a fixed 0.02 costs the demo 2.5x the iterations); with relax_g_grow > 1, raised by it (up to
// relax_g) after 10 iterations in which the change fell at every one: the linear tail is stable at
// this relaxation and may be at a larger one (a halving follows if not).
class FluidityRelaxation {
 public:
  explicit FluidityRelaxation(const Settings& s) : s_(s), value_(s.relax_g) {}
  double value() const { return value_; }
  // Records iteration k's fluidity change; returns what was adapted (for the progress), or "".
  std::string observe(int k, double change) {
    changes_.push_back(change);
    const std::size_t n = changes_.size();
    if (n <= 20 || k - last_change_ < 10) return "";
    std::ostringstream line;
    if (changes_[n - 1] >= changes_[n - 11] && value_ > s_.relax_g_min) {
      value_ = std::max(s_.relax_g_min, 0.5 * value_);
      line << "fluidity relaxation halved to " << value_ << " (the fluidity change stalled at " << change << ")";
    } else if (s_.relax_g_grow > 1 && value_ < s_.relax_g && falling_over_last(10)) {
      value_ = std::min(s_.relax_g, s_.relax_g_grow * value_);
      line << "fluidity relaxation raised to " << value_ << " (the fluidity change fell steadily to " << change << ")";
    } else {
      return "";
    }
    last_change_ = k;
    return line.str();
  }

 private:
  bool falling_over_last(std::size_t m) const {
    const std::size_t n = changes_.size();
    for (std::size_t i = n - m; i < n; ++i)
      if (!(changes_[i] < changes_[i - 1])) return false;
    return true;
  }
  const Settings& s_;
  double value_;
  std::vector<double> changes_;
  int last_change_ = 0;
};

PetscErrorCode read_settings(SteadyCtx& c, Settings& s) {
  PetscFunctionBeginUser;
  PetscReal r = 0;
  PetscInt n = 0;
  PetscBool set = PETSC_FALSE;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_pseudo_dt0", &r, &set));
  if (set) s.dtau0 = r;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_pseudo_growth", &r, &set));
  if (set) s.growth = r;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_pseudo_dt_max", &r, &set));
  if (set) s.dtau_max = r;
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-steady_refactor_every", &n, &set));
  if (set) s.refactor = std::max<PetscInt>(1, n);
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-steady_refactor_iterations", &n, &set));
  if (set) s.max_linear = n;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-steady_newton", &s.newton, &set));
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_newton_switch", &r, &set));
  if (set) s.newton_switch = r;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_newton_alpha", &r, &set));
  if (set) c.newton_alpha = r;
  PetscBool pb = PETSC_TRUE;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-steady_newton_pressure", &pb, &set));
  if (set) c.newton_pressure = pb;
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-steady_newton_walls", &pb, &set));
  if (set) c.newton_walls = pb;
  // The compressible model's mass-flux density and pressure floor (docs/continuum-numerics.md
  // section 12: the face mean and the unconfined jump at p <= 0 do not converge at h = 0.5).
  const bool compressible = c.cfg.model && c.cfg.model->compressible();
  char flux[16] = "upwind";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-steady_mass_flux", flux, sizeof(flux), &set));
  const std::string mass_flux = flux;
  PetscCheck(mass_flux == "upwind" || mass_flux == "central", c.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-steady_mass_flux must be upwind or central");
  c.donor_mass_flux = compressible && mass_flux == "upwind";
  PetscCall(PetscOptionsGetBool(nullptr, nullptr, "-steady_phi_floor", &pb, &set));
  if (set) c.phi_floor = pb;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_relax_phi", &r, &set));
  if (set) s.relax_phi = r;
  char update[16] = "shear_rate";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-steady_fluidity_update", update, sizeof(update), &set));
  const std::string update_rule = update;
  PetscCheck(update_rule == "shear_rate" || update_rule == "stress_ratio", c.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-steady_fluidity_update must be shear_rate or stress_ratio");
  s.fluidity_update = update_rule == "shear_rate" ? FluidityUpdate::shear_rate : FluidityUpdate::stress_ratio;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_fluidity_newton_rtol", &r, &set));
  if (set) s.fluidity_newton_rtol = r;
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-steady_fluidity_newton_max_it", &n, &set));
  if (set) s.fluidity_newton_max_it = n;
  PetscCheck(s.fluidity_newton_rtol > 0 && s.fluidity_newton_max_it >= 1, c.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-steady_fluidity_newton_rtol must be > 0 and -steady_fluidity_newton_max_it >= 1");
  // The shear-rate update is taken whole (relaxation 1, never halved) unless the options say
  // otherwise: its Newton solve does not overshoot as the stress-ratio update does.
  if (s.fluidity_update == FluidityUpdate::shear_rate) s.relax_g = s.relax_g_min = 1.0;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_relax_fluidity", &r, &set));
  if (set) s.relax_g = r;
  if (set && s.fluidity_update == FluidityUpdate::shear_rate) s.relax_g_min = std::min(s.relax_g_min, r);
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_relax_fluidity_min", &r, &set));
  if (set) s.relax_g_min = r;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_relax_fluidity_grow", &r, &set));
  if (set) s.relax_g_grow = r;
  PetscCheck(s.relax_g_grow >= 1, c.comm, PETSC_ERR_ARG_OUTOFRANGE, "-steady_relax_fluidity_grow must be >= 1");
  PetscCheck(s.relax_phi > 0 && s.relax_phi <= 1 && s.relax_g > 0 && s.relax_g <= 1, c.comm,
             PETSC_ERR_ARG_OUTOFRANGE, "-steady_relax_phi and -steady_relax_fluidity must be in (0, 1]");
  PetscCheck(s.relax_g_min > 0 && s.relax_g_min <= s.relax_g, c.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-steady_relax_fluidity_min must be in (0, -steady_relax_fluidity]");
  // Anderson mixing acts on X = (u, v, p) alone: with the nonlocal model's relaxed g outside X the
  // map it mixes is not a function of X, and mixing stalls (measured: the nonlocal demo stays at
  // the first iterate; plain Picard converges). The compressible model's phi follows X without
  // relaxation by default, and there mixing helps (the smoke silo converges only with it).
  if (c.cfg.model && c.cfg.model->nonlocal() && s.fluidity_update == FluidityUpdate::stress_ratio) s.anderson = 0;
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-steady_anderson_depth", &n, &set));
  if (set) s.anderson = std::max<PetscInt>(0, n);
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-steady_stall_tolerance", &r, &set));
  if (set) s.stall_tolerance = r;
  PetscCall(PetscOptionsGetInt(nullptr, nullptr, "-steady_stall_window", &n, &set));
  if (set) s.stall_window = n;
  PetscCheck(s.stall_tolerance >= 0 && s.stall_tolerance < 1 && s.stall_window >= 2, c.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-steady_stall_tolerance must be in [0, 1) and -steady_stall_window >= 2");
  PetscBool prof = PETSC_FALSE;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-continuum_profile", &prof));
  s.profile = prof;
  PetscCheck(s.dtau0 > 0 && s.growth >= 1 && s.dtau_max >= s.dtau0, c.comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-steady_pseudo_dt0 > 0, -steady_pseudo_growth >= 1, -steady_pseudo_dt_max >= dt0 required");
  PetscFunctionReturn(0);
}

PetscErrorCode describe(SteadyCtx& c, SolverOutput& o, const Settings& s) {
  PetscFunctionBeginUser;
  KSPType kt;
  PCType pt;
  PC pc;
  MatSolverType mst = nullptr;
  PetscReal rtol, atol, dtol;
  PetscInt maxit;
  PetscCall(KSPGetType(c.ksp, &kt));
  PetscCall(KSPGetPC(c.ksp, &pc));
  PetscCall(PCGetType(pc, &pt));
  PetscCall(PCFactorGetMatSolverType(pc, &mst));
  PetscCall(KSPGetTolerances(c.ksp, &rtol, &atol, &dtol, &maxit));
  auto num = [](double x) {
    std::ostringstream t;
    t << x;
    return t.str();
  };
  PetscCallCXX(o.solver_options = {{"continuum_solver", "steady"},
                                   {"steady_ksp_type", kt ? kt : ""},
                                   {"steady_pc_type", pt ? pt : ""},
                                   {"steady_pc_factor_mat_solver_type", mst ? mst : ""},
                                   {"steady_ksp_rtol", num(rtol)},
                                   {"steady_pseudo_dt0", num(s.dtau0)},
                                   {"steady_pseudo_growth", num(s.growth)},
                                   {"steady_pseudo_dt_max", num(s.dtau_max)},
                                   {"steady_refactor_every", num(static_cast<double>(s.refactor))},
                                   {"steady_refactor_iterations", num(static_cast<double>(s.max_linear))},
                                   {"steady_anderson_depth", num(static_cast<double>(s.anderson))},
                                   {"steady_mass_flux", c.donor_mass_flux ? "upwind" : "central"},
                                   {"steady_phi_floor", c.phi_floor ? "true" : "false"},
                                   {"steady_relax_phi", num(s.relax_phi)},
                                   {"steady_fluidity_update",
                                    s.fluidity_update == FluidityUpdate::shear_rate ? "shear_rate" : "stress_ratio"},
                                   {"steady_fluidity_newton_rtol", num(s.fluidity_newton_rtol)},
                                   {"steady_fluidity_newton_max_it", num(static_cast<double>(s.fluidity_newton_max_it))},
                                   {"steady_relax_fluidity", num(s.relax_g)},
                                   {"steady_relax_fluidity_min", num(s.relax_g_min)},
                                   {"steady_relax_fluidity_grow", num(s.relax_g_grow)},
                                   {"steady_stall_tolerance", num(s.stall_tolerance)},
                                   {"steady_stall_window", num(static_cast<double>(s.stall_window))},
                                   {"steady_newton", s.newton ? "true" : "false"},
                                   {"steady_newton_switch", num(s.newton_switch)},
                                   {"steady_newton_alpha", num(c.newton_alpha)}});
  char* all = nullptr;
  PetscCall(PetscOptionsGetAll(nullptr, &all));
  PetscCallCXX(o.options_database = all ? all : "");
  PetscCall(PetscFree(all));
  PetscFunctionReturn(0);
}

struct Guard {
  SteadyCtx& c;
  ~Guard() { (void)destroy(c); }
};

}  // namespace

SolverOutput solve_steady(const SolverConfig& cfg, std::ostream& progress) {
  if (cfg.nx < 2 || cfg.ny < 2) throw std::invalid_argument("continuum solver needs at least 2 x 2 cells");
  const auto clock0 = std::chrono::steady_clock::now();
  // Defaults below the case and the command line: a sparse direct factorisation with partial
  // pivoting of the coupled saddle-point matrix (the zero pressure block rules out PETSc's own LU;
  // UMFPACK in serial, 1.4x faster than SuperLU on the demo at h = 0.5 (docs/performance.md), MUMPS
  // on several ranks), reused as the preconditioner of GMRES over -steady_refactor_every
  // iterations; GMRES to 1e-4 (an inexact Picard step: 1e-9 cost twice as much for the same
  // iterates to the Picard tolerance; 1e-2 is faster at H = 250 but stops the dilatancy model
  // converging on the demo at h = 0.25, docs/continuum-numerics.md section 12). MUMPS (and SuperLU_dist) fail on this matrix with a zero
  // pivot (KSP reason -11, the smoke silo): continuum::run therefore solves on PETSC_COMM_SELF.
  int nranks = 1;
  MPI_Comm_size(cfg.self_comm ? PETSC_COMM_SELF : PETSC_COMM_WORLD, &nranks);
  const auto defaults = insert_petsc_options({{"steady_ksp_type", "gmres"},
                                              {"steady_ksp_rtol", "1e-4"},
                                              {"steady_ksp_max_it", "200"},
                                              {"steady_pc_type", "lu"},
                                              {"steady_pc_factor_mat_solver_type", nranks > 1 ? "mumps" : "umfpack"}});
  SteadyCtx c;
  c.cfg = cfg;
  c.comm = cfg.self_comm ? PETSC_COMM_SELF : PETSC_COMM_WORLD;
  SolverOutput o;
  Settings s;
  {
    Guard guard{c};
    check(create(c), "create");
    clear_petsc_options(defaults);
    check(read_settings(c, s), "read_settings");
    check(init_state(c), "init_state");
    std::unique_ptr<FluiditySolver> fluidity;
    if (cfg.model && cfg.model->nonlocal()) {
      fluidity = std::make_unique<FluiditySolver>(
          FluidityGrid{cfg.nx, cfg.ny, cfg.h, cfg.x0, cfg.y0, cfg.periodic_x, cfg.orifice_half, true});
      check(VecSet(c.Gl, 0.0), "VecSet");
    }
    if (cfg.initial) check(start_from(c, *cfg.initial), "start_from");
    check(pack(c), "pack");
    int rank = 0;
    MPI_Comm_rank(c.comm, &rank);
    const bool open_base = cfg.orifice_half > 0;
    Diag d;
    check(diagnostics(c, d), "diagnostics");
    double q_prev = open_base ? d.q_out : d.q_x;
    o.q_history.emplace_back(0.0, q_prev);
    double dtau = s.dtau0;
    double t_coef = 0, t_asm = 0, t_solve = 0;
    PetscInt since_factor = 0;
    AndersonMixer mixer(static_cast<int>(s.anderson), c.comm);
    // The nonlocal model starts from g = 0 (eta = eta_max: at rest) and solves for g from the
    // second iteration on.
    const bool compressible = cfg.model && cfg.model->compressible();
    const double dilatancy_K = compressible ? cfg.model->dilatancy_rate() : 0.0;
    Vec phi_old = nullptr, z_old = nullptr;
    if (compressible) {
      check(VecDuplicate(c.Phil, &phi_old), "VecDuplicate");
      check(VecDuplicate(c.Zl, &z_old), "VecDuplicate");
    }
    struct VecGuard {
      Vec* v;
      ~VecGuard() { (void)VecDestroy(v); }
    } phi_guard{&phi_old}, z_guard{&z_old};
    // max |target - current| of the relaxed field (phi, or g / max g) in the last iteration
    double field_change = 0;
    FluidityRelaxation relax_g(s);
    StallDetector stall(s.stall_tolerance, static_cast<std::size_t>(s.stall_window));
    Residual res;
    bool newton = false;  // the tangent is on (Settings::newton and du/u below newton_switch)
    for (int k = 1; k <= cfg.max_picard_iterations; ++k) {
      // A stop request ends the solve here, between iterations: no PETSc array is held, the
      // guards destroy the objects, and the caller gets silo::Interrupted instead of an output.
      throw_if_stopped(c, "steady iteration " + std::to_string(k));
      auto tick = std::chrono::steady_clock::now();
      auto lap = [&tick]() {
        const auto now = std::chrono::steady_clock::now();
        const double dt = std::chrono::duration<double>(now - tick).count();
        tick = now;
        return dt;
      };
      if (fluidity && k > 1) {
        check(update_fluidity(c, *fluidity, s.fluidity_update, s.fluidity_newton_rtol, s.fluidity_newton_max_it,
                              relax_g.value(), field_change),
              "update_fluidity");
        const std::string adapted = relax_g.observe(k, field_change);
        if (!adapted.empty() && rank == 0 && cfg.progress_every > 0)
          progress << "continuum steady iteration " << k << ": " << adapted << "\n";
      }
      if (compressible) {
        check(VecCopy(c.Phil, phi_old), "VecCopy");
        check(VecCopy(c.Zl, z_old), "VecCopy");
      }
      check(compute_coefficients(c), "compute_coefficients");
      if (dilatancy_K > 0) {
        DilatancyTransport t;
        check(transport_dilatancy(c, dilatancy_K, t), "transport_dilatancy");
        if (!t.converged)
          throw std::runtime_error("continuum steady solver: the packing-fraction transport of iteration " +
                                   std::to_string(k) + " did not converge in " + std::to_string(t.sweeps) +
                                   " Gauss-Seidel sweeps");
      }
      // phi <- phi_old + w (Phi(I) - phi_old), and the bulk coefficient likewise: the density, the
      // continuity weights and the bulk stress follow I with under-relaxation (undamped, the
      // coupling oscillates in the outlet region).
      if (compressible && k > 1) {
        check(VecAXPY(phi_old, -1.0, c.Phil), "VecAXPY");
        check(VecNorm(phi_old, NORM_INFINITY, &field_change), "VecNorm");
        check(VecAXPY(c.Phil, 1.0 - s.relax_phi, phi_old), "VecAXPY");  // T + (1 - w)(O - T)
        check(VecAXPBY(c.Zl, 1.0 - s.relax_phi, s.relax_phi, z_old), "VecAXPBY");
      }
      check(assemble_viscous(c), "assemble_viscous");
      check(residual(c, res), "residual");
      t_coef += lap();
      const bool refactor = since_factor == 0 || since_factor >= s.refactor;
      check(assemble_iteration_matrix(c, dtau, newton), "assemble_iteration_matrix");
      check(KSPSetReusePreconditioner(c.ksp, refactor ? PETSC_FALSE : PETSC_TRUE), "KSPSetReusePreconditioner");
      t_asm += lap();
      check(KSPSolve(c.ksp, c.R, c.dX), "KSPSolve");
      KSPConvergedReason reason;
      PetscInt its = 0;
      check(KSPGetConvergedReason(c.ksp, &reason), "KSPGetConvergedReason");
      check(KSPGetIterationNumber(c.ksp, &its), "KSPGetIterationNumber");
      if (!refactor && (reason <= 0 || its > s.max_linear)) {
        // The reused factorisation no longer preconditions well: factorise this matrix.
        check(KSPSetReusePreconditioner(c.ksp, PETSC_FALSE), "KSPSetReusePreconditioner");
        check(KSPSolve(c.ksp, c.R, c.dX), "KSPSolve");
        check(KSPGetConvergedReason(c.ksp, &reason), "KSPGetConvergedReason");
        PetscInt its2 = 0;
        check(KSPGetIterationNumber(c.ksp, &its2), "KSPGetIterationNumber");
        its += its2;
        since_factor = 0;
      }
      since_factor = refactor ? 1 : since_factor + 1;
      o.visc_iterations += its;
      check(KSPGetResidualNorm(c.ksp, &o.visc_residual), "KSPGetResidualNorm");
      t_solve += lap();
      if (reason <= 0)
        throw std::runtime_error("continuum steady solver: the linear solve of iteration " +
                                 std::to_string(k) + " did not converge (KSP reason " +
                                 std::to_string(static_cast<int>(reason)) + ")");
      // The Picard iterate G = X - dX, mixed with the previous ones (c.R is free until the next
      // residual).
      check(VecWAXPY(c.R, -1.0, c.dX, c.X), "VecWAXPY");
      {
        PetscScalar* x = nullptr;
        const PetscScalar* g = nullptr;
        PetscInt n = 0;
        check(VecGetLocalSize(c.X, &n), "VecGetLocalSize");
        check(VecGetArray(c.X, &x), "VecGetArray");
        check(VecGetArrayRead(c.R, &g), "VecGetArrayRead");
        // Newton steps are taken as they are: mixing them with Picard iterates slows them down.
        if (newton)
          std::copy(g, g + n, x);
        else
          mixer.mix(x, g, static_cast<std::size_t>(n));
        check(VecRestoreArrayRead(c.R, &g), "VecRestoreArrayRead");
        check(VecRestoreArray(c.X, &x), "VecRestoreArray");
      }
      check(unpack(c), "unpack");
      double du = 0, umax = 0;
      {
        // max |du| over the velocity unknowns only
        check(DMGlobalToLocal(c.dmS, c.dX, INSERT_VALUES, c.dXl), "DMGlobalToLocal");
        Arr x;
        check(DMStagVecGetArrayRead(c.dmS, c.dXl, &x), "DMStagVecGetArrayRead");
        double m = 0;
        for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
          for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
            if (j < c.ys + c.ym) m = std::max(m, std::abs(x[j][i][c.tU]));
            if (i < c.xs + c.xm) m = std::max(m, std::abs(x[j][i][c.tV]));
          }
        check(DMStagVecRestoreArrayRead(c.dmS, c.dXl, &x), "DMStagVecRestoreArrayRead");
        MPI_Allreduce(&m, &du, 1, MPI_DOUBLE, MPI_MAX, c.comm);
      }
      check(diagnostics(c, d), "diagnostics");
      umax = d.umax;
      const double q = open_base ? d.q_out : d.q_x;
      o.q_history.emplace_back(static_cast<double>(k), q);
      o.steps = k;
      o.q_out = d.q_out;
      o.q_in = d.q_in;
      o.du_dt_rel = umax > 0 ? du / umax : 0.0;
      o.steadiness = std::abs(q - q_prev) / std::max(std::abs(q), 1e-300);
      o.div_max_rel = umax > 0 ? d.div_max * cfg.h / umax : 0.0;
      q_prev = q;
      const double tol = cfg.picard_tolerance;
      // Q is the compared quantity; the velocity update bounds how far the fields still move.
      // The relaxed fields (phi, g) must have stopped moving too.
      const bool converged = k > 2 && o.du_dt_rel < tol && o.steadiness < 0.1 * tol && field_change < 10 * tol;
      // Or stalled in a limit cycle with Q in a narrow band (stall_detector.hpp): accepted, and the
      // band reported as the iteration error of Q.
      const std::optional<double> band = converged ? std::nullopt : stall.observe(q, o.du_dt_rel);
      if (band) {
        o.stalled = true;
        o.stall_band = *band;
        if (rank == 0 && cfg.progress_every > 0)
          progress << "continuum steady iteration " << k << ": stalled (du/u " << o.du_dt_rel << ", field change "
                   << field_change << "); accepted with Q in a band of " << *band << " of itself over the last "
                   << s.stall_window << " iterations\n";
      }
      const bool done = converged || band.has_value();
      if (rank == 0 && cfg.progress_every > 0 && (k % 10 == 0 || done || k == 1)) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "continuum steady iteration %4d dtau %.2e  Q %.6e  dQ/Q %.2e  du/u %.2e  field %.1e  residual %.2e  "
                      "krylov %lld%s%s\n",
                      k, dtau, q, o.steadiness, o.du_dt_rel, field_change, res.momentum, static_cast<long long>(its),
                      refactor ? " (factorised)" : "", newton ? " newton" : "");
        progress << line << std::flush;
      }
      dtau = std::min(s.dtau_max, dtau * s.growth);
      if (s.newton && k > 2 && o.du_dt_rel < s.newton_switch) newton = true;
      if (done) {
        o.converged = true;
        break;
      }
    }
    if (s.profile && rank == 0)
      progress << "continuum steady profile [s]: viscosity + residual " << t_coef << ", matrix " << t_asm
               << ", linear solves " << t_solve << "\n";
    check(gather(c, o), "gather");
    check(mass_fluxes(c, o.mass_out, o.mass_in), "mass_fluxes");
    check(describe(c, o, s), "describe");
  }
  o.imex_table = "steady";
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
  return o;
}

}  // namespace silo::continuum
