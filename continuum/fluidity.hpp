// The nonlocal fluidity solve on the continuum cell grid (docs/continuum-numerics.md section 10):
//   g - xi^2 lap g = g_loc      on nx x ny cells of side h, lower-left corner (x0, y0),
// with zero normal gradient at the walls (x = x0, x = x0 + nx h unless periodic, and the base
// outside the orifice |x| < orifice_half) and a FluidityBoundary condition at the top and the
// orifice (given per solve: it changes only values, not the matrix pattern). Cell-centred finite volumes, second order; each row divided by xi^2 so the matrix
// h^2/xi^2 + (-h^2 lap) is symmetric positive definite. PETSc KSP with the options prefix
// "fluid_" (default: sparse Cholesky, nested dissection).
//
// Serial by design: every rank holds the full cell arrays (the steady solver gathers its fields)
// and solves the same system on PETSC_COMM_SELF. The matrix pattern and the KSP are created once
// per FluiditySolver and reused: solve() only refills the values, so a direct solver repeats the
// numeric factorisation and keeps the symbolic one (ordering, fill).
#pragma once

#include <memory>
#include <vector>

#include "continuum/rheology_model.hpp"

namespace silo::continuum {

struct FluidityGrid {
  int nx = 0, ny = 0;         // cells along x and y
  double h = 1;               // cell side [d]
  double x0 = 0, y0 = 0;      // lower-left corner [d]
  bool periodic_x = false;    // periodic in x; else walls at x0 and x0 + nx h
  double orifice_half = 0;    // |x| < orifice_half on the base is open (a base face is open when
                              // its centre lies inside)
  bool open_top = true;       // the top is open (FluidityBoundary applies); false: a wall
};

struct FluidityStats {
  int iterations = 0;         // KSP iterations of the last solve (1 for a direct solve)
  double residual = 0;        // ||A g - b||_2 / ||b||_2 of the last solve (0 when b = 0)
  int solves = 0;             // solves since construction
  // solve_at_shear_rate's last call: Newton iterations, the last max |dg| / max g, and whether it
  // fell below the tolerance.
  int newton_iterations = 0;
  double newton_change = 0;
  bool newton_converged = false;
};

class FluiditySolver {
 public:
  // Creates the matrix pattern and the KSP (options prefix fluid_, set from the options database
  // at construction: command line > case [continuum.petsc] > defaults). PETSc must be initialised.
  // Throws std::invalid_argument for a bad grid, std::runtime_error on a PETSc failure.
  explicit FluiditySolver(const FluidityGrid& grid);
  ~FluiditySolver();
  FluiditySolver(const FluiditySolver&) = delete;
  FluiditySolver& operator=(const FluiditySolver&) = delete;

  // g on the cells (index j * nx + i) for given cell arrays g_loc >= 0 [1/sqrt(d/g)] and xi > 0
  // [d]; with FluidityBoundary::local the open faces take g = g_loc of their cell. Throws
  // std::invalid_argument for wrong sizes or values, std::runtime_error on a PETSc failure.
  std::vector<double> solve(const std::vector<double>& g_loc, const std::vector<double>& xi,
                            FluidityBoundary boundary);

  // The same, with g_loc, xi and the boundary condition from the model's fluidity law at the cells'
  // stress ratio mu and pressure p (std::invalid_argument if the model is not nonlocal).
  std::vector<double> solve(const RheologyModel& model, const std::vector<double>& mu,
                            const std::vector<double>& p);

  // g at given cell shear rates gammadot and pressures p, with the stress ratio following g: each
  // cell's mu(g) = eta(gammadot, p, g) gammadot / p (the model's viscosity, p / g within its clamps),
  // and g solves g - xi(mu(g))^2 lap g = g_loc(mu(g), p). At fixed gammadot the local part is
  // monotone in g (the local law solved for the fluidity), so Newton's method in g_loc converges
  // where the fixed-mu update g <- g_loc(mu) of solve(model, mu, p) overshoots (its slope
  // -mu_s / (mu - mu_s) is beyond -1 near mu_s; docs/continuum-numerics.md section 12). xi is taken
  // at the last iterate's mu (lagged). From the start g (>= 0) until max |dg| <= tolerance max g or
  // max_iterations; stats() says which. Throws std::invalid_argument for wrong sizes or values.
  std::vector<double> solve_at_shear_rate(const RheologyModel& model, const std::vector<double>& gammadot,
                                          const std::vector<double>& p, std::vector<double> g, double tolerance,
                                          int max_iterations);

  const FluidityGrid& grid() const;
  const FluidityStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace silo::continuum
