// The MAC grid shared by the continuum solvers (the transient ARKODE + projection solver in
// solver.cpp and the steady Picard solver in steady_solver.cpp): the DMStag layout, the lagged
// viscosity, the viscous operator, the explicit right-hand side (advection, pressure gradient,
// gravity), diagnostics and the gathered output fields. docs/continuum-numerics.md sections 2-3.
// Notation: cells (i, j), centre (x0 + (i + 1/2) h, y0 + (j + 1/2) h); u(i, j) on the vertical face
// x0 + i h (DMStag LEFT of element (i, j)); v(i, j) on the horizontal face y0 + j h (DOWN of
// element (i, j)); p, eta_c on cells; eta_v on vertices (DOWN_LEFT). Internal to silo::continuum.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <petscdmstag.h>

#include "continuum/solver.hpp"

namespace silo::continuum::mac {

using Arr = PetscScalar***;

struct MacGrid {
  SolverConfig cfg;
  MPI_Comm comm = PETSC_COMM_WORLD;
  DM dmV = nullptr, dmP = nullptr, dmC = nullptr;
  PetscInt sU = 0, sV = 0, sP = 0, sEv = 0, sEc = 0;
  PetscInt xs = 0, ys = 0, xm = 0, ym = 0, ex = 0, ey = 0;
  Vec U = nullptr, Ul = nullptr, Yl = nullptr, Fl = nullptr;  // velocity (global, local, scratch)
  Vec P = nullptr, Pl = nullptr, C = nullptr, Cl = nullptr;   // pressure; eta on cells and vertices
  // Packing fraction on cells (local vector of dmP): the bulk density is rho phi. Constant rho_b
  // for incompressible models; Phi(I) for the compressible one (set by the steady solver).
  Vec Phil = nullptr;
  // Phi(I) of a compressible model on cells (local vector of dmP), from the same shear rate and
  // pressure as the viscosity (compute_coefficients): phi itself for every compressible model but
  // mu_of_I_dilatancy, whose transported phi relaxes towards it (dilatancy_transport.hpp).
  Vec PhiEql = nullptr;
  // Fluidity on cells (local vector of dmP, NaN for local models): the nonlocal model's g.
  Vec Gl = nullptr;
  // zeta - eta_c on cells (local vector of dmP): the bulk stress beyond the viscous operator's
  // eta (div u) 1, zero for incompressible models (compute_coefficients).
  Vec Zl = nullptr;
  // The compressible model's Phi(I) and zeta evaluated at max(p, p_min) (p_min of the shear law):
  // a cell whose iterate has p <= 0 keeps the packing and bulk viscosity of p = p_min instead of
  // jumping to the unconfined phi_min, zeta = 0 (docs/continuum-numerics.md section 12; the
  // steady solver's -steady_phi_floor, default true).
  bool phi_floor = true;
  Mat L = nullptr;  // viscous operator div(2 eta D(u)) on dmV

  bool periodic() const { return cfg.periodic_x; }
  // Normal-velocity faces on the side walls (Dirichlet u = 0).
  bool u_wall(PetscInt i) const { return !cfg.periodic_x && (i == 0 || i == cfg.nx); }
  double xc(PetscInt i) const { return cfg.x0 + (static_cast<double>(i) + 0.5) * cfg.h; }
  double xv(PetscInt i) const { return cfg.x0 + static_cast<double>(i) * cfg.h; }
  // Base face of cell column i lies in the orifice (cell centre strictly inside |x| < D/2).
  bool base_open(PetscInt i) const { return std::abs(xc(i)) < cfg.orifice_half; }
  // Base vertex strictly inside the orifice (vertices on the orifice edge belong to the wall).
  bool vertex_open(PetscInt i) const { return std::abs(xv(i)) < cfg.orifice_half - 1e-6 * cfg.h; }
  bool cell_exists(PetscInt i, PetscInt j) const {
    return j >= 0 && j < cfg.ny && (cfg.periodic_x || (i >= 0 && i < cfg.nx));
  }
};

// One matrix row under construction: stencil columns; wall normal faces are 0 and their columns
// are dropped. Capacity N: 24 for the Picard operators, more for the Newton tangent (whose rows
// repeat columns; DMStagMatSetValuesStencil with ADD_VALUES sums repeated columns).
template <int N>
struct RowN {
  const MacGrid* c;
  DMStagStencil col[N];
  PetscScalar val[N];
  PetscInt n = 0;
  void add_u(PetscInt i, PetscInt j, double w) {
    if (c->u_wall(i)) return;
    push(DMSTAG_LEFT, i, j, w);
  }
  void add_v(PetscInt i, PetscInt j, double w) {
    if (j == 0 && !c->base_open(i)) return;
    push(DMSTAG_DOWN, i, j, w);
  }
  void add_p(PetscInt i, PetscInt j, double w) { push(DMSTAG_ELEMENT, i, j, w); }
  void push(DMStagStencilLocation loc, PetscInt i, PetscInt j, double w) {
    if (n >= N) throw std::logic_error("mac::RowN: row capacity exceeded");
    col[n].loc = loc;
    col[n].i = i;
    col[n].j = j;
    col[n].k = 0;
    col[n].c = 0;
    val[n] = w;
    ++n;
  }
};
using Row = RowN<24>;

double van_leer(double a, double b);
// Reconstructed value at a flux point: c the upwind node, up upstream of it, down downstream.
double upwind(double up, double c, double down);

// Shear rate du/dy + dv/dx at vertex (i, j) with the boundary closures. Walls: the shear rate
// implied by the traction the wall law applies, S = beta u_t / eta_v (WallLaw::wall_shear_rate;
// for no-slip the one-sided 2 u_t / h over the half cell), so that eta_v S at a wall vertex is the
// applied tau_w = beta u_t. It is lagged like the coefficients: eta_v and p are those of the
// arrays e and p as passed (compute_coefficients reads the previous eta_v there, the output the
// current one), so at a steady state eta_v S = tau_w holds exactly. Open boundaries: du_t/dn = 0;
// a corner between two walls: 0.
double vertex_shear(const MacGrid& c, Arr a, Arr p, Arr e, PetscInt i, PetscInt j);
// 2 Dxx^2 + 2 Dyy^2 at cell (i, j).
double cell_normal2(const MacGrid& c, Arr a, PetscInt i, PetscInt j);
// div u at cell (i, j) and its square.
double cell_div(const MacGrid& c, Arr a, PetscInt i, PetscInt j);
double cell_div2(const MacGrid& c, Arr a, PetscInt i, PetscInt j);
// gammadot at cell (i, j): sqrt(2 D:D), the vertex shears averaged; for a compressible model the
// deviator's sqrt(2 D':D') = sqrt(2 D:D - (div u)^2) (2D), on which its rheology acts.
double cell_shear_rate(const MacGrid& c, Arr a, Arr p, Arr e, PetscInt i, PetscInt j);
// Deviatoric shear stress magnitude tau = sqrt(sigma'_xx^2 + sigma'_xy^2) at cell (i, j): the normal
// part 2 eta_c D' of the cell and the signed mean of the four vertex stresses eta_v S, i.e. the
// stress the momentum rows carry, interpolated to the centre (second order where it is smooth; at a
// free surface the vertex stress is the applied zero, not eta_c times a shear rate averaged with the
// closure's S = 0 there, which halves tau in the top cell when eta vanishes with p there).
double cell_shear_stress(const MacGrid& c, Arr a, Arr p, Arr e, PetscInt i, PetscInt j);
// Ghost refresh of a local cell vector of dmP whose owned entries were written.
PetscErrorCode refresh_cells(MacGrid& c, Vec local);
// Wall friction coefficient beta in tau_w = beta u_t for the wall vertex whose adjacent tangential
// velocity is ut (lagged) and wall pressure pw: the wall law's (continuum/wall_law.hpp), never above
// the no-slip 2 eta_v / h.
double wall_beta(const MacGrid& c, double eta_v, double ut, double pw);

// eta at (gammadot, p) and fluidity g (NaN for local models): the case's model, or the pointwise
// mu(I) of cfg.rheology when no model is set (the transient solver, the tests).
double point_viscosity(const MacGrid& c, double gd, double p, double g);

// Means over the cells around vertex (i, j) (those that exist) of the normal strain-rate part
// 2 Dxx^2 + 2 Dyy^2 (- (div u)^2 for a compressible model), of p and of the fluidity g: what the
// vertex viscosity eta_v is computed from.
struct VertexMeans {
  double normal2 = 0, p = 0, g = 0;
  int count = 0;
};
VertexMeans vertex_means(const MacGrid& c, Arr a, Arr p, Arr gl, PetscInt i, PetscInt j);

// Ghost refresh of Ul and Pl (and U, P) after their owned entries were written.
PetscErrorCode refresh_state(MacGrid& c);

// DMs, vectors and L (collective). destroy_grid frees what create_grid made.
PetscErrorCode create_grid(MacGrid& c);
PetscErrorCode destroy_grid(MacGrid& c);
// Rest, with the hydrostatic pressure p = rho_b |g_y| (y_top - y).
PetscErrorCode init_state(MacGrid& c);
// eta_c on cells and eta_v on vertices from the lagged Ul, Pl (and Gl for the nonlocal model);
// a compressible model's Phi(I) (PhiEql) and bulk term, and phi = Phi(I) except a transported phi
// (left as it is).
PetscErrorCode compute_coefficients(MacGrid& c);
// Adds scale * div(2 eta D(u)) rows (boundary-condition rows: 0) of the velocity unknowns into M,
// a matrix of `dm` (dmV, or a DM with the same face layout plus more dofs). No assembly.
PetscErrorCode add_viscous_rows(MacGrid& c, DM dm, Mat M, double scale);
// L = div(2 eta D(u)) assembled on dmV.
PetscErrorCode assemble_viscous(MacGrid& c);
// f_E(u) = -div(u u) - grad p / rho_b + g on interior faces, 0 on boundary-condition faces.
PetscErrorCode rhs_explicit(MacGrid& c, Vec Y, Vec F);

struct Diag {
  double q_out = 0, q_in = 0, q_x = 0, umax = 0, div_max = 0;
};
PetscErrorCode diagnostics(MacGrid& c, Diag& d);
// Cell-centred output fields, gathered onto every rank.
PetscErrorCode gather(MacGrid& c, SolverOutput& o);

void check(PetscErrorCode ierr, const char* what);
// Throws silo::Interrupted("the continuum solve ... was stopped at WHERE") when cfg.stop is set on
// any rank of c.comm (one MPI_Allreduce when c.comm has several ranks; nothing when cfg.stop is
// null, the same on every rank). Call where no PETSc array is held (the solver's guards then
// destroy its objects as the exception leaves).
void throw_if_stopped(const MacGrid& c, const std::string& where);
double history_at(const std::vector<std::pair<double, double>>& hist, double t);

}  // namespace silo::continuum::mac
