// MAC-grid mu(I) solver: DMStag layout, operators, ARKODE IMEX step and projection.
// Notation (docs/continuum-numerics.md): cells (i, j), centre (x0 + (i + 1/2) h, y0 + (j + 1/2) h);
// u(i, j) on the vertical face x0 + i h (DMStag LEFT of element (i, j)); v(i, j) on the horizontal
// face y0 + j h (DOWN of element (i, j)); p, eta_c on cells; eta_v on vertices (DOWN_LEFT).
#include "continuum/solver.hpp"

#include "continuum/mac_grid.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_butcher.h>
#include <nvector/nvector_petsc.h>
#include <petscdmstag.h>
#include <petscksp.h>
#include <petscsnes.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_petscsnes.h>

namespace silo::continuum {

namespace {

// The transient solver's state: the shared MAC grid plus the projection and ARKODE objects.
struct Ctx : mac::MacGrid {
  Vec Uold = nullptr;
  Vec rhs = nullptr, rhsl = nullptr, phi = nullptr, phil = nullptr, rot = nullptr, rotl = nullptr;
  double chi = 1.0;  // weight of the rotational pressure correction
  double t_coef = 0, t_asm = 0, t_ark = 0, t_proj = 0;  // wall seconds per phase (-continuum_profile)
  Mat J = nullptr, Ap = nullptr;
  KSP kspP = nullptr;
  SNES snes = nullptr;
  SUNContext sun = nullptr;
  N_Vector y = nullptr;
  SUNNonlinearSolver nls = nullptr;
  void* ark = nullptr;
  ARKodeButcherTable be = nullptr, bi = nullptr;
  std::string imex = "euler";
};

using namespace mac;

// The transient solver's own vectors and the projection matrix, beside create_grid's.
PetscErrorCode create(Ctx& c) {
  PetscFunctionBeginUser;
  PetscCall(create_grid(c));
  PetscCall(VecDuplicate(c.U, &c.Uold));
  PetscCall(VecDuplicate(c.P, &c.rhs));
  PetscCall(VecDuplicate(c.P, &c.phi));
  PetscCall(DMCreateLocalVector(c.dmP, &c.phil));
  PetscCall(DMCreateLocalVector(c.dmP, &c.rhsl));
  PetscCall(VecDuplicate(c.P, &c.rot));
  PetscCall(DMCreateLocalVector(c.dmP, &c.rotl));
  PetscCall(DMCreateMatrix(c.dmP, &c.Ap));
  PetscFunctionReturn(0);
}

PetscErrorCode check_sun(int flag, const char* what) {
  PetscFunctionBeginUser;
  PetscCheck(flag >= 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "SUNDIALS %s failed with flag %d", what, flag);
  PetscFunctionReturn(0);
}

PetscErrorCode assemble_poisson(Ctx& c) {
  PetscFunctionBeginUser;
  const double ih2 = 1.0 / (c.cfg.h * c.cfg.h);
  const PetscInt ny = c.cfg.ny;
  for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
    for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
      DMStagStencil row{DMSTAG_ELEMENT, i, j, 0, 0};
      DMStagStencil col[5];
      PetscScalar val[5];
      PetscInt n = 1;
      double diag = 0;
      auto nb = [&](PetscInt ii, PetscInt jj) {
        col[n] = DMStagStencil{DMSTAG_ELEMENT, ii, jj, 0, 0};
        val[n] = -ih2;
        diag += ih2;
        ++n;
      };
      if (!c.u_wall(i + 1)) nb(i + 1, j);
      if (!c.u_wall(i)) nb(i - 1, j);
      if (j + 1 < ny) nb(i, j + 1);
      else diag += 2 * ih2;
      if (j > 0) nb(i, j - 1);
      else if (c.base_open(i)) diag += 2 * ih2;
      col[0] = row;
      val[0] = diag;
      PetscCall(DMStagMatSetValuesStencil(c.dmP, c.Ap, 1, &row, n, col, val, INSERT_VALUES));
    }
  PetscCall(MatAssemblyBegin(c.Ap, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(c.Ap, MAT_FINAL_ASSEMBLY));
  PetscCall(MatSetOption(c.Ap, MAT_SPD, PETSC_TRUE));
  PetscFunctionReturn(0);
}

// f_E(u) = -div(u u) - grad p^n / rho_b + g on interior faces, 0 on boundary-condition faces.
int fe_cb(sunrealtype, N_Vector y, N_Vector ydot, void* ud) {
  Ctx* c = static_cast<Ctx*>(ud);
  return rhs_explicit(*c, N_VGetVector_Petsc(y), N_VGetVector_Petsc(ydot)) ? -1 : 0;
}

PetscErrorCode rhs_implicit(Ctx& c, Vec Y, Vec F) {
  PetscFunctionBeginUser;
  PetscCall(MatMult(c.L, Y, F));
  PetscCall(VecScale(F, 1.0 / c.cfg.rho_b));
  PetscFunctionReturn(0);
}

int fi_cb(sunrealtype, N_Vector y, N_Vector ydot, void* ud) {
  Ctx* c = static_cast<Ctx*>(ud);
  return rhs_implicit(*c, N_VGetVector_Petsc(y), N_VGetVector_Petsc(ydot)) ? -1 : 0;
}

// Jacobian of ARKODE's stage system G(z) = z - gamma f_I(z) - ...: J = 1 - gamma L / rho_b.
PetscErrorCode jacobian_cb(SNES, Vec, Mat Jm, Mat Pm, void* ud) {
  PetscFunctionBeginUser;
  Ctx* c = static_cast<Ctx*>(ud);
  sunrealtype gamma = 0;
  PetscCall(check_sun(ARKStepGetCurrentGamma(c->ark, &gamma), "ARKStepGetCurrentGamma"));
  PetscCall(MatCopy(c->L, Pm, SAME_NONZERO_PATTERN));
  PetscCall(MatScale(Pm, -gamma / c->cfg.rho_b));
  PetscCall(MatShift(Pm, 1.0));
  if (Jm != Pm) {
    PetscCall(MatAssemblyBegin(Jm, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(Jm, MAT_FINAL_ASSEMBLY));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode setup_time_integrator(Ctx& c) {
  PetscFunctionBeginUser;
  PetscBool set = PETSC_FALSE;
  char name[64] = "euler";
  PetscCall(PetscOptionsGetString(nullptr, nullptr, "-continuum_imex", name, sizeof(name), &set));
  c.imex = name;
  PetscReal chi = 1.0;
  PetscCall(PetscOptionsGetReal(nullptr, nullptr, "-continuum_rotational", &chi, &set));
  c.chi = chi;
  PetscCall(check_sun(SUNContext_Create(&c.comm, &c.sun), "SUNContext_Create"));
  c.y = N_VMake_Petsc(c.U, c.sun);
  PetscCheck(c.y, c.comm, PETSC_ERR_LIB, "N_VMake_Petsc failed");
  c.ark = ARKStepCreate(fe_cb, fi_cb, 0.0, c.y, c.sun);
  PetscCheck(c.ark, c.comm, PETSC_ERR_LIB, "ARKStepCreate failed");
  PetscCall(check_sun(ARKStepSetUserData(c.ark, &c), "ARKStepSetUserData"));
  if (c.imex == "euler") {
    // IMEX Euler as a two-stage ARK pair: forward Euler for f_E, backward Euler for f_I.
    sunrealtype cc[2] = {0, 1}, Ai[4] = {0, 0, 0, 1}, bi[2] = {0, 1}, Ae[4] = {0, 0, 1, 0}, be[2] = {1, 0};
    c.bi = ARKodeButcherTable_Create(2, 1, 0, cc, Ai, bi, nullptr);
    c.be = ARKodeButcherTable_Create(2, 1, 0, cc, Ae, be, nullptr);
    PetscCall(check_sun(ARKStepSetTables(c.ark, 1, 0, c.bi, c.be), "ARKStepSetTables"));
  } else if (c.imex == "ars222") {
    // Ascher, Ruuth & Spiteri (1997) ARS(2,2,2), stiffly accurate, L-stable implicit part.
    const double g = 1 - std::sqrt(0.5), d = 1 - 1 / (2 * g);
    sunrealtype cc[3] = {0, g, 1};
    sunrealtype Ai[9] = {0, 0, 0, 0, g, 0, 0, 1 - g, g}, bi[3] = {0, 1 - g, g};
    sunrealtype Ae[9] = {0, 0, 0, g, 0, 0, d, 1 - d, 0}, be[3] = {d, 1 - d, 0};
    c.bi = ARKodeButcherTable_Create(3, 2, 0, cc, Ai, bi, nullptr);
    c.be = ARKodeButcherTable_Create(3, 2, 0, cc, Ae, be, nullptr);
    PetscCall(check_sun(ARKStepSetTables(c.ark, 2, 0, c.bi, c.be), "ARKStepSetTables"));
  } else if (c.imex == "ark324") {
    PetscCall(check_sun(ARKStepSetTableNum(c.ark, ARKODE_ARK324L2SA_DIRK_4_2_3, ARKODE_ARK324L2SA_ERK_4_2_3),
                        "ARKStepSetTableNum"));
  } else {
    SETERRQ(c.comm, PETSC_ERR_ARG_WRONG, "-continuum_imex must be euler, ars222 or ark324, not %s", name);
  }
  PetscCall(check_sun(ARKStepSetMaxNumSteps(c.ark, 1000000), "ARKStepSetMaxNumSteps"));
  PetscCall(MatDuplicate(c.L, MAT_DO_NOT_COPY_VALUES, &c.J));
  PetscCall(SNESCreate(c.comm, &c.snes));
  PetscCall(SNESSetOptionsPrefix(c.snes, "visc_"));
  PetscCall(SNESSetJacobian(c.snes, c.J, c.J, jacobian_cb, &c));
  PetscCall(SNESSetFromOptions(c.snes));
  c.nls = SUNNonlinSol_PetscSNES(c.y, c.snes, c.sun);
  PetscCheck(c.nls, c.comm, PETSC_ERR_LIB, "SUNNonlinSol_PetscSNES failed");
  PetscCall(check_sun(ARKStepSetNonlinearSolver(c.ark, c.nls), "ARKStepSetNonlinearSolver"));
  PetscCall(KSPCreate(c.comm, &c.kspP));
  PetscCall(KSPSetOptionsPrefix(c.kspP, "proj_"));
  PetscCall(KSPSetOperators(c.kspP, c.Ap, c.Ap));
  PetscCall(KSPSetFromOptions(c.kspP));
  PetscFunctionReturn(0);
}

// Incremental projection in rotational form (Timmermans; Guermond & Shen): solve
// -div grad phi = -(rho_b / dt) div u* with phi = 0 on the open faces (p = 0 there), then
// u = u* - (dt / rho_b) grad phi and p += phi - chi eta_c div u*. The last term is the viscous part of
// the Cahouet-Chabard approximation of the inverse Schur complement: without it the pressure of a
// viscous-dominated zone (eta dt / (rho h^2) >> 1, the static zones) relaxes only by that ratio per step.
PetscErrorCode project(Ctx& c, double dt) {
  PetscFunctionBeginUser;
  const double h = c.cfg.h, k = dt / c.cfg.rho_b;
  const PetscInt ny = c.cfg.ny;
  PetscCall(DMGlobalToLocal(c.dmV, c.U, INSERT_VALUES, c.Ul));
  Arr a;
  PetscCall(DMStagVecGetArray(c.dmV, c.Ul, &a));
  // rhs = -(rho_b / dt) div u*
  {
    Arr r, q, e;
    PetscCall(DMStagVecGetArray(c.dmP, c.rhsl, &r));
    PetscCall(DMStagVecGetArray(c.dmP, c.rotl, &q));
    PetscCall(DMStagVecGetArrayRead(c.dmC, c.Cl, &e));
    for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
      for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
        const double div = (a[j][i + 1][c.sU] - a[j][i][c.sU] + a[j + 1][i][c.sV] - a[j][i][c.sV]) / h;
        r[j][i][c.sP] = -div / k;
        q[j][i][c.sP] = -c.chi * e[j][i][c.sEc] * div;
      }
    PetscCall(DMStagVecRestoreArrayRead(c.dmC, c.Cl, &e));
    PetscCall(DMStagVecRestoreArray(c.dmP, c.rotl, &q));
    PetscCall(DMStagVecRestoreArray(c.dmP, c.rhsl, &r));
    PetscCall(DMLocalToGlobal(c.dmP, c.rhsl, INSERT_VALUES, c.rhs));
    PetscCall(DMLocalToGlobal(c.dmP, c.rotl, INSERT_VALUES, c.rot));
  }
  PetscCall(KSPSolve(c.kspP, c.rhs, c.phi));
  KSPConvergedReason reason;
  PetscCall(KSPGetConvergedReason(c.kspP, &reason));
  PetscCheck(reason > 0, c.comm, PETSC_ERR_NOT_CONVERGED, "projection KSP diverged (reason %d)",
             static_cast<int>(reason));
  PetscCall(DMGlobalToLocal(c.dmP, c.phi, INSERT_VALUES, c.phil));
  {
    Arr ph;
    PetscCall(DMStagVecGetArrayRead(c.dmP, c.phil, &ph));
    for (PetscInt j = c.ys; j < c.ys + c.ym; ++j)
      for (PetscInt i = c.xs; i < c.xs + c.xm + c.ex; ++i)
        if (!c.u_wall(i)) a[j][i][c.sU] -= k * (ph[j][i][c.sP] - ph[j][i - 1][c.sP]) / h;
    for (PetscInt j = c.ys; j < c.ys + c.ym + c.ey; ++j)
      for (PetscInt i = c.xs; i < c.xs + c.xm; ++i) {
        if (j == 0) {
          if (c.base_open(i)) a[0][i][c.sV] -= k * 2 * ph[0][i][c.sP] / h;
        } else if (j == ny) {
          a[ny][i][c.sV] += k * 2 * ph[ny - 1][i][c.sP] / h;
        } else {
          a[j][i][c.sV] -= k * (ph[j][i][c.sP] - ph[j - 1][i][c.sP]) / h;
        }
      }
    PetscCall(DMStagVecRestoreArrayRead(c.dmP, c.phil, &ph));
  }
  PetscCall(DMStagVecRestoreArray(c.dmV, c.Ul, &a));
  PetscCall(DMLocalToGlobal(c.dmV, c.Ul, INSERT_VALUES, c.U));
  PetscCall(DMGlobalToLocal(c.dmV, c.U, INSERT_VALUES, c.Ul));
  PetscCall(VecAXPY(c.P, 1.0, c.phi));
  PetscCall(VecAXPY(c.P, 1.0, c.rot));
  PetscCall(DMGlobalToLocal(c.dmP, c.P, INSERT_VALUES, c.Pl));
  PetscFunctionReturn(0);
}

PetscErrorCode step(Ctx& c, double t, double dt) {
  PetscFunctionBeginUser;
  PetscLogDouble t0, t1, t2, t3, t4;
  PetscCall(PetscTime(&t0));
  PetscCall(compute_coefficients(c));
  PetscCall(PetscTime(&t1));
  PetscCall(assemble_viscous(c));
  PetscCall(PetscTime(&t2));
  PetscCall(check_sun(ARKStepReset(c.ark, t, c.y), "ARKStepReset"));
  PetscCall(check_sun(ARKStepSetFixedStep(c.ark, dt), "ARKStepSetFixedStep"));
  sunrealtype tret = t;
  PetscCall(check_sun(ARKStepEvolve(c.ark, t + dt, c.y, &tret, ARK_ONE_STEP), "ARKStepEvolve"));
  PetscCall(PetscTime(&t3));
  PetscCall(project(c, dt));
  PetscCall(PetscTime(&t4));
  c.t_coef += t1 - t0;
  c.t_asm += t2 - t1;
  c.t_ark += t3 - t2;
  c.t_proj += t4 - t3;
  PetscFunctionReturn(0);
}

// Cell-centred output fields, gathered onto every rank.
PetscErrorCode describe_solvers(Ctx& c, SolverOutput& o) {
  PetscFunctionBeginUser;
  KSP kv;
  PC pv, pp;
  SNESType st;
  KSPType kt, kpt;
  PCType pt, ppt;
  PetscReal rtol, atol, dtol, prtol, patol;
  PetscInt maxit;
  PetscCall(SNESGetType(c.snes, &st));
  PetscCall(SNESGetKSP(c.snes, &kv));
  PetscCall(KSPGetType(kv, &kt));
  PetscCall(KSPGetPC(kv, &pv));
  PetscCall(PCGetType(pv, &pt));
  PetscCall(KSPGetTolerances(kv, &rtol, &atol, &dtol, &maxit));
  PetscCall(KSPGetType(c.kspP, &kpt));
  PetscCall(KSPGetPC(c.kspP, &pp));
  PetscCall(PCGetType(pp, &ppt));
  PetscCall(KSPGetTolerances(c.kspP, &prtol, &patol, &dtol, &maxit));
  auto num = [](double x) {
    std::ostringstream s;
    s << x;
    return s.str();
  };
  PetscCallCXX(o.solver_options = {{"continuum_imex", c.imex},
                                   {"visc_snes_type", st ? st : ""},
                                   {"visc_ksp_type", kt ? kt : ""},
                                   {"visc_pc_type", pt ? pt : ""},
                                   {"visc_ksp_rtol", num(rtol)},
                                   {"visc_ksp_atol", num(atol)},
                                   {"proj_ksp_type", kpt ? kpt : ""},
                                   {"proj_pc_type", ppt ? ppt : ""},
                                   {"proj_ksp_rtol", num(prtol)},
                                   {"proj_ksp_atol", num(patol)}});
  char* all = nullptr;
  PetscCall(PetscOptionsGetAll(nullptr, &all));
  PetscCallCXX(o.options_database = all ? all : "");
  PetscCall(PetscFree(all));
  PetscFunctionReturn(0);
}

PetscErrorCode destroy(Ctx& c) {
  PetscFunctionBeginUser;
  if (c.ark) ARKStepFree(&c.ark);
  if (c.nls) SUNNonlinSolFree(c.nls);
  c.nls = nullptr;
  if (c.y) N_VDestroy(c.y);
  c.y = nullptr;
  if (c.bi) ARKodeButcherTable_Free(c.bi);
  if (c.be) ARKodeButcherTable_Free(c.be);
  c.bi = c.be = nullptr;
  if (c.sun) SUNContext_Free(&c.sun);
  PetscCall(SNESDestroy(&c.snes));
  PetscCall(KSPDestroy(&c.kspP));
  PetscCall(MatDestroy(&c.J));
  PetscCall(MatDestroy(&c.Ap));
  Vec* vecs[] = {&c.Uold, &c.rhs, &c.rhsl, &c.phi, &c.phil, &c.rot, &c.rotl};
  for (Vec* v : vecs) PetscCall(VecDestroy(v));
  PetscCall(destroy_grid(c));
  PetscFunctionReturn(0);
}

struct Guard {
  Ctx& c;
  ~Guard() { (void)destroy(c); }
};


}  // namespace

std::vector<std::string> insert_petsc_options(
    const std::vector<std::pair<std::string, std::string>>& options) {
  std::vector<std::string> inserted;
  for (const auto& [key, value] : options) {
    const std::string name = key.rfind('-', 0) == 0 ? key : "-" + key;
    PetscBool has = PETSC_FALSE;
    check(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &has), "PetscOptionsHasName");
    if (has) continue;
    check(PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()),
          "PetscOptionsSetValue");
    inserted.push_back(name);
  }
  return inserted;
}

void clear_petsc_options(const std::vector<std::string>& names) {
  for (const auto& n : names) check(PetscOptionsClearValue(nullptr, n.c_str()), "PetscOptionsClearValue");
}

SolverOutput solve(const SolverConfig& cfg, std::ostream& progress) {
  if (cfg.nx < 2 || cfg.ny < 2) throw std::invalid_argument("continuum solver needs at least 2 x 2 cells");
  const auto clock0 = std::chrono::steady_clock::now();
  // Defaults below the case and the command line. The viscous stage system is linear in u (eta is
  // lagged over the step): one Newton step with a basic line search solves it, and SNES reports
  // FNORM_ABS/RELATIVE, which SUNNonlinSol_PetscSNES counts as success (it counts ksponly's
  // CONVERGED_ITS as a failure). Sparse direct solves: the viscous operator has eta contrasts of
  // eta_max / eta_min = 1e4 and AMG (GAMG, BoomerAMG) needed 100-300 Krylov iterations per step on
  // the demo silo; LU with nested dissection costs ~60 ms there. The projection matrix is constant:
  // factored once. In parallel MUMPS does the factorisations.
  int nranks = 1;
  MPI_Comm_size(cfg.self_comm ? PETSC_COMM_SELF : PETSC_COMM_WORLD, &nranks);
  std::vector<std::pair<std::string, std::string>> defaults_list = {
      {"visc_snes_type", "newtonls"},  {"visc_snes_linesearch_type", "basic"},
      {"visc_snes_rtol", "1e-6"},      {"visc_snes_atol", "1e-10"},
      {"visc_snes_max_it", "10"},      {"visc_ksp_type", "preonly"},
      {"visc_pc_type", "lu"},          {"visc_ksp_rtol", "1e-8"},
      {"proj_ksp_type", "preonly"},    {"proj_pc_type", "cholesky"},
      {"proj_ksp_rtol", "1e-10"}};
  if (nranks == 1) {
    defaults_list.push_back({"visc_pc_factor_mat_ordering_type", "nd"});
    defaults_list.push_back({"proj_pc_factor_mat_ordering_type", "nd"});
  } else {
    defaults_list.push_back({"visc_pc_factor_mat_solver_type", "mumps"});
    defaults_list.push_back({"proj_pc_factor_mat_solver_type", "mumps"});
  }
  const auto defaults = insert_petsc_options(defaults_list);
  Ctx c;
  c.cfg = cfg;
  c.comm = cfg.self_comm ? PETSC_COMM_SELF : PETSC_COMM_WORLD;
  SolverOutput o;
  {
    Guard guard{c};
    check(create(c), "create");
    check(init_state(c), "init_state");
    check(assemble_poisson(c), "assemble_poisson");
    check(compute_coefficients(c), "compute_coefficients");
    check(assemble_viscous(c), "assemble_viscous");
    check(setup_time_integrator(c), "setup_time_integrator");
    clear_petsc_options(defaults);
    int rank = 0;
    MPI_Comm_rank(c.comm, &rank);
    const bool open_base = cfg.orifice_half > 0;
    double t = 0, dt = 0;
    Diag d;
    check(diagnostics(c, d), "diagnostics");
    o.q_history.emplace_back(0.0, open_base ? d.q_out : d.q_x);
    KSP kv;
    check(SNESGetKSP(c.snes, &kv), "SNESGetKSP");
    while (t < cfg.t_max * (1 - 1e-12) && o.steps < cfg.max_steps) {
      if (cfg.stop) {  // a stop request ends the solve between steps (silo::Interrupted; the guard destroys)
        std::ostringstream where;
        where << "time step " << o.steps + 1 << " (t = " << t << ")";
        throw_if_stopped(c, where.str());
      }
      const double dt_cfl = d.umax > 0 ? cfg.cfl * cfg.h / d.umax : cfg.dt_max;
      dt = std::min({cfg.dt_max, dt_cfl, dt > 0 ? 1.2 * dt : cfg.dt_max, cfg.t_max - t});
      check(VecCopy(c.U, c.Uold), "VecCopy");
      check(step(c, t, dt), "step");
      t += dt;
      ++o.steps;
      PetscInt its = 0;
      check(KSPGetIterationNumber(c.kspP, &its), "KSPGetIterationNumber");
      o.proj_iterations += its;
      check(KSPGetResidualNorm(c.kspP, &o.proj_residual), "KSPGetResidualNorm");
      check(KSPGetIterationNumber(kv, &its), "KSPGetIterationNumber");
      o.visc_iterations += its;
      check(KSPGetResidualNorm(kv, &o.visc_residual), "KSPGetResidualNorm");
      check(VecAXPY(c.Uold, -1.0, c.U), "VecAXPY");
      double du = 0;
      check(VecNorm(c.Uold, NORM_INFINITY, &du), "VecNorm");
      check(diagnostics(c, d), "diagnostics");
      const double m = open_base ? d.q_out : d.q_x;
      o.q_history.emplace_back(t, m);
      const double scale = std::max(d.umax, 1e-300);
      o.du_dt_rel = du / (dt * scale);
      o.div_max_rel = d.div_max * cfg.h / scale;
      o.q_out = d.q_out;
      o.mass_out = cfg.rho_b * d.q_out;
      o.mass_in = cfg.rho_b * d.q_in;
      o.q_in = d.q_in;
      o.t = t;
      if (t >= cfg.steady_window) {
        const double mw = history_at(o.q_history, t - cfg.steady_window);
        o.steadiness = std::abs(m - mw) / (cfg.steady_window * std::max(std::abs(m), 1e-300));
      } else {
        o.steadiness = INFINITY;
      }
      const bool done = t >= 2 * cfg.steady_window && o.steadiness < cfg.steady_tolerance &&
                        o.div_max_rel < cfg.div_tolerance &&
                        (cfg.velocity_tolerance <= 0 || o.du_dt_rel < cfg.velocity_tolerance);
      if (rank == 0 && cfg.progress_every > 0 && (o.steps % cfg.progress_every == 0 || done)) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "continuum step %6lld t %8.3f dt %.3e  Q %.6e  steadiness %.2e  div %.1e  du/dt %.1e\n",
                      static_cast<long long>(o.steps), t, dt, m, o.steadiness, o.div_max_rel, o.du_dt_rel);
        progress << line << std::flush;
      }
      if (done) {
        o.converged = true;
        break;
      }
    }
    PetscBool prof = PETSC_FALSE;
    check(PetscOptionsHasName(nullptr, nullptr, "-continuum_profile", &prof), "PetscOptionsHasName");
    if (prof && rank == 0)
      progress << "continuum profile [s]: coefficients " << c.t_coef << ", viscous assembly " << c.t_asm
               << ", ARKODE step (advection + viscous solve) " << c.t_ark << ", projection " << c.t_proj
               << "\n";
    check(gather(c, o), "gather");
    check(describe_solvers(c, o), "describe_solvers");
  }
  o.imex_table = c.imex;
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
  return o;
}

}  // namespace silo::continuum