// Verlet half list with a skin, built from a cell grid after re-sorting the grains by cell so that
// neighbours sit close in memory. Each pair (i, j), i < j in the sorted order, appears once (Newton's
// third law is applied in the force loop). Rebuilt when a grain has moved more than skin/2.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/particles.hpp"

namespace silo::dem {

struct NeighborList {
  std::vector<std::uint32_t> start;     // CSR: partners of i are partner[start[i] .. start[i+1])
  std::vector<std::uint32_t> partner;
  std::vector<double> pair_eta;         // eta_n of each listed pair, from its effective mass
  std::vector<std::uint32_t> near_wall; // grains within their radius + skin of a wall or the base
  std::int64_t builds = 0;

  // Sorts `p` by cell (permuting every per-grain array) and rebuilds the list.
  // x in [x_min, x_max] is the silo interior; grains below wall_band_y + radius + skin are near
  // the base. Parked grains must have been reinserted before a rebuild.
  void rebuild(Particles& p, const ContactLaw& law, double skin, double x_min, double x_max,
               double wall_band_y);

 private:
  std::vector<std::uint32_t> cell_of_, cell_start_, order_;
  std::vector<double> scratch_;
  std::vector<std::int64_t> scratch_id_;
};

}  // namespace silo::dem
