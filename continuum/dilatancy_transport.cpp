// The steady packing fraction of the dilatancy rate law (dilatancy_transport.hpp).
#include "continuum/dilatancy_transport.hpp"

#include <Eigen/SparseLU>
#include <Eigen/SparseCore>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>

namespace silo::continuum {

namespace {

// One cell's row: diag phi_c - sum_k w_k phi_nb(k) = rhs.
struct Row {
  double diag = 0, rhs = 0;
  std::array<std::size_t, 4> nb{};
  std::array<double, 4> w{};
  int n = 0;
};

std::vector<Row> assemble(const DilatancyGrid& g, const DilatancyInput& in) {
  const std::size_t nx = static_cast<std::size_t>(g.nx), ny = static_cast<std::size_t>(g.ny);
  const double h = g.h;
  auto u = [&](std::size_t i, std::size_t j) { return in.u_faces[j * (nx + 1) + i]; };
  auto v = [&](std::size_t i, std::size_t j) { return in.v_faces[j * nx + i]; };
  std::vector<Row> rows(nx * ny);
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i) {
      const std::size_t q = j * nx + i;
      Row& r = rows[q];
      // The relaxation weight; a cell with neither inflow nor shear keeps Phi (the floor only keeps
      // the division defined there).
      const double relax = in.K * std::abs(in.shear_rate[q]) * std::max(in.phi_lag[q], 0.0) * h * h + 1e-300;
      r.diag = relax;
      r.rhs = relax * in.phi_eq[q];
      // Inflow through a face: outward flux F < 0, at the neighbour's phi. Through an open boundary
      // grains enter at this cell's own phi, the density the solver's mass flux gives them there
      // (FaceDensity in steady_solver.cpp), so the term vanishes. Walls have u = 0.
      auto inflow = [&](double F, bool has_neighbour, std::size_t nb) {
        if (!(F < 0) || !has_neighbour) return;
        r.diag -= F;
        r.nb[static_cast<std::size_t>(r.n)] = nb;
        r.w[static_cast<std::size_t>(r.n)] = -F;
        ++r.n;
      };
      const bool west = i > 0 || g.periodic_x, east = i + 1 < nx || g.periodic_x;
      inflow(u(i + 1, j) * h, east, j * nx + (i + 1 < nx ? i + 1 : 0));
      inflow(-u(i, j) * h, west, j * nx + (i > 0 ? i - 1 : nx - 1));
      inflow(v(i, j + 1) * h, j + 1 < ny, q + nx);
      inflow(-v(i, j) * h, j > 0, j > 0 ? q - nx : q);
    }
  return rows;
}

}  // namespace

DilatancyTransport transport_packing(const DilatancyGrid& g, const DilatancyInput& in, double tolerance,
                                     int max_sweeps) {
  const std::size_t nx = static_cast<std::size_t>(g.nx), ny = static_cast<std::size_t>(g.ny), nc = nx * ny;
  if (g.nx < 1 || g.ny < 1 || in.u_faces.size() != (nx + 1) * ny || in.v_faces.size() != nx * (ny + 1) ||
      in.shear_rate.size() != nc || in.phi_lag.size() != nc || in.phi_eq.size() != nc)
    throw std::invalid_argument("transport_packing: arrays do not match the grid");
  if (!(in.K > 0)) throw std::invalid_argument("transport_packing: K must be > 0");
  const std::vector<Row> rows = assemble(g, in);
  DilatancyTransport out;
  out.phi = in.phi_lag;
  std::vector<double>& phi = out.phi;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    double change = 0;
    for (std::size_t jj = 0; jj < ny; ++jj) {
      const std::size_t j = ny - 1 - jj;  // down the silo, the grains' direction
      for (std::size_t ii = 0; ii < nx; ++ii) {
        const std::size_t q = j * nx + (sweep % 2 == 0 ? ii : nx - 1 - ii);
        const Row& r = rows[q];
        double s = r.rhs;
        for (int k = 0; k < r.n; ++k) s += r.w[static_cast<std::size_t>(k)] * phi[r.nb[static_cast<std::size_t>(k)]];
        const double next = s / r.diag;
        change = std::max(change, std::abs(next - phi[q]));
        phi[q] = next;
      }
    }
    out.sweeps = sweep + 1;
    if (change <= tolerance) {
      out.converged = true;
      return out;
    }
  }
  // Closed streamlines with little shear (a periodic layer's free surface) relax slowly under the
  // sweeps: the same rows by a sparse LU factorisation.
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd b(static_cast<Eigen::Index>(nc));
  for (std::size_t q = 0; q < nc; ++q) {
    const auto iq = static_cast<Eigen::Index>(q);
    entries.emplace_back(iq, iq, rows[q].diag);
    for (int k = 0; k < rows[q].n; ++k)
      entries.emplace_back(iq, static_cast<Eigen::Index>(rows[q].nb[static_cast<std::size_t>(k)]),
                           -rows[q].w[static_cast<std::size_t>(k)]);
    b[iq] = rows[q].rhs;
  }
  Eigen::SparseMatrix<double> A(static_cast<Eigen::Index>(nc), static_cast<Eigen::Index>(nc));
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(A);
  out.direct = true;
  if (lu.info() != Eigen::Success) return out;
  const Eigen::VectorXd x = lu.solve(b);
  if (lu.info() != Eigen::Success) return out;
  for (std::size_t q = 0; q < nc; ++q) phi[q] = x[static_cast<Eigen::Index>(q)];
  out.converged = true;
  return out;
}

}  // namespace silo::continuum
