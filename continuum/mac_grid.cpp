// The MAC grid shared by the continuum solvers (mac_grid.hpp; docs/continuum-numerics.md 2-3).
#include "continuum/mac_grid.hpp"

#include <algorithm>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "compare/io/interrupted.hpp"

namespace silo::continuum::mac {

double van_leer(double a, double b) { return a * b > 0 ? 2 * a * b / (a + b) : 0.0; }

// Reconstructed value at a flux point: C the upwind node, U upstream of it, D downstream.
double upwind(double up, double c, double down) { return c + 0.5 * van_leer(c - up, down - c); }

// Shear rate du/dy + dv/dx at vertex (i, j) with the boundary closures (walls: one-sided to the
// wall value 0 over h/2; open boundaries: du_t/dn = 0; domain corners: 0).
double vertex_shear(const MacGrid& c, Arr a, Arr p, Arr e, PetscInt i, PetscInt j) {
  const double h = c.cfg.h;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  auto u = [&](PetscInt ii, PetscInt jj) { return a[jj][ii][c.sU]; };
  auto v = [&](PetscInt ii, PetscInt jj) { return a[jj][ii][c.sV]; };
  auto pc = [&](PetscInt ii, PetscInt jj) { return p[jj][ii][c.sP]; };
  const WallLaw& wall = *c.cfg.wall;
  const double eta_v = e[j][i][c.sEv];
  if (!c.periodic() && (i == 0 || i == nx)) {
    // The wall's tangential face is v(0, j) or v(nx - 1, j); p_w as in assemble_viscous (the mean
    // of the two adjacent wall cells; at a corner with an open face the corner cell's).
    const PetscInt ic = i == 0 ? 0 : nx - 1;
    if (j == 0 && !c.base_open(ic)) return 0.0;  // both faces at the corner are walls: v = 0
    const double pw = j == ny ? pc(ic, ny - 1) : j == 0 ? pc(ic, 0) : 0.5 * (pc(ic, j - 1) + pc(ic, j));
    const double s = wall.wall_shear_rate(eta_v, h, v(ic, j), pw);
    return i == 0 ? s : -s;
  }
  if (j == 0) {
    if (c.vertex_open(i)) return (v(i, 0) - v(i - 1, 0)) / h;
    return wall.wall_shear_rate(eta_v, h, u(i, 0), 0.5 * (pc(i - 1, 0) + pc(i, 0)));
  }
  if (j == ny) return (v(i, ny) - v(i - 1, ny)) / h;
  return (u(i, j) - u(i, j - 1)) / h + (v(i, j) - v(i - 1, j)) / h;
}

// 2 Dxx^2 + 2 Dyy^2 at cell (i, j).
double cell_normal2(const MacGrid& c, Arr a, PetscInt i, PetscInt j) {
  const double h = c.cfg.h;
  const double dxx = (a[j][i + 1][c.sU] - a[j][i][c.sU]) / h;
  const double dyy = (a[j + 1][i][c.sV] - a[j][i][c.sV]) / h;
  return 2 * dxx * dxx + 2 * dyy * dyy;
}

// Wall friction coefficient beta in tau_w = beta u_t for the wall vertex whose adjacent tangential
// velocity is ut (lagged) and wall pressure pw: no-slip 2 eta_v / h; Coulomb: capped so that
// |tau_w| <= mu_w p_w (a regularised Coulomb law, lagged on u^n).
double wall_beta(const MacGrid& c, double eta_v, double ut, double pw) {
  return c.cfg.wall->beta(eta_v, c.cfg.h, ut, pw);
}

PetscErrorCode create_grid(MacGrid& c) {
  PetscFunctionBeginUser;
  const SolverConfig& g = c.cfg;
  const DMBoundaryType bx = g.periodic_x ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE;
  PetscCall(DMStagCreate2d(c.comm, bx, DM_BOUNDARY_NONE, g.nx, g.ny, PETSC_DECIDE, PETSC_DECIDE, 0, 1,
                           0, DMSTAG_STENCIL_BOX, 2, nullptr, nullptr, &c.dmV));
  PetscCall(DMSetUp(c.dmV));
  PetscCall(DMStagCreateCompatibleDMStag(c.dmV, 0, 0, 1, 0, &c.dmP));
  PetscCall(DMSetUp(c.dmP));
  PetscCall(DMStagCreateCompatibleDMStag(c.dmV, 1, 0, 1, 0, &c.dmC));
  PetscCall(DMSetUp(c.dmC));
  PetscCall(DMStagGetLocationSlot(c.dmV, DMSTAG_LEFT, 0, &c.sU));
  PetscCall(DMStagGetLocationSlot(c.dmV, DMSTAG_DOWN, 0, &c.sV));
  PetscCall(DMStagGetLocationSlot(c.dmP, DMSTAG_ELEMENT, 0, &c.sP));
  PetscCall(DMStagGetLocationSlot(c.dmC, DMSTAG_DOWN_LEFT, 0, &c.sEv));
  PetscCall(DMStagGetLocationSlot(c.dmC, DMSTAG_ELEMENT, 0, &c.sEc));
  PetscCall(DMStagGetCorners(c.dmV, &c.xs, &c.ys, nullptr, &c.xm, &c.ym, nullptr, &c.ex, &c.ey, nullptr));
  PetscCall(DMCreateGlobalVector(c.dmV, &c.U));
  PetscCall(DMCreateLocalVector(c.dmV, &c.Ul));
  PetscCall(DMCreateLocalVector(c.dmV, &c.Yl));
  PetscCall(DMCreateLocalVector(c.dmV, &c.Fl));
  PetscCall(DMCreateGlobalVector(c.dmP, &c.P));
  PetscCall(DMCreateLocalVector(c.dmP, &c.Pl));
  PetscCall(DMCreateGlobalVector(c.dmC, &c.C));
  PetscCall(DMCreateLocalVector(c.dmC, &c.Cl));
  PetscCall(DMCreateLocalVector(c.dmP, &c.Phil));
  PetscCall(VecSet(c.Phil, c.cfg.rho_b));
  PetscCall(DMCreateLocalVector(c.dmP, &c.PhiEql));
  PetscCall(VecSet(c.PhiEql, c.cfg.rho_b));
  PetscCall(DMCreateLocalVector(c.dmP, &c.Gl));
  PetscCall(DMCreateLocalVector(c.dmP, &c.Zl));
  PetscCall(VecSet(c.Zl, 0.0));
  PetscCall(VecSet(c.Gl, std::numeric_limits<double>::quiet_NaN()));
  // Preallocate only: DMStag would otherwise insert explicit zeros over the whole (width 2) box
  // stencil, five times the real operator, which slows factorisations and misleads GAMG.
  PetscCall(DMSetMatrixPreallocateOnly(c.dmV, PETSC_TRUE));
  PetscCall(DMSetMatrixPreallocateOnly(c.dmP, PETSC_TRUE));
  PetscCall(DMCreateMatrix(c.dmV, &c.L));
  PetscFunctionReturn(0);
}


PetscErrorCode init_state(MacGrid& c) {
  PetscFunctionBeginUser;
  PetscCall(VecSet(c.U, 0.0));
  Arr p;
  PetscCall(DMStagVecGetArray(c.dmP, c.Pl, &p));
  const double ytop = c.cfg.y0 + c.cfg.ny * c.cfg.h;
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      const double y = c.cfg.y0 + (static_cast<double>(j) + 0.5) * c.cfg.h;
      p[j][i][c.sP] = std::max(0.0, c.cfg.rho_b * (-c.cfg.gy) * (ytop - y));
    }
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Pl, &p));
  PetscCall(DMLocalToGlobal(c.dmP, c.Pl, INSERT_VALUES, c.P));
  PetscCall(DMGlobalToLocal(c.dmP, c.P, INSERT_VALUES, c.Pl));
  PetscCall(DMGlobalToLocal(c.dmV, c.U, INSERT_VALUES, c.Ul));
  PetscFunctionReturn(0);
}

// eta_c on cells and eta_v on vertices from the lagged u^n (Ul) and p^n (Pl): gammadot^2 =

// Ghost refresh of a local cell vector of dmP whose owned entries were written.
PetscErrorCode refresh_cells(MacGrid& c, Vec local) {
  PetscFunctionBeginUser;
  Vec g;
  PetscCall(DMGetGlobalVector(c.dmP, &g));
  PetscCall(DMLocalToGlobal(c.dmP, local, INSERT_VALUES, g));
  PetscCall(DMGlobalToLocal(c.dmP, g, INSERT_VALUES, local));
  PetscCall(DMRestoreGlobalVector(c.dmP, &g));
  PetscFunctionReturn(0);
}

double cell_div(const MacGrid& c, Arr a, PetscInt i, PetscInt j) {
  return (a[j][i + 1][c.sU] - a[j][i][c.sU] + a[j + 1][i][c.sV] - a[j][i][c.sV]) / c.cfg.h;
}

double cell_div2(const MacGrid& c, Arr a, PetscInt i, PetscInt j) {
  const double d = cell_div(c, a, i, j);
  return d * d;
}

double cell_shear_rate(const MacGrid& c, Arr a, Arr p, Arr e, PetscInt i, PetscInt j) {
  double s2 = 0;
  for (PetscInt dj = 0; dj < 2; ++dj)
    for (PetscInt di = 0; di < 2; ++di) {
      const double s = vertex_shear(c, a, p, e, i + di, j + dj);
      s2 += 0.25 * s * s;
    }
  const bool compressible = c.cfg.model && c.cfg.model->compressible();
  return std::sqrt(std::max(0.0, cell_normal2(c, a, i, j) - (compressible ? cell_div2(c, a, i, j) : 0.0) + s2));
}

double cell_shear_stress(const MacGrid& c, Arr a, Arr p, Arr e, PetscInt i, PetscInt j) {
  double txy = 0;
  for (PetscInt dj = 0; dj < 2; ++dj)
    for (PetscInt di = 0; di < 2; ++di)
      txy += 0.25 * e[j + dj][i + di][c.sEv] * vertex_shear(c, a, p, e, i + di, j + dj);
  const bool compressible = c.cfg.model && c.cfg.model->compressible();
  const double n2 = std::max(0.0, cell_normal2(c, a, i, j) - (compressible ? cell_div2(c, a, i, j) : 0.0));
  // eta_c^2 (2 Dxx'^2 + 2 Dyy'^2) = (2 eta_c Dxx')^2 = sigma'_xx^2 in 2D (Dyy' = -Dxx').
  const double eta_c = e[j][i][c.sEc];
  return std::sqrt(eta_c * eta_c * n2 + txy * txy);
}

VertexMeans vertex_means(const MacGrid& c, Arr a, Arr p, Arr gl, PetscInt i, PetscInt j) {
  const bool compressible = c.cfg.model && c.cfg.model->compressible();
  VertexMeans m;
  for (PetscInt dj = -1; dj < 1; ++dj)
    for (PetscInt di = -1; di < 1; ++di)
      if (c.cell_exists(i + di, j + dj)) {
        m.normal2 += cell_normal2(c, a, i + di, j + dj) - (compressible ? cell_div2(c, a, i + di, j + dj) : 0.0);
        m.p += p[j + dj][i + di][c.sP];
        m.g += gl[j + dj][i + di][c.sP];
        ++m.count;
      }
  m.normal2 /= m.count;
  m.p /= m.count;
  m.g /= m.count;
  return m;
}

PetscErrorCode refresh_state(MacGrid& c) {
  PetscFunctionBeginUser;
  PetscCall(DMLocalToGlobal(c.dmV, c.Ul, INSERT_VALUES, c.U));
  PetscCall(DMGlobalToLocal(c.dmV, c.U, INSERT_VALUES, c.Ul));
  PetscCall(DMLocalToGlobal(c.dmP, c.Pl, INSERT_VALUES, c.P));
  PetscCall(DMGlobalToLocal(c.dmP, c.P, INSERT_VALUES, c.Pl));
  PetscFunctionReturn(0);
}

double point_viscosity(const MacGrid& c, double gd, double p, double g) {
  return c.cfg.model ? c.cfg.model->viscosity(gd, p, g) : eta_eff(c.cfg.rheology, gd, p);
}

namespace {
// The pressure a compressible model's I is taken at: max(p, p_min) with phi_floor.
double packing_pressure(const MacGrid& c, double p) { return c.phi_floor ? std::max(p, c.cfg.rheology.p_min) : p; }

// Phi(I) of a compressible model at cell shear rate gd and pressure p (at max(p, p_min) with
// phi_floor, continuous across p = 0).
double critical_packing(const MacGrid& c, double gd, double p) {
  const RheologyModel& m = *c.cfg.model;
  return m.packing_fraction(m.inertial_number(gd, packing_pressure(c, p)));
}
}  // namespace

PetscErrorCode compute_coefficients(MacGrid& c) {
  PetscFunctionBeginUser;
  const RheologyModel* model = c.cfg.model.get();
  const bool compressible = model && model->compressible();
  Arr a, p, e, gl, phi, phi_eq, z;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Gl, &gl));
  PetscCall(DMStagVecGetArray(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecGetArray(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecGetArray(c.dmP, c.PhiEql, &phi_eq));
  PetscCall(DMStagVecGetArray(c.dmP, c.Zl, &z));
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      const double gd = cell_shear_rate(c, a, p, e, i, j);
      const double pc = p[j][i][c.sP];
      e[j][i][c.sEc] = point_viscosity(c, gd, pc, gl[j][i][c.sP]);
      if (compressible) {
        const double pf = packing_pressure(c, pc);
        // Phi(I) at the shear rate the viscosity sees (the previous iterate's eta at friction
        // walls). A transported phi (mu_of_I_dilatancy) is the steady solver's field, relaxed
        // towards it there (dilatancy_transport.hpp); every other compressible model's phi is it.
        phi_eq[j][i][c.sP] = critical_packing(c, gd, pc);
        if (!(model->dilatancy_rate() > 0)) phi[j][i][c.sP] = phi_eq[j][i][c.sP];
        // The viscous operator carries 2 eta D = 2 eta D' + eta (div u) 1: the bulk term adds the
        // rest of zeta (div u) 1.
        z[j][i][c.sP] = model->bulk_viscosity(gd, pf) - e[j][i][c.sEc];
      }
    }
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      const double s = vertex_shear(c, a, p, e, i, j);
      const VertexMeans m = vertex_means(c, a, p, gl, i, j);
      e[j][i][c.sEv] = point_viscosity(c, std::sqrt(std::max(0.0, m.normal2) + s * s), m.p, m.g);
    }
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Zl, &z));
  PetscCall(DMStagVecRestoreArray(c.dmP, c.PhiEql, &phi_eq));
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecRestoreArray(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Gl, &gl));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMLocalToGlobal(c.dmC, c.Cl, INSERT_VALUES, c.C));
  PetscCall(DMGlobalToLocal(c.dmC, c.C, INSERT_VALUES, c.Cl));
  if (compressible) {
    PetscCall(refresh_cells(c, c.Phil));
    PetscCall(refresh_cells(c, c.Zl));
  }
  PetscFunctionReturn(0);
}


// L u = div(2 eta D(u)) on the MAC grid (docs/continuum-numerics.md, section "viscous operator"),
// rows of boundary-condition faces zero. Symmetric negative semi-definite.
PetscErrorCode add_viscous_rows(MacGrid& c, DM dm, Mat M, double scale) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h, h2 = h * h;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  Arr e, a, p;
  PetscCall(DMStagVecGetArrayRead(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  Arr z;
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Zl, &z));
  const bool bulk = c.cfg.model && c.cfg.model->compressible();
  // + w Z(ci, cj) div u(ci, cj): the bulk stress (zeta - eta) (div u) of cell (ci, cj), weight w.
  auto add_bulk = [&](Row& R, PetscInt ci, PetscInt cj, double w) {
    if (!bulk) return;
    const double q = w * z[cj][ci][c.sP] / h;
    R.add_u(ci + 1, cj, q);
    R.add_u(ci, cj, -q);
    R.add_v(ci, cj + 1, q);
    R.add_v(ci, cj, -q);
  };
  auto ec = [&](PetscInt i, PetscInt j) { return e[j][i][c.sEc]; };
  auto ev = [&](PetscInt i, PetscInt j) { return e[j][i][c.sEv]; };
  // x-momentum rows
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      DMStagStencil row{DMSTAG_LEFT, i, j, 0, 0};
      Row R{&c, {}, {}, 0};
      if (c.u_wall(i)) {
        R.push(DMSTAG_LEFT, i, j, 0.0);
      } else {
        // + [txx(i, j) - txx(i - 1, j)] / h, txx = 2 eta_c du/dx
        const double wr = 2 * ec(i, j) / h2, wl = 2 * ec(i - 1, j) / h2;
        R.add_u(i + 1, j, wr);
        R.add_u(i, j, -wr - wl);
        R.add_u(i - 1, j, wl);
        // + txy(i, j + 1) / h, txy = eta_v (du/dy + dv/dx); on the open top du/dy = 0
        {
          const double w = ev(i, j + 1) / h2;
          if (j + 1 < ny) {
            R.add_u(i, j + 1, w);
            R.add_u(i, j, -w);
          }
          R.add_v(i, j + 1, w);
          R.add_v(i - 1, j + 1, -w);
        }
        // - txy(i, j) / h; on the base: in the orifice du/dy = 0, elsewhere the wall law beta u
        if (j > 0 || c.vertex_open(i)) {
          const double w = ev(i, j) / h2;
          if (j > 0) {
            R.add_u(i, j, -w);
            R.add_u(i, j - 1, w);
          }
          R.add_v(i, j, -w);
          R.add_v(i - 1, j, w);
        } else {
          const double pw = 0.5 * (p[0][i - 1][c.sP] + p[0][i][c.sP]);
          R.add_u(i, 0, -wall_beta(c, ev(i, 0), a[0][i][c.sU], pw) / h);
        }
      }
      if (!c.u_wall(i)) {
        add_bulk(R, i, j, 1.0 / h);
        add_bulk(R, i - 1, j, -1.0 / h);
      }
      for (PetscInt k = 0; k < R.n; ++k) R.val[k] *= scale;
      PetscCall(DMStagMatSetValuesStencil(dm, M, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  // y-momentum rows
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      DMStagStencil row{DMSTAG_DOWN, i, j, 0, 0};
      Row R{&c, {}, {}, 0};
      if (j == 0 && !c.base_open(i)) {
        R.push(DMSTAG_DOWN, i, j, 0.0);
      } else if (j == 0 || j == ny) {
        // Open face: momentum of the half cell between the face and the cell centre, with
        // tau_yy = 0 on the boundary (dv/dn = 0) and du/dn = 0 in the boundary shear stress.
        const PetscInt jc = j == 0 ? 0 : ny - 1, jn = j == 0 ? 1 : ny - 1;
        const double w = 4 * ec(i, jc) / h2;
        R.add_v(i, jn, w);
        R.add_v(i, j, -w);
        if (!c.periodic() && i + 1 == nx) {
          R.add_v(i, j, -wall_beta(c, ev(nx, j), a[j][i][c.sV], p[jc][i][c.sP]) / h);
        } else {
          const double w2 = ev(i + 1, j) / h2;
          R.add_v(i + 1, j, w2);
          R.add_v(i, j, -w2);
        }
        if (!c.periodic() && i == 0) {
          R.add_v(0, j, -wall_beta(c, ev(0, j), a[j][0][c.sV], p[jc][0][c.sP]) / h);
        } else {
          const double w3 = ev(i, j) / h2;
          R.add_v(i, j, -w3);
          R.add_v(i - 1, j, w3);
        }
      } else {
        // + [tyy(i, j) - tyy(i, j - 1)] / h
        const double wu = 2 * ec(i, j) / h2, wd = 2 * ec(i, j - 1) / h2;
        R.add_v(i, j + 1, wu);
        R.add_v(i, j, -wu);
        R.add_v(i, j, -wd);
        R.add_v(i, j - 1, wd);
        // + txy(i + 1, j) / h
        if (!c.periodic() && i + 1 == nx) {
          const double pw = 0.5 * (p[j - 1][i][c.sP] + p[j][i][c.sP]);
          R.add_v(i, j, -wall_beta(c, ev(nx, j), a[j][i][c.sV], pw) / h);
        } else {
          const double w = ev(i + 1, j) / h2;
          R.add_u(i + 1, j, w);
          R.add_u(i + 1, j - 1, -w);
          R.add_v(i + 1, j, w);
          R.add_v(i, j, -w);
        }
        // - txy(i, j) / h
        if (!c.periodic() && i == 0) {
          const double pw = 0.5 * (p[j - 1][0][c.sP] + p[j][0][c.sP]);
          R.add_v(0, j, -wall_beta(c, ev(0, j), a[j][0][c.sV], pw) / h);
        } else {
          const double w = ev(i, j) / h2;
          R.add_u(i, j, -w);
          R.add_u(i, j - 1, w);
          R.add_v(i, j, -w);
          R.add_v(i - 1, j, w);
        }
      }
      if (j > 0 && j < ny) {
        add_bulk(R, i, j, 1.0 / h);
        add_bulk(R, i, j - 1, -1.0 / h);
      } else if (j == ny) {
        add_bulk(R, i, ny - 1, -2.0 / h);
      } else if (c.base_open(i)) {
        add_bulk(R, i, 0, 2.0 / h);
      }
      for (PetscInt k = 0; k < R.n; ++k) R.val[k] *= scale;
      PetscCall(DMStagMatSetValuesStencil(dm, M, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Zl, &z));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecRestoreArrayRead(c.dmC, c.Cl, &e));
  PetscFunctionReturn(0);
}

PetscErrorCode assemble_viscous(MacGrid& c) {
  PetscFunctionBeginUser;
  PetscCall(MatZeroEntries(c.L));
  PetscCall(add_viscous_rows(c, c.dmV, c.L, 1.0));
  PetscCall(MatAssemblyBegin(c.L, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(c.L, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode destroy_grid(MacGrid& c) {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&c.L));
  Vec* vecs[] = {&c.U, &c.Ul, &c.Yl, &c.Fl, &c.P, &c.Pl, &c.C, &c.Cl, &c.Phil, &c.PhiEql, &c.Gl, &c.Zl};
  for (Vec* v : vecs) PetscCall(VecDestroy(v));
  PetscCall(DMDestroy(&c.dmC));
  PetscCall(DMDestroy(&c.dmP));
  PetscCall(DMDestroy(&c.dmV));
  PetscFunctionReturn(0);
}


PetscErrorCode rhs_explicit(MacGrid& c, Vec Y, Vec F) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h, irho = 1.0 / c.cfg.rho_b;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  const bool per = c.periodic();
  PetscCall(DMGlobalToLocal(c.dmV, Y, INSERT_VALUES, c.Yl));
  Arr a, p, f;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Yl, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  PetscCall(VecSet(c.Fl, 0.0));
  PetscCall(DMStagVecGetArray(c.dmV, c.Fl, &f));
  auto u = [&](PetscInt i, PetscInt j) { return a[j][i][c.sU]; };
  auto v = [&](PetscInt i, PetscInt j) { return a[j][i][c.sV]; };
  // x-momentum: cell fluxes U u at cell (ci, j), vertex fluxes V u at vertex (i, jv)
  auto fxx = [&](PetscInt ci, PetscInt j) {
    const double U = 0.5 * (u(ci, j) + u(ci + 1, j));
    double q;
    if (U >= 0) q = upwind((per || ci - 1 >= 0) ? u(ci - 1, j) : u(ci, j), u(ci, j), u(ci + 1, j));
    else q = upwind((per || ci + 2 <= nx) ? u(ci + 2, j) : u(ci + 1, j), u(ci + 1, j), u(ci, j));
    return U * q;
  };
  auto fxy = [&](PetscInt i, PetscInt jv) {
    const double V = 0.5 * (v(i - 1, jv) + v(i, jv));
    double q;
    if (jv == 0) q = u(i, 0);
    else if (jv == ny) q = u(i, ny - 1);
    else if (V >= 0) q = upwind(jv - 2 >= 0 ? u(i, jv - 2) : u(i, jv - 1), u(i, jv - 1), u(i, jv));
    else q = upwind(jv + 1 <= ny - 1 ? u(i, jv + 1) : u(i, jv), u(i, jv), u(i, jv - 1));
    return V * q;
  };
  auto fyy = [&](PetscInt i, PetscInt cj) {
    const double V = 0.5 * (v(i, cj) + v(i, cj + 1));
    double q;
    if (V >= 0) q = upwind(cj - 1 >= 0 ? v(i, cj - 1) : v(i, cj), v(i, cj), v(i, cj + 1));
    else q = upwind(cj + 2 <= ny ? v(i, cj + 2) : v(i, cj + 1), v(i, cj + 1), v(i, cj));
    return V * q;
  };
  auto fyx = [&](PetscInt iv, PetscInt j) {
    if (!per && (iv == 0 || iv == nx)) return 0.0;
    const double U = 0.5 * (u(iv, j - 1) + u(iv, j));
    double q;
    if (U >= 0) q = upwind((per || iv - 2 >= 0) ? v(iv - 2, j) : v(iv - 1, j), v(iv - 1, j), v(iv, j));
    else q = upwind((per || iv + 1 <= nx - 1) ? v(iv + 1, j) : v(iv, j), v(iv, j), v(iv - 1, j));
    return U * q;
  };
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (c.u_wall(i)) {
        f[j][i][c.sU] = 0;
        continue;
      }
      const double adv = (fxx(i, j) - fxx(i - 1, j) + fxy(i, j + 1) - fxy(i, j)) / h;
      f[j][i][c.sU] = -adv - irho * (p[j][i][c.sP] - p[j][i - 1][c.sP]) / h + c.cfg.gx;
    }
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      if (j == 0 && !c.base_open(i)) {
        f[j][i][c.sV] = 0;
        continue;
      }
      if (j == 0 || j == ny) {
        // Open face, half-cell balance: outflow flux v_b v_b through the boundary, p = 0 there.
        const PetscInt jc = j == 0 ? 0 : ny - 1;
        const double vb = v(i, j), sgn = j == 0 ? 1.0 : -1.0;
        auto fyx_b = [&](PetscInt iv) {
          if (!per && (iv == 0 || iv == nx)) return 0.0;
          const double U = u(iv, jc);
          return U * (U >= 0 ? v(iv - 1, j) : v(iv, j));
        };
        const double adv = sgn * (2 / h) * (fyy(i, jc) - vb * vb) + (fyx_b(i + 1) - fyx_b(i)) / h;
        f[j][i][c.sV] = -adv - sgn * irho * (2 / h) * p[jc][i][c.sP] + c.cfg.gy;
        continue;
      }
      const double adv = (fyy(i, j) - fyy(i, j - 1) + fyx(i + 1, j) - fyx(i, j)) / h;
      f[j][i][c.sV] = -adv - irho * (p[j][i][c.sP] - p[j - 1][i][c.sP]) / h + c.cfg.gy;
    }
  PetscCall(DMStagVecRestoreArray(c.dmV, c.Fl, &f));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Yl, &a));
  PetscCall(DMLocalToGlobal(c.dmV, c.Fl, INSERT_VALUES, F));
  PetscFunctionReturn(0);
}

PetscErrorCode diagnostics(MacGrid& c, Diag& d) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h;
  const PetscInt ny = c.cfg.ny;
  Arr a;
  double loc[3] = {0, 0, 0}, dmax = 0;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
    if (c.ys == 0 && c.base_open(i)) loc[0] -= a[0][i][c.sV] * h;
    if (c.ey) loc[1] -= a[ny][i][c.sV] * h;
  }
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      loc[2] += a[j][i][c.sU] * h * h;
      const double div = (a[j][i + 1][c.sU] - a[j][i][c.sU] + a[j + 1][i][c.sV] - a[j][i][c.sV]) / h;
      dmax = std::max(dmax, std::abs(div));
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  double glob[3];
  PetscCallMPI(MPI_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_SUM, c.comm));
  PetscCallMPI(MPI_Allreduce(&dmax, &d.div_max, 1, MPI_DOUBLE, MPI_MAX, c.comm));
  d.q_out = glob[0];
  d.q_in = glob[1];
  d.q_x = glob[2] / (c.cfg.nx * h);
  PetscCall(VecNorm(c.U, NORM_INFINITY, &d.umax));
  PetscFunctionReturn(0);
}

PetscErrorCode gather(MacGrid& c, SolverOutput& o) {
  PetscFunctionBeginUser;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  const double h = c.cfg.h;
  const std::size_t nc = static_cast<std::size_t>(nx * ny);
  o.nx = nx;
  o.ny = ny;
  o.nux = c.periodic() ? nx : nx + 1;
  o.h = h;
  o.x0 = c.cfg.x0;
  o.y0 = c.cfg.y0;
  constexpr int kCell = 12;
  const std::size_t nu = static_cast<std::size_t>(o.nux * ny), nv = static_cast<std::size_t>(nx * (ny + 1));
  std::vector<double> buf(kCell * nc + nu + nv, 0.0), out(buf.size());
  PetscCall(compute_coefficients(c));
  Arr a, p, e, z, phi, gl;
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Zl, &z));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Gl, &gl));
  PetscCall(DMStagVecGetArrayRead(c.dmC, c.Cl, &e));
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      const std::size_t q = static_cast<std::size_t>(j * nx + i);
      const double dxx = (a[j][i + 1][c.sU] - a[j][i][c.sU]) / h;
      const double dyy = (a[j + 1][i][c.sV] - a[j][i][c.sV]) / h;
      double s2 = 0, txy = 0;
      for (PetscInt dj = 0; dj < 2; ++dj)
        for (PetscInt di = 0; di < 2; ++di) {
          const double s = vertex_shear(c, a, p, e, i + di, j + dj);
          s2 += 0.25 * s * s;
          txy += 0.25 * e[j + dj][i + di][c.sEv] * s;
        }
      const double gd = std::sqrt(2 * dxx * dxx + 2 * dyy * dyy + s2);
      const double pc = p[j][i][c.sP], eta = e[j][i][c.sEc];
      const double bulk = z[j][i][c.sP] * (dxx + dyy);  // (zeta - eta) div u; 0 if incompressible
      const double vals[kCell] = {0.5 * (a[j][i][c.sU] + a[j][i + 1][c.sU]),
                                  0.5 * (a[j][i][c.sV] + a[j + 1][i][c.sV]),
                                  pc,
                                  eta,
                                  gd,
                                  c.cfg.model ? c.cfg.model->inertial_number(gd, pc)
                                              : inertial_number(c.cfg.rheology, gd, pc),
                                  dyy,
                                  pc - 2 * eta * dxx - bulk,
                                  pc - 2 * eta * dyy - bulk,
                                  -txy,
                                  phi[j][i][c.sP],
                                  gl[j][i][c.sP]};
      for (int k = 0; k < kCell; ++k) buf[static_cast<std::size_t>(k) * nc + q] = vals[k];
    }
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i)
      buf[kCell * nc + static_cast<std::size_t>(j * o.nux + i)] = a[j][i][c.sU];
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i)
      buf[kCell * nc + nu + static_cast<std::size_t>(j * nx + i)] = a[j][i][c.sV];
  PetscCall(DMStagVecRestoreArrayRead(c.dmC, c.Cl, &e));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Gl, &gl));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Phil, &phi));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Zl, &z));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &a));
  PetscCallMPI(MPI_Allreduce(buf.data(), out.data(), static_cast<int>(buf.size()), MPI_DOUBLE, MPI_SUM, c.comm));
  std::vector<double>* cell[kCell] = {&o.vx,      &o.vy,       &o.p,        &o.eta,
                                      &o.shear_rate, &o.inertial, &o.dvy_dy, &o.sigma_xx,
                                      &o.sigma_yy, &o.sigma_xy, &o.phi,      &o.fluidity};
  for (int k = 0; k < kCell; ++k)
    cell[k]->assign(out.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k) * nc),
                    out.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k + 1) * nc));
  o.u_faces.assign(out.begin() + static_cast<std::ptrdiff_t>(kCell * nc),
                   out.begin() + static_cast<std::ptrdiff_t>(kCell * nc + nu));
  o.v_faces.assign(out.begin() + static_cast<std::ptrdiff_t>(kCell * nc + nu), out.end());
  PetscFunctionReturn(0);
}

void check(PetscErrorCode ierr, const char* what) {
  if (ierr) throw std::runtime_error(std::string("continuum solver: PETSc/SUNDIALS error in ") + what +
                                     " (code " + std::to_string(static_cast<int>(ierr)) + ")");
}

namespace {
PetscErrorCode any_rank_stopped(const MacGrid& c, bool& stopped) {
  PetscFunctionBeginUser;
  int local = silo::stop_requested(c.cfg.stop) ? 1 : 0, any = local, size = 1;
  PetscCallMPI(MPI_Comm_size(c.comm, &size));
  if (size > 1) PetscCallMPI(MPI_Allreduce(&local, &any, 1, MPI_INT, MPI_MAX, c.comm));
  stopped = any != 0;
  PetscFunctionReturn(0);
}
}  // namespace

void throw_if_stopped(const MacGrid& c, const std::string& where) {
  if (!c.cfg.stop) return;
  bool stopped = false;
  check(any_rank_stopped(c, stopped), "any_rank_stopped");
  if (stopped) {
    std::ostringstream what;
    what << "the continuum solve (" << c.cfg.nx << " x " << c.cfg.ny << " cells of size " << c.cfg.h
         << ") was stopped at " << where;
    throw silo::Interrupted(what.str());
  }
}

double history_at(const std::vector<std::pair<double, double>>& hist, double t) {
  auto it = std::lower_bound(hist.begin(), hist.end(), t,
                             [](const std::pair<double, double>& e, double x) { return e.first < x; });
  if (it == hist.begin()) return it->second;
  if (it == hist.end()) return hist.back().second;
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double w = (t - a.first) / (b.first - a.first);
  return a.second + w * (b.second - a.second);
}
}  // namespace silo::continuum::mac
