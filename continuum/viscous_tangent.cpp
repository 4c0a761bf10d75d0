// Newton tangent of the viscous operator (viscous_tangent.hpp; docs/continuum-numerics.md
// section 13). The stress points and their weights in each momentum row are those of
// mac_grid.cpp's add_viscous_rows; the shear rates those of compute_coefficients.
#include "continuum/viscous_tangent.hpp"

#include <algorithm>
#include <cmath>

namespace silo::continuum::mac {

namespace {

using TangentRow = RowN<128>;

// d eta / d(gammadot^2) = (d eta / d gammadot) / (2 gammadot) and d eta / d p at one stress point.
struct Slope {
  double per_gd2 = 0, dp = 0;
};

struct Tangent {
  MacGrid& c;
  Arr a, p, e, gl;
  bool compressible, pressure;
  double h;

  double u(PetscInt i, PetscInt j) const { return a[j][i][c.sU]; }
  double v(PetscInt i, PetscInt j) const { return a[j][i][c.sV]; }
  bool side_wall(PetscInt i) const { return !c.periodic() && (i == 0 || i == c.cfg.nx); }

  Slope slope(double gd, double pp, double g) const {
    Slope s;
    if (gd > 0) {
      const double dg = 1e-6 * gd;
      s.per_gd2 = (point_viscosity(c, gd + dg, pp, g) - point_viscosity(c, gd - dg, pp, g)) / (2 * dg) / (2 * gd);
    }
    // eta jumps to eta_min at p <= 0 (unconfined): one-sided there, nothing for p <= 0.
    if (pp > 0) {
      const double dq = 1e-6 * pp;
      s.dp = (point_viscosity(c, gd, pp + dq, g) - point_viscosity(c, gd, pp - dq, g)) / (2 * dq);
    }
    return s;
  }

  // Deviatoric normal strain rates of cell (i, j).
  double dxx(PetscInt i, PetscInt j) const {
    const double d = (u(i + 1, j) - u(i, j)) / h;
    return compressible ? d - 0.5 * cell_div(c, a, i, j) : d;
  }
  double dyy(PetscInt i, PetscInt j) const {
    const double d = (v(i, j + 1) - v(i, j)) / h;
    return compressible ? d - 0.5 * cell_div(c, a, i, j) : d;
  }

  // R += w d(2 Dxx^2 + 2 Dyy^2 - [compressible] (div u)^2) / d(u, v) of cell (i, j).
  void normal2_grad(TangentRow& R, PetscInt i, PetscInt j, double w) const {
    const double ex = (u(i + 1, j) - u(i, j)) / h, ey = (v(i, j + 1) - v(i, j)) / h;
    const double dv = compressible ? ex + ey : 0.0;
    const double gx = (4 * ex - 2 * dv) / h, gy = (4 * ey - 2 * dv) / h;
    R.add_u(i + 1, j, w * gx);
    R.add_u(i, j, -w * gx);
    R.add_v(i, j + 1, w * gy);
    R.add_v(i, j, -w * gy);
  }

  // R += w dS / d(u, v) of vertex (i, j), S as mac::vertex_shear computes it (the wall closures
  // differentiated in the tangential velocity at a fixed eta_v).
  void shear_grad(TangentRow& R, PetscInt i, PetscInt j, double w) const {
    const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
    const WallLaw& wall = *c.cfg.wall;
    const double eta_v = e[j][i][c.sEv];
    auto pc = [&](PetscInt ii, PetscInt jj) { return p[jj][ii][c.sP]; };
    auto wall_slope = [&](double ut, double pw) {
      const double d = 1e-6 * (std::abs(ut) + 1e-6);
      return (wall.wall_shear_rate(eta_v, h, ut + d, pw) - wall.wall_shear_rate(eta_v, h, ut - d, pw)) / (2 * d);
    };
    if (side_wall(i)) {
      const PetscInt ic = i == 0 ? 0 : nx - 1;
      if (j == 0 && !c.base_open(ic)) return;
      const double pw = j == ny ? pc(ic, ny - 1) : j == 0 ? pc(ic, 0) : 0.5 * (pc(ic, j - 1) + pc(ic, j));
      R.add_v(ic, j, (i == 0 ? w : -w) * wall_slope(v(ic, j), pw));
      return;
    }
    if (j == 0 && !c.vertex_open(i)) {
      R.add_u(i, 0, w * wall_slope(u(i, 0), 0.5 * (pc(i - 1, 0) + pc(i, 0))));
      return;
    }
    if (j > 0 && j < ny) {
      R.add_u(i, j, w / h);
      R.add_u(i, j - 1, -w / h);
    }
    R.add_v(i, j, w / h);
    R.add_v(i - 1, j, -w / h);
  }

  // The wall traction tau = beta(eta_v, u_t, p_w) u_t enters its row as -tau / h; the Picard matrix
  // has -beta / h on u_t. Adds w' (d tau / d u_t - beta) on the u_t column and w' d tau / d p_w
  // (p_w the mean of the cells pc0, pc1) with w' = -w / h (eta_v held fixed).
  template <class AddUt>
  void wall_grad(TangentRow& R, double eta_v, double ut, PetscInt i0, PetscInt j0, PetscInt i1, PetscInt j1,
                 double w, AddUt add_ut) const {
    const WallLaw& wall = *c.cfg.wall;
    const double pw = 0.5 * (p[j0][i0][c.sP] + p[j1][i1][c.sP]);
    auto tau = [&](double uu, double pp) { return wall.beta(eta_v, h, uu, pp) * uu; };
    const double du = 1e-6 * (std::abs(ut) + 1e-6);
    const double dtau_du = (tau(ut + du, pw) - tau(ut - du, pw)) / (2 * du);
    add_ut(-w / h * (dtau_du - wall.beta(eta_v, h, ut, pw)));
    if (pressure && pw > 0) {
      const double dp = 1e-6 * pw;
      const double dtau_dp = (tau(ut, pw + dp) - tau(ut, pw - dp)) / (2 * dp);
      R.add_p(i0, j0, -0.5 * w / h * dtau_dp);
      R.add_p(i1, j1, -0.5 * w / h * dtau_dp);
    }
  }

  // R += w d eta_c / d(u, v, p) of cell (i, j).
  void cell_eta_grad(TangentRow& R, PetscInt i, PetscInt j, double w) const {
    const double gd = cell_shear_rate(c, a, p, e, i, j);
    const Slope s = slope(gd, p[j][i][c.sP], gl[j][i][c.sP]);
    if (s.per_gd2 != 0) {
      const double k = w * s.per_gd2;
      normal2_grad(R, i, j, k);
      for (PetscInt dj = 0; dj < 2; ++dj)
        for (PetscInt di = 0; di < 2; ++di)
          shear_grad(R, i + di, j + dj, k * 0.5 * vertex_shear(c, a, p, e, i + di, j + dj));
    }
    if (s.dp != 0 && pressure) R.add_p(i, j, w * s.dp);
  }

  // R += w d eta_v / d(u, v, p) of vertex (i, j).
  void vertex_eta_grad(TangentRow& R, PetscInt i, PetscInt j, double w) const {
    const VertexMeans m = vertex_means(c, a, p, gl, i, j);
    const double n2 = m.normal2;
    const int count = m.count;
    const double sv = vertex_shear(c, a, p, e, i, j);
    const Slope s = slope(std::sqrt(std::max(0.0, n2) + sv * sv), m.p, m.g);
    for (PetscInt dj = -1; dj < 1; ++dj)
      for (PetscInt di = -1; di < 1; ++di)
        if (c.cell_exists(i + di, j + dj)) {
          if (s.per_gd2 != 0 && n2 > 0) normal2_grad(R, i + di, j + dj, w * s.per_gd2 / count);
          if (s.dp != 0 && pressure) R.add_p(i + di, j + dj, w * s.dp / count);
        }
    if (s.per_gd2 != 0) shear_grad(R, i, j, w * s.per_gd2 * 2 * sv);
  }
};

}  // namespace

PetscErrorCode add_viscous_tangent_rows(MacGrid& c, DM dm, Mat M, double scale, bool pressure, bool walls) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h;
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  const bool compressible = c.cfg.model && c.cfg.model->compressible();
  Tangent t{c, nullptr, nullptr, nullptr, nullptr, compressible, pressure, h};
  PetscCall(DMStagVecGetArrayRead(c.dmC, c.Cl, &t.e));
  PetscCall(DMStagVecGetArrayRead(c.dmV, c.Ul, &t.a));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Pl, &t.p));
  PetscCall(DMStagVecGetArrayRead(c.dmP, c.Gl, &t.gl));
  const double w = scale / h;
  auto shear = [&](PetscInt i, PetscInt j) { return vertex_shear(c, t.a, t.p, t.e, i, j); };
  // x-momentum rows: [sxx(i) - sxx(i - 1) + sxy(i, j + 1) - sxy(i, j)] / h
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (c.u_wall(i)) continue;
      TangentRow R{&c, {}, {}, 0};
      PetscCallCXX(t.cell_eta_grad(R, i, j, w * 2 * t.dxx(i, j)));
      PetscCallCXX(t.cell_eta_grad(R, i - 1, j, -w * 2 * t.dxx(i - 1, j)));
      PetscCallCXX(t.vertex_eta_grad(R, i, j + 1, w * shear(i, j + 1)));
      if (j > 0 || c.vertex_open(i))
        PetscCallCXX(t.vertex_eta_grad(R, i, j, -w * shear(i, j)));
      else if (walls)
        PetscCallCXX(t.wall_grad(R, t.e[0][i][c.sEv], t.u(i, 0), i - 1, 0, i, 0, scale,
                                 [&](double x) { R.add_u(i, 0, x); }));
      DMStagStencil row{DMSTAG_LEFT, i, j, 0, 0};
      PetscCall(DMStagMatSetValuesStencil(dm, M, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  // y-momentum rows: [syy(j) - syy(j - 1) + sxy(i + 1, j) - sxy(i, j)] / h; open faces the
  // half-cell balance with sgn (2 / h) syy of the adjacent cell and S = dv/dx at both vertices.
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      if (j == 0 && !c.base_open(i)) continue;
      TangentRow R{&c, {}, {}, 0};
      const bool right_wall = !c.periodic() && i + 1 == nx, left_wall = !c.periodic() && i == 0;
      if (j == 0 || j == ny) {
        const PetscInt jc = j == 0 ? 0 : ny - 1;
        const double sgn = j == 0 ? 1.0 : -1.0;
        PetscCallCXX(t.cell_eta_grad(R, i, jc, sgn * 2 * w * 2 * t.dyy(i, jc)));
        if (!right_wall) PetscCallCXX(t.vertex_eta_grad(R, i + 1, j, w * (t.v(i + 1, j) - t.v(i, j)) / h));
        if (!left_wall) PetscCallCXX(t.vertex_eta_grad(R, i, j, -w * (t.v(i, j) - t.v(i - 1, j)) / h));
        if (right_wall && walls)
          PetscCallCXX(t.wall_grad(R, t.e[j][nx][c.sEv], t.v(i, j), i, jc, i, jc, scale,
                                   [&](double x) { R.add_v(i, j, x); }));
        if (left_wall && walls)
          PetscCallCXX(t.wall_grad(R, t.e[j][0][c.sEv], t.v(0, j), 0, jc, 0, jc, scale,
                                   [&](double x) { R.add_v(0, j, x); }));
      } else {
        PetscCallCXX(t.cell_eta_grad(R, i, j, w * 2 * t.dyy(i, j)));
        PetscCallCXX(t.cell_eta_grad(R, i, j - 1, -w * 2 * t.dyy(i, j - 1)));
        if (!right_wall) PetscCallCXX(t.vertex_eta_grad(R, i + 1, j, w * shear(i + 1, j)));
        if (!left_wall) PetscCallCXX(t.vertex_eta_grad(R, i, j, -w * shear(i, j)));
        if (right_wall && walls)
          PetscCallCXX(t.wall_grad(R, t.e[j][nx][c.sEv], t.v(i, j), i, j - 1, i, j, scale,
                                   [&](double x) { R.add_v(i, j, x); }));
        if (left_wall && walls)
          PetscCallCXX(t.wall_grad(R, t.e[j][0][c.sEv], t.v(0, j), 0, j - 1, 0, j, scale,
                                   [&](double x) { R.add_v(0, j, x); }));
      }
      DMStagStencil row{DMSTAG_DOWN, i, j, 0, 0};
      PetscCall(DMStagMatSetValuesStencil(dm, M, 1, &row, R.n, R.col, R.val, ADD_VALUES));
    }
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Gl, &t.gl));
  PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.Pl, &t.p));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, c.Ul, &t.a));
  PetscCall(DMStagVecRestoreArrayRead(c.dmC, c.Cl, &t.e));
  PetscFunctionReturn(0);
}

}  // namespace silo::continuum::mac
