// The fluidity solve of the nonlocal model (docs/continuum-numerics.md section 10). Row (i, j) of
//   (h^2 / xi^2) g_c + sum_faces w_f (g_c - g_f) = (h^2 / xi^2) g_loc + sum_dirichlet 2 g_b
// is g - xi^2 lap g = g_loc times h^2 / xi^2, with the 5-point Laplacian of cell-centred finite
// volumes: an interior face couples the two cells (w = 1), a wall face carries no flux (dg/dn = 0),
// an open face with the "local" condition has g = g_b on the face, taken through a ghost cell
// g_ghost = 2 g_b - g_c (w = 2, second order). The matrix is symmetric with a positive diagonal
// excess h^2 / xi^2: SPD, so Cholesky (default) or CG apply.
#include "continuum/fluidity.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <petscksp.h>

#include "continuum/solver.hpp"  // insert_petsc_options, clear_petsc_options

namespace silo::continuum {

namespace {

void check(PetscErrorCode ierr, const char* what) {
  if (ierr)
    throw std::runtime_error(std::string("fluidity solve: PETSc error in ") + what + " (code " +
                             std::to_string(static_cast<int>(ierr)) + ")");
}

// The faces of one cell: a neighbour cell index, a wall (-1) or an open face (-2).
constexpr int kWall = -1;
constexpr int kOpen = -2;

}  // namespace

struct FluiditySolver::Impl {
  FluidityGrid grid;
  FluidityStats stats;
  Mat A = nullptr;
  Vec b = nullptr, x = nullptr, r = nullptr;
  KSP ksp = nullptr;
  std::vector<int> faces;  // 4 per cell: west, east, south, north

  int cells() const { return grid.nx * grid.ny; }

  void build_faces() {
    const int nx = grid.nx, ny = grid.ny;
    faces.assign(static_cast<std::size_t>(4 * nx * ny), kWall);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        int* f = &faces[static_cast<std::size_t>(4 * (j * nx + i))];
        if (i > 0) f[0] = j * nx + i - 1;
        else if (grid.periodic_x) f[0] = j * nx + nx - 1;
        if (i < nx - 1) f[1] = j * nx + i + 1;
        else if (grid.periodic_x) f[1] = j * nx;
        const double xc = grid.x0 + (i + 0.5) * grid.h;
        if (j > 0) f[2] = (j - 1) * nx + i;
        else if (std::abs(xc) < grid.orifice_half) f[2] = kOpen;
        if (j < ny - 1) f[3] = (j + 1) * nx + i;
        else if (grid.open_top) f[3] = kOpen;
        // A neighbour that is the cell itself (periodic, nx = 1) carries no flux.
        for (int k = 0; k < 2; ++k)
          if (f[k] == j * nx + i) f[k] = kWall;
      }
  }

  PetscErrorCode create() {
    PetscFunctionBeginUser;
    const PetscInt n = cells();
    PetscCall(MatCreateSeqAIJ(PETSC_COMM_SELF, n, n, 5, nullptr, &A));
    // The pattern is fixed: every solve inserts the same entries (zeros included).
    PetscCall(MatSetOption(A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
    PetscCall(MatSetOption(A, MAT_SYMMETRIC, PETSC_TRUE));
    PetscCall(MatSetOption(A, MAT_SYMMETRY_ETERNAL, PETSC_TRUE));
    PetscCall(MatCreateVecs(A, &x, &b));
    PetscCall(VecDuplicate(b, &r));
    PetscCall(KSPCreate(PETSC_COMM_SELF, &ksp));
    PetscCall(KSPSetOptionsPrefix(ksp, "fluid_"));
    PetscCall(KSPSetTolerances(ksp, 1e-12, 1e-50, PETSC_DEFAULT, PETSC_DEFAULT));
    PetscCall(KSPSetFromOptions(ksp));
    PetscFunctionReturn(0);
  }

  // Fills A and b for alpha g - xi^2 lap g = gl and the open-face condition g_b = gl - (alpha - 1) g_c
  // (alpha = nullptr: 1 everywhere, the plain fluidity equation).
  PetscErrorCode assemble(const std::vector<double>& gl, const std::vector<double>& xi,
                          FluidityBoundary bc, const std::vector<double>* alpha = nullptr) {
    PetscFunctionBeginUser;
    const double h2 = grid.h * grid.h;
    for (PetscInt c = 0; c < cells(); ++c) {
      const std::size_t cu = static_cast<std::size_t>(c);
      const double s = h2 / (xi[cu] * xi[cu]);
      const double a = alpha ? (*alpha)[cu] : 1.0;
      double diag = s * a, rhs = s * gl[cu];
      PetscInt cols[5];
      PetscScalar vals[5];
      PetscInt m = 0;
      auto add = [&](PetscInt col, double v) {
        for (PetscInt k = 0; k < m; ++k)
          if (cols[k] == col) {
            vals[k] += v;
            return;
          }
        cols[m] = col;
        vals[m++] = v;
      };
      add(c, 0.0);
      for (int k = 0; k < 4; ++k) {
        const int f = faces[4 * cu + static_cast<std::size_t>(k)];
        if (f >= 0) {
          diag += 1.0;
          add(f, -1.0);
        } else if (f == kOpen && bc == FluidityBoundary::local) {
          diag += 2.0 * a;  // ghost 2 g_b - g_c: (g_c - g_ghost) = 2 (g_c - g_b)
          rhs += 2.0 * gl[cu];
        }
      }
      vals[0] = diag;
      PetscCall(MatSetValues(A, 1, &c, m, cols, vals, INSERT_VALUES));
      PetscCall(VecSetValue(b, c, rhs, INSERT_VALUES));
    }
    PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
    PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
    PetscCall(VecAssemblyBegin(b));
    PetscCall(VecAssemblyEnd(b));
    PetscFunctionReturn(0);
  }

  PetscErrorCode solve_system(std::vector<double>& g) {
    PetscFunctionBeginUser;
    // Same operator object with new values: the PC redoes the numeric factorisation only.
    PetscCall(KSPSetOperators(ksp, A, A));
    PetscCall(KSPSolve(ksp, b, x));
    KSPConvergedReason reason;
    PetscCall(KSPGetConvergedReason(ksp, &reason));
    PetscCheck(reason > 0, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
               "fluidity KSP did not converge (reason %d)", static_cast<int>(reason));
    PetscInt its = 0;
    PetscCall(KSPGetIterationNumber(ksp, &its));
    stats.iterations = static_cast<int>(its);
    PetscCall(MatResidual(A, b, x, r));
    PetscReal rn = 0, bn = 0;
    PetscCall(VecNorm(r, NORM_2, &rn));
    PetscCall(VecNorm(b, NORM_2, &bn));
    stats.residual = bn > 0 ? static_cast<double>(rn / bn) : static_cast<double>(rn);
    const PetscScalar* a = nullptr;
    PetscCall(VecGetArrayRead(x, &a));
    g.assign(a, a + cells());
    PetscCall(VecRestoreArrayRead(x, &a));
    ++stats.solves;
    PetscFunctionReturn(0);
  }

  void destroy() {
    (void)KSPDestroy(&ksp);
    (void)VecDestroy(&r);
    (void)VecDestroy(&x);
    (void)VecDestroy(&b);
    (void)MatDestroy(&A);
  }
};

FluiditySolver::FluiditySolver(const FluidityGrid& grid) : impl_(std::make_unique<Impl>()) {
  if (grid.nx < 1 || grid.ny < 1 || !(grid.h > 0))
    throw std::invalid_argument("fluidity solve: the grid needs nx, ny >= 1 and h > 0");
  impl_->grid = grid;
  impl_->build_faces();
  // Defaults below the case and the command line (as the flow solver does): a sparse Cholesky
  // factorisation with nested dissection. The operator is SPD with the same pattern at every
  // Picard iteration, so the symbolic factorisation is done once; -fluid_ksp_type cg
  // -fluid_pc_type icc (or gamg) are the iterative alternatives for large grids.
  const auto inserted = insert_petsc_options({{"-fluid_ksp_type", "preonly"},
                                              {"-fluid_pc_type", "cholesky"},
                                              {"-fluid_pc_factor_mat_ordering_type", "nd"}});
  const PetscErrorCode ierr = impl_->create();
  clear_petsc_options(inserted);
  if (ierr) {
    impl_->destroy();
    check(ierr, "create");
  }
}

FluiditySolver::~FluiditySolver() {
  if (impl_) impl_->destroy();
}

std::vector<double> FluiditySolver::solve(const std::vector<double>& g_loc,
                                          const std::vector<double>& xi, FluidityBoundary boundary) {
  const std::size_t n = static_cast<std::size_t>(impl_->cells());
  if (g_loc.size() != n || xi.size() != n)
    throw std::invalid_argument("fluidity solve: g_loc and xi need nx * ny = " + std::to_string(n) +
                                " values");
  for (std::size_t c = 0; c < n; ++c)
    if (!(xi[c] > 0) || !std::isfinite(xi[c]) || !(g_loc[c] >= 0) || !std::isfinite(g_loc[c]))
      throw std::invalid_argument("fluidity solve: cell " + std::to_string(c) +
                                  " has xi <= 0 or g_loc < 0 (or not finite)");
  std::vector<double> g;
  check(impl_->assemble(g_loc, xi, boundary), "assemble");
  check(impl_->solve_system(g), "KSPSolve");
  return g;
}

std::vector<double> FluiditySolver::solve(const RheologyModel& model, const std::vector<double>& mu,
                                          const std::vector<double>& p) {
  const FluidityLaw* law = model.fluidity_law();
  if (!law)
    throw std::invalid_argument("fluidity solve: rheology model '" + model.name() + "' is local");
  const std::size_t n = static_cast<std::size_t>(impl_->cells());
  if (mu.size() != n || p.size() != n)
    throw std::invalid_argument("fluidity solve: mu and p need nx * ny = " + std::to_string(n) +
                                " values");
  std::vector<double> gl(n), xi(n);
  for (std::size_t c = 0; c < n; ++c) {
    gl[c] = law->local_fluidity(mu[c], p[c]);
    xi[c] = law->cooperativity_length(mu[c]);
  }
  return solve(gl, xi, law->boundary());
}

std::vector<double> FluiditySolver::solve_at_shear_rate(const RheologyModel& model, const std::vector<double>& gammadot,
                                                        const std::vector<double>& p, std::vector<double> g,
                                                        double tolerance, int max_iterations) {
  const FluidityLaw* law = model.fluidity_law();
  if (!law)
    throw std::invalid_argument("fluidity solve: rheology model '" + model.name() + "' is local");
  const std::size_t n = static_cast<std::size_t>(impl_->cells());
  if (gammadot.size() != n || p.size() != n || g.size() != n)
    throw std::invalid_argument("fluidity solve: gammadot, p and the start g need nx * ny = " + std::to_string(n) +
                                " values");
  if (!(tolerance > 0) || max_iterations < 1)
    throw std::invalid_argument("fluidity solve: the Newton tolerance must be > 0 and the iterations >= 1");
  for (std::size_t c = 0; c < n; ++c)
    if (!(gammadot[c] >= 0) || !std::isfinite(gammadot[c]) || !std::isfinite(p[c]) || !(g[c] >= 0) ||
        !std::isfinite(g[c]))
      throw std::invalid_argument("fluidity solve: cell " + std::to_string(c) +
                                  " has gammadot < 0, g < 0 or a value that is not finite");
  // The cell's stress ratio at fluidity gc: tau = eta(gammadot, p, gc) gammadot (the model's own
  // clamps included), mu = tau / p; 0 where p <= 0 (unconfined, g_loc = 0).
  auto stress_ratio = [&](std::size_t c, double gc) {
    return p[c] > 0 ? model.viscosity(gammadot[c], p[c], std::max(gc, 0.0)) * gammadot[c] / p[c] : 0.0;
  };
  // A cell without fluidity (g = 0: the first solve from rest) starts from its local solution, the
  // root of g = g_loc(mu(g), p) (monotone in g: from -g_loc(mu(0)) at 0 to >= 0 at g_loc(mu(0))),
  // by bisection. From g = 0 itself Newton's first steps are poor: there mu = gammadot / g_e
  // and xi(mu) change like 1 / g_e.
  for (std::size_t c = 0; c < n; ++c) {
    if (g[c] > 0) continue;
    double lo = 0, hi = law->local_fluidity(stress_ratio(c, 0.0), p[c]);
    for (int k = 0; k < 60 && hi > lo; ++k) {
      const double mid = 0.5 * (lo + hi);
      (mid - law->local_fluidity(stress_ratio(c, mid), p[c]) < 0 ? lo : hi) = mid;
    }
    g[c] = hi;
  }
  std::vector<double> gl(n), xi(n), alpha(n), g_next;
  FluidityStats& st = impl_->stats;
  st.newton_iterations = 0;
  st.newton_converged = false;
  for (int it = 1; it <= max_iterations; ++it) {
    for (std::size_t c = 0; c < n; ++c) {
      const double eta = p[c] > 0 ? model.viscosity(gammadot[c], p[c], std::max(g[c], 0.0)) : 0.0;
      const double mu = p[c] > 0 ? eta * gammadot[c] / p[c] : 0.0;  // stress_ratio(c, g[c])
      const double gloc = law->local_fluidity(mu, p[c]);
      // s = d g_loc / d g through mu(g). The fluidity law's mu = gammadot / g_e, g_e = p / eta the
      // fluidity the clamped viscosity stands for, gives dmu/dg = -mu / g_e: where eta is clamped
      // (g_e != g) this is the slope of the unclamped law continued, not the clamp's zero, which
      // would send a Newton step from g = 0 across the root into the zone where g_loc = 0 and back
      // (a cycle). s <= 0 (g_loc rises with mu), so alpha = 1 - s >= 1 keeps the matrix symmetric
      // positive definite. d g_loc / d mu by central differences of the model's own g_loc.
      const double g_e = eta > 0 ? p[c] / eta : 0.0;
      const double dmu_dg = g_e > 0 ? -mu / g_e : 0.0;
      const double dm = 1e-7 * std::max(mu, 1e-3);
      const double mu_lo = std::max(0.0, mu - dm), mu_hi = mu + dm;
      const double dgloc_dmu =
          (law->local_fluidity(mu_hi, p[c]) - law->local_fluidity(mu_lo, p[c])) / (mu_hi - mu_lo);
      const double slope = std::min(0.0, dgloc_dmu * dmu_dg);
      // The row is (h^2 / xi^2)(g - g_loc) + (-h^2 lap g): xi(mu(g)) is differentiated too,
      // r = d ln(h^2 / xi^2) / d g (g^n - g_loc^n), >= 0 in the creeping zone and where diffusion
      // holds g below g_loc; where it is negative it is clipped at -(1 - s) / 2, so the diagonal
      // excess keeps at least half of (1 - s) h^2 / xi^2 and the matrix stays positive definite.
      const double x = law->cooperativity_length(mu);
      const double dxi_dmu = (law->cooperativity_length(mu_hi) - law->cooperativity_length(mu_lo)) / (mu_hi - mu_lo);
      const double r = std::max(-0.5 * (1.0 - slope), -2.0 * dxi_dmu / x * dmu_dg * (g[c] - gloc));
      alpha[c] = 1.0 - slope + r;
      gl[c] = gloc - slope * g[c] + r * g[c];  // the linearised row's g-independent part, over h^2 / xi^2
      xi[c] = x;
    }
    check(impl_->assemble(gl, xi, law->boundary(), &alpha), "assemble");
    check(impl_->solve_system(g_next), "KSPSolve");
    double change = 0, gmax = 0;
    for (std::size_t c = 0; c < n; ++c) {
      g_next[c] = std::max(g_next[c], 0.0);
      change = std::max(change, std::abs(g_next[c] - g[c]));
      gmax = std::max(gmax, g_next[c]);
    }
    g.swap(g_next);
    st.newton_iterations = it;
    st.newton_change = gmax > 0 ? change / gmax : change;
    if (st.newton_change <= tolerance) {
      st.newton_converged = true;
      break;
    }
  }
  return g;
}

const FluidityGrid& FluiditySolver::grid() const { return impl_->grid; }
const FluidityStats& FluiditySolver::stats() const { return impl_->stats; }

}  // namespace silo::continuum
