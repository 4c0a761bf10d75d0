// Coarse graining with a Heaviside kernel of width w: square cells of side w (physics.md section 3).
// Per snapshot, with A = w^2 the cell area and sums over grains whose centre is in the cell:
//   mass, area (-> rho, phi), momentum m v, kinetic sum m v (x) v,
//   contact sum f_ij (x) r_ij lambda_ij,c over pairs (f_ij the force on i from j, r_ij = r_i - r_j,
//   lambda the fraction of the branch r_j -> r_i inside cell c; walls: the branch from the contact
//   point to the grain centre), and the base load per x bin (vertical force of the base contacts).
// Numerators and denominators are summed separately over snapshots (and runs) and divided at the
// end: V = <m v>/<m>, sigma^k = <m v (x) v>/A - <rho> V (x) V, sigma^c = <sum f (x) r lambda>/A.
// Sign: compressive positive. The sums are one flat vector, so runs and MPI ranks add them.
#pragma once

#include <cstddef>
#include <vector>

#include "compare/case/case.hpp"
#include "compare/fields/field_set.hpp"
#include "dem/silo_system.hpp"

namespace silo::dem {

// The coarse-graining grid of a case: cells of side ~w over x in [-W/2, W/2], y in [0, H].
FieldGrid coarse_graining_grid(const Case& c);

// Channels of the per-cell sums, in this order, each grid.size() long, then the base bins.
enum Channel : std::size_t {
  kMass, kArea, kMomX, kMomY, kKinXX, kKinXY, kKinYY, kConXX, kConXY, kConYX, kConYY, kChannels
};

struct CoarseSums {
  FieldGrid grid;
  std::vector<double> cells;    // kChannels * grid.size()
  std::vector<double> base_fy;  // grid.nx bins of width dx along x: summed vertical base force
  std::size_t snapshots = 0;

  explicit CoarseSums(const FieldGrid& g = {});
  double& at(Channel ch, std::size_t cell) { return cells[ch * grid.size() + cell]; }
  double at(Channel ch, std::size_t cell) const { return cells[ch * grid.size() + cell]; }
  void add(const CoarseSums& other);  // same grid
};

// Adds one snapshot of `s` (its last recorded contacts, see SiloSystem::advance_and_record).
void accumulate_snapshot(const SiloSystem& s, CoarseSums& sums);

// Fraction of the segment p -> q inside each grid cell it crosses; calls visit(cell, fraction)
// for the cells inside the grid (fractions of the parts outside the grid are dropped).
template <class Visit>
void for_each_segment_cell(const FieldGrid& g, double px, double py, double qx, double qy,
                           Visit&& visit);

// Averaged fields from the sums: phi, density, vx, vy, sigma_k_*, sigma_c_*, sigma_* (total,
// xy the symmetric part), then the derived fields of compare/fields/derived_fields.hpp.
FieldSet fields_from_sums(const CoarseSums& sums);

// The base stress profile sigma_yy^b(x_k) = <base force in bin k> / w.
std::vector<double> base_stress_profile(const CoarseSums& sums);

}  // namespace silo::dem

#include "dem/coarse_graining_segment.hpp"
