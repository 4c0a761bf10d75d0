// The mu(I) finite-volume solver on a PETSc DMStag MAC grid, integrated in time by SUNDIALS ARKODE
// (ARKStep IMEX: explicit advection, implicit viscosity through SUNNonlinSol_PetscSNES) with a
// pressure projection after each step. docs/continuum-numerics.md gives the equations as implemented.
// The silo driver (continuum_run.cpp) and the verification tests configure it through SolverConfig.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "continuum/rheology.hpp"
#include "continuum/rheology_model.hpp"
#include "continuum/wall_law.hpp"

namespace silo::continuum {

struct SolverConfig {
  int nx = 0, ny = 0;          // cells along x and y
  double h = 1;                // cell side [d]
  double x0 = 0, y0 = 0;       // lower-left corner of the domain [d]
  bool periodic_x = false;     // periodic in x (inclined-plane tests); else side walls
  double orifice_half = 0;     // |x| < orifice_half on the base is open (p = 0, free outflow)
  // The friction law of the walls (side walls and the base outside the orifice).
  std::shared_ptr<const WallLaw> wall = make_no_slip_wall();
  double rho_b = 0.84;         // bulk density [rho]
  double gx = 0, gy = -1;      // gravity [g]
  Rheology rheology;
  // The case's rheology model (rheology_model.hpp); when null, the local mu(I) of `rheology`.
  // The transient solver supports the local mu(I) only.
  std::shared_ptr<const RheologyModel> model;
  double cfl = 0.5;            // advective Courant number
  double dt_max = 0.5;         // largest time step [sqrt(d/g)]
  double t_max = 60;           // longest integration [sqrt(d/g)]
  double steady_tolerance = 1e-3;  // |dQ/dt| / Q below this [1/sqrt(d/g)]...
  double steady_window = 1.0;      // ... measured over this window [sqrt(d/g)]
  double velocity_tolerance = 0;   // and, if > 0, max|du/dt| / max|u| below this
  double div_tolerance = 1e-6;     // and max|div u| h / max|u| below this
  std::int64_t max_steps = 10000000;
  int progress_every = 100;        // steps between progress lines (0: none)
  bool self_comm = false;          // run on PETSC_COMM_SELF (the serial reference in MPI tests)
  // Steady solver (steady_solver.hpp): converged when the Picard update max|du| / max|u| is below
  // picard_tolerance and the relative change of Q per iteration below picard_tolerance / 10; at
  // most max_picard_iterations iterations.
  double picard_tolerance = 1e-4;
  int max_picard_iterations = 600;
  // A steady state of the same silo on another grid (the coarse grid of continuum.grid_error) to
  // start from, interpolated bilinearly onto this grid; null: start from rest (steady solver only).
  std::shared_ptr<const struct SolverOutput> initial;
  // A stop request (siloflow's SIGINT/SIGTERM flag): polled before every steady iteration and
  // every time step, collectively over the solver's communicator (every rank stops at the same
  // iteration, none is left waiting in a collective); the solve then ends with silo::Interrupted
  // (compare/io/interrupted.hpp), its PETSc objects destroyed, nothing returned. Null: never stops.
  const std::atomic<bool>* stop = nullptr;
};

// Everything gathered onto every rank. Cell arrays: index j * nx + i. Faces: u_faces[j * nux + i]
// (nux = nx + 1, or nx when periodic), v_faces[j * nx + i] with j = 0..ny.
struct SolverOutput {
  int nx = 0, ny = 0, nux = 0;
  double h = 1, x0 = 0, y0 = 0;
  std::vector<double> u_faces, v_faces;
  // Cell-centred: vx, vy (face averages), p, eta, shear_rate (sqrt(2 D:D)), I, dvy_dy and the
  // stress with the compressive-positive convention sigma = p 1 - 2 eta D.
  std::vector<double> vx, vy, p, eta, shear_rate, inertial, dvy_dy, sigma_xx, sigma_yy, sigma_xy;
  // Packing fraction (rho_b / rho for incompressible models) and fluidity g (NaN for local models).
  std::vector<double> phi, fluidity;
  double t = 0;
  std::int64_t steps = 0;
  bool converged = false;
  // Steady solver: converged by acceptance of a stalled iteration (stall_detector.hpp), with Q in a
  // band of stall_band (relative) over the last window: the iteration error of Q.
  bool stalled = false;
  double stall_band = 0;
  double q_out = 0, q_in = 0;       // area flux out of the orifice, in through the top [d^2/sqrt(d/g)]
  double mass_out = 0, mass_in = 0; // rho phi v through the orifice and the top [rho g^1/2 d^3/2]
  double steadiness = 0;            // |Q(t) - Q(t - window)| / (window Q)
  double div_max_rel = 0;           // max |div u| h / max |u|
  double du_dt_rel = 0;             // max |u^{n+1} - u^n| / (dt max |u|)
  double visc_residual = 0, proj_residual = 0;  // last KSP residual norms
  std::int64_t visc_iterations = 0, proj_iterations = 0;  // KSP iterations summed over the run
  double wall_seconds = 0;
  std::string imex_table;
  std::vector<std::pair<std::string, std::string>> solver_options;  // effective types, tolerances
  std::string options_database;                                     // PetscOptionsGetAll
  std::vector<std::pair<double, double>> q_history;                 // (t, Q_out)
};

// Runs from rest (hydrostatic pressure) to a steady state or t_max. PETSc must be initialised.
// Collective on PETSC_COMM_WORLD. Throws std::runtime_error on a PETSc or SUNDIALS failure and
// silo::Interrupted when config.stop is set.
SolverOutput solve(const SolverConfig& config, std::ostream& progress);

// Inserts option -> value into the PETSc options database unless the name is already set (so the
// command line wins over the case). Returns the names it inserted, for clear_petsc_options.
std::vector<std::string> insert_petsc_options(
    const std::vector<std::pair<std::string, std::string>>& options);
void clear_petsc_options(const std::vector<std::string>& names);

}  // namespace silo::continuum
