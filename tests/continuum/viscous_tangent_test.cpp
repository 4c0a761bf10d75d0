// The Newton tangent of the viscous operator (continuum/viscous_tangent.hpp) against central finite
// differences of the viscous force F(u, p) = L(eta(u, p)) u on a small silo with a smooth, nonzero
// velocity field: (L + T) dX must equal (F(X + e dX) - F(X - e dX)) / (2 e) on every momentum row
// whose stencil does not reach a wall stress point (the wall traction is lagged by design). The
// central difference of a smooth F has error O(e^2 F''') ~ 1e-10 relative at e = 1e-5 (the model's
// own eta derivative is a central difference with relative step 1e-6, error ~1e-12): the 1e-6
// tolerance leaves room for round-off (~1e-16 / e^2 relative) and nothing else; a wrong sign or a
// missing stress point is an O(1) error. A second check: the Picard operator alone misses the
// tangent by O(1) on the same rows (so the test can fail).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <petscdmstag.h>

#include "continuum/mac_grid.hpp"
#include "continuum/rheology_model.hpp"
#include "continuum/viscous_tangent.hpp"

namespace sc = silo::continuum;
namespace mac = silo::continuum::mac;

namespace {

struct Fixture {
  mac::MacGrid g;
  DM dmS = nullptr;
  PetscInt tU = 0, tV = 0, tP = 0;
  ~Fixture() {
    (void)DMDestroy(&dmS);
    (void)mac::destroy_grid(g);
  }
};

sc::SolverConfig silo_config() {
  sc::SolverConfig c;
  c.nx = 12;
  c.ny = 14;
  c.h = 1.0;
  c.x0 = -6;
  c.y0 = 0;
  c.orifice_half = 3;
  c.wall = sc::make_coulomb_wall(0.4);
  silo::RheologySpec s;
  s.eta_min = 1e-3;
  s.eta_max = 1e5;  // no clamp in the flowing field below: eta is smooth there
  s.p_min = 1e-6;
  c.rheology = sc::make_rheology(s);
  c.progress_every = 0;
  return c;
}

// A smooth field with every interior face nonzero and no symmetry (so that no shear rate vanishes).
double u_field(double x, double y) { return 0.3 * std::sin(0.4 * x + 0.2) * std::cos(0.3 * y) + 0.05 * x; }
double v_field(double x, double y) { return -0.5 - 0.2 * std::cos(0.35 * x) * std::sin(0.25 * y + 0.1) + 0.01 * y; }

PetscErrorCode set_state(Fixture& f, double eps, Vec dXl) {
  PetscFunctionBeginUser;
  mac::MacGrid& c = f.g;
  mac::Arr a, p, d;
  PetscCall(DMStagVecGetArray(c.dmV, c.Ul, &a));
  PetscCall(DMStagVecGetArray(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecGetArrayRead(f.dmS, dXl, &d));
  const double h = c.cfg.h;
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      const double x = c.cfg.x0 + i * h, y = c.cfg.y0 + j * h;
      if (j < c.ys + c.ym)
        a[j][i][c.sU] = c.u_wall(i) ? 0.0 : u_field(x, y + 0.5 * h) + eps * d[j][i][f.tU];
      if (i < c.xs + c.xm)
        a[j][i][c.sV] = (j == 0 && !c.base_open(i)) ? 0.0 : v_field(x + 0.5 * h, y) + eps * d[j][i][f.tV];
      if (i < c.xs + c.xm && j < c.ys + c.ym)
        p[j][i][c.sP] = 0.84 * (c.cfg.ny - j - 0.5) * h * (1 + 0.1 * std::sin(0.5 * i)) + eps * d[j][i][f.tP];
    }
  PetscCall(DMStagVecRestoreArrayRead(f.dmS, dXl, &d));
  PetscCall(DMStagVecRestoreArray(c.dmP, c.Pl, &p));
  PetscCall(DMStagVecRestoreArray(c.dmV, c.Ul, &a));
  PetscCall(mac::refresh_state(c));
  PetscFunctionReturn(0);
}

// F = L(eta(u, p)) u at the state X + eps dX, the wall vertices' lagged eta_v taken from C0.
PetscErrorCode viscous_force(Fixture& f, double eps, Vec dXl, Vec C0, Vec F) {
  PetscFunctionBeginUser;
  PetscCall(set_state(f, eps, dXl));
  PetscCall(VecCopy(C0, f.g.Cl));
  PetscCall(mac::compute_coefficients(f.g));
  PetscCall(mac::assemble_viscous(f.g));
  PetscCall(MatMult(f.g.L, f.g.U, F));
  PetscFunctionReturn(0);
}

struct Errors {
  double tangent = 0, picard = 0, scale = 0;
  int rows = 0;
};

PetscErrorCode compare(Fixture& f, Errors& out) {
  PetscFunctionBeginUser;
  mac::MacGrid& c = f.g;
  PetscCall(mac::create_grid(c));
  PetscCall(DMStagCreateCompatibleDMStag(c.dmV, 0, 1, 1, 0, &f.dmS));
  PetscCall(DMSetUp(f.dmS));
  PetscCall(DMStagGetLocationSlot(f.dmS, DMSTAG_LEFT, 0, &f.tU));
  PetscCall(DMStagGetLocationSlot(f.dmS, DMSTAG_DOWN, 0, &f.tV));
  PetscCall(DMStagGetLocationSlot(f.dmS, DMSTAG_ELEMENT, 0, &f.tP));
  PetscCall(mac::init_state(c));
  Vec dX, dXl, zero, C0, Fp, Fm, J, Jl;
  PetscCall(DMCreateGlobalVector(f.dmS, &dX));
  PetscCall(DMCreateLocalVector(f.dmS, &dXl));
  PetscCall(VecDuplicate(dXl, &zero));
  PetscCall(VecSet(zero, 0.0));
  PetscCall(VecDuplicate(dX, &J));
  PetscCall(DMCreateLocalVector(f.dmS, &Jl));
  // dX: deterministic pseudo-random directions in u, v and p
  {
    mac::Arr d;
    PetscCall(DMStagVecGetArray(f.dmS, dXl, &d));
    unsigned s = 12345u;
    auto rnd = [&s]() {
      s = s * 1103515245u + 12345u;
      return static_cast<double>((s >> 8) & 0xffff) / 65535.0 - 0.5;
    };
    for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
      for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
        if (j < c.ys + c.ym) d[j][i][f.tU] = c.u_wall(i) ? 0.0 : 0.1 * rnd();
        if (i < c.xs + c.xm) d[j][i][f.tV] = (j == 0 && !c.base_open(i)) ? 0.0 : 0.1 * rnd();
        if (i < c.xs + c.xm && j < c.ys + c.ym) d[j][i][f.tP] = rnd();
      }
    PetscCall(DMStagVecRestoreArray(f.dmS, dXl, &d));
    PetscCall(DMLocalToGlobal(f.dmS, dXl, INSERT_VALUES, dX));
    PetscCall(DMGlobalToLocal(f.dmS, dX, INSERT_VALUES, dXl));
  }
  // The base state and its coefficients (twice: the wall vertices' lagged eta_v settles).
  PetscCall(set_state(f, 0.0, zero));
  PetscCall(mac::compute_coefficients(c));
  PetscCall(mac::compute_coefficients(c));
  PetscCall(VecDuplicate(c.Cl, &C0));
  PetscCall(VecCopy(c.Cl, C0));
  PetscCall(VecDuplicate(c.U, &Fp));
  PetscCall(VecDuplicate(c.U, &Fm));
  Mat B, P;
  PetscCall(DMSetMatrixPreallocateOnly(f.dmS, PETSC_TRUE));
  PetscCall(DMCreateMatrix(f.dmS, &B));
  PetscCall(DMCreateMatrix(f.dmS, &P));
  PetscCall(MatSetOption(B, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  PetscCall(MatSetOption(P, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE));
  PetscCall(mac::add_viscous_rows(c, f.dmS, B, 1.0));
  PetscCall(mac::add_viscous_tangent_rows(c, f.dmS, B, 1.0));
  PetscCall(mac::add_viscous_rows(c, f.dmS, P, 1.0));
  for (Mat M : {B, P}) {
    PetscCall(MatAssemblyBegin(M, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(M, MAT_FINAL_ASSEMBLY));
  }
  const double eps = 1e-5;
  PetscCall(viscous_force(f, eps, dXl, C0, Fp));
  PetscCall(viscous_force(f, -eps, dXl, C0, Fm));
  PetscCall(VecAXPY(Fp, -1.0, Fm));
  PetscCall(VecScale(Fp, 0.5 / eps));  // the finite-difference directional derivative
  Vec Fl, Pl;
  PetscCall(DMCreateLocalVector(c.dmV, &Fl));
  PetscCall(DMGlobalToLocal(c.dmV, Fp, INSERT_VALUES, Fl));
  PetscCall(VecDuplicate(Jl, &Pl));
  PetscCall(MatMult(B, dX, J));
  PetscCall(DMGlobalToLocal(f.dmS, J, INSERT_VALUES, Jl));
  PetscCall(MatMult(P, dX, J));
  PetscCall(DMGlobalToLocal(f.dmS, J, INSERT_VALUES, Pl));
  mac::Arr fd, jt, jp;
  PetscCall(DMStagVecGetArrayRead(c.dmV, Fl, &fd));
  PetscCall(DMStagVecGetArrayRead(f.dmS, Jl, &jt));
  PetscCall(DMStagVecGetArrayRead(f.dmS, Pl, &jp));
  // Rows whose stencil (two cells around the face) stays off the side walls and the base.
  const PetscInt nx = c.cfg.nx, ny = c.cfg.ny;
  auto away = [&](PetscInt i, PetscInt j) { return i >= 3 && i <= nx - 3 && j >= 3 && j <= ny - 1; };
  for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i) {
      if (!away(i, j)) continue;
      auto take = [&](double exact, double tangent, double picard) {
        out.tangent = std::max(out.tangent, std::abs(tangent - exact));
        out.picard = std::max(out.picard, std::abs(picard - exact));
        out.scale = std::max(out.scale, std::abs(exact));
        ++out.rows;
      };
      if (j < c.ys + c.ym) take(fd[j][i][c.sU], jt[j][i][f.tU], jp[j][i][f.tU]);
      if (i < c.xs + c.xm) take(fd[j][i][c.sV], jt[j][i][f.tV], jp[j][i][f.tV]);
    }
  PetscCall(DMStagVecRestoreArrayRead(f.dmS, Pl, &jp));
  PetscCall(DMStagVecRestoreArrayRead(f.dmS, Jl, &jt));
  PetscCall(DMStagVecRestoreArrayRead(c.dmV, Fl, &fd));
  Vec vecs[] = {dX, dXl, zero, C0, Fp, Fm, J, Jl, Fl, Pl};
  for (Vec& v : vecs) PetscCall(VecDestroy(&v));
  PetscCall(MatDestroy(&B));
  PetscCall(MatDestroy(&P));
  PetscFunctionReturn(0);
}

TEST(ViscousTangent, MatchesFiniteDifferencesOfTheViscousForceAwayFromWalls) {
  Fixture f;
  f.g.cfg = silo_config();
  f.g.comm = PETSC_COMM_SELF;
  Errors e;
  ASSERT_EQ(compare(f, e), 0);
  ASSERT_GT(e.rows, 100);
  ASSERT_GT(e.scale, 0);
  std::printf("tangent error %.3e, Picard error %.3e, scale %.3e over %d rows\n", e.tangent, e.picard, e.scale, e.rows);
  EXPECT_LT(e.tangent / e.scale, 1e-6) << "tangent error " << e.tangent << " of " << e.scale;
  // The Picard operator alone misses the eta(u, p) dependence by O(1).
  EXPECT_GT(e.picard / e.scale, 1e-2) << "Picard error " << e.picard << " of " << e.scale;
}

}  // namespace
