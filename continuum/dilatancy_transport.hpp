// The packing fraction of mu_of_I_dilatancy in a steady flow (docs/physics.md 11.4,
// docs/continuum-numerics.md section 12): mass conservation D phi / Dt = -phi div u with the
// dilatancy rate law div u = K gammadot (phi - Phi(I)) give, at steady state,
//   u . grad phi = -K gammadot phi (phi - Phi(I)),
// phi transported with the grains and relaxed towards the critical state Phi(I). Discretised by
// first-order upwind finite volumes on the MAC grid's cells (the donor cell of the solver's mass
// flux), with phi of the relaxation term lagged (phi_lag: the solver's previous iterate), per cell
//   sum over inflow faces |F_f| (phi_c - phi_nb) + K gammadot_c phi_lag,c h^2 (phi_c - Phi_c) = 0,
// F_f = u_f h the face's volume flux. Grains entering through an open boundary (the top, the
// orifice) come in at the phi of the cell they enter, the density the solver's mass flux gives
// them (zero gradient; the inflow then drops out of the row). The matrix is an M-matrix (diagonal >= the sum of
// the inflow neighbours' weights), solved by Gauss-Seidel sweeps down the silo, alternating in x:
// in a flow without recirculation one sweep in the flow's direction solves it exactly; where the
// sweeps have not converged after max_sweeps (closed streamlines with little shear), by a sparse LU
// factorisation (Eigen).
// At a steady state of the solver (phi_lag = phi, and its continuity rows sum_f F_f phi_donor(f) = 0,
// boundary inflow at the cell's phi) a cell's row minus its continuity row reads
// phi_c h^2 div_h u = K gammadot_c phi_c h^2 (phi_c - Phi_c): the rate law holds cell by cell,
// boundary rows included, in its discrete form.
#pragma once

#include <vector>

namespace silo::continuum {

struct DilatancyGrid {
  int nx = 0, ny = 0;
  double h = 1;
  bool periodic_x = false;
};

struct DilatancyInput {
  std::vector<double> u_faces;  // (nx + 1) * ny, [j * (nx + 1) + i] at x0 + i h (periodic: face nx = face 0)
  std::vector<double> v_faces;  // nx * (ny + 1), [j * nx + i] at y0 + j h
  std::vector<double> shear_rate, phi_lag, phi_eq;  // nx * ny cells, [j * nx + i]
  double K = 0;
};

struct DilatancyTransport {
  std::vector<double> phi;  // nx * ny
  int sweeps = 0;
  bool direct = false;      // solved by the sparse LU after the sweeps
  bool converged = false;   // the last sweep changed no phi by more than the tolerance, or the LU solved
};

// Throws std::invalid_argument when the arrays do not match the grid or K <= 0.
DilatancyTransport transport_packing(const DilatancyGrid& g, const DilatancyInput& in, double tolerance = 1e-13,
                                     int max_sweeps = 100);

}  // namespace silo::continuum
