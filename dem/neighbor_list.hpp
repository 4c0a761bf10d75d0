// Verlet half list with a skin, built from a cell grid after re-sorting the grains by cell so that
// neighbours sit close in memory. Each pair (i, j) appears once, headed by the grain first visited
// in the cell sweep (Newton's third law is applied when the pair forces are summed). Rebuilt when a
// grain has moved more than skin/2. Besides the CSR form it keeps the flat pair list (first,
// partner) that the vectorised pair kernel reads, and the transposed index of the pairs each grain
// is partner in, so that pair forces are summed per grain without scattering (dem/pair_kernel.hpp).
#pragma once

#include <cstdint>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/particles.hpp"

namespace silo::dem {

struct NeighborList {
  std::vector<std::uint32_t> start;     // CSR: partners of i are partner[start[i] .. start[i+1])
  std::vector<std::uint32_t> partner;
  std::vector<std::uint32_t> first;     // pair k = (first[k], partner[k]); first[k] = i of the CSR
  std::vector<std::uint32_t> in_start;  // pairs with j as partner: in_pair[in_start[j] .. +1)
  std::vector<std::uint32_t> in_pair;   //   (in increasing k)
  std::vector<double> pair_eta;         // eta_n of each listed pair, from its effective mass
  std::vector<std::uint32_t> near_wall; // grains within their radius + skin of a wall or the base
  std::int64_t builds = 0;

  std::size_t pairs() const { return partner.size(); }

  // Sorts `p` by cell (permuting every per-grain array) and rebuilds the list.
  // x in [x_min, x_max] is the silo interior; grains below wall_band_y + radius + skin are near
  // the base. Parked grains must have been reinserted before a rebuild.
  // Called by every thread t of an OpenMP team of nt (SiloSystem::step), it shares the work out:
  // the permutation over grain ranges, the pair search over bands of cell rows, each band's pairs
  // into its own buffer, concatenated in band order, so the list is the serial one (orphaned
  // worksharing: with nt = 1 outside a parallel region it runs serially).
  void rebuild(Particles& p, const ContactLaw& law, double skin, double x_min, double x_max,
               double wall_band_y, int t = 0, int nt = 1);

 private:
  struct Band {  // the pairs and near-wall grains of a band of cell rows
    std::vector<std::uint32_t> partner, first, near_wall, ends;  // ends: start[i + 1] - band offset
    std::vector<double> eta;
  };
  std::vector<std::uint32_t> cell_of_, cell_start_, order_;
  std::vector<double> scratch_;
  std::vector<std::int64_t> scratch_id_;
  std::vector<Band> bands_;
  std::size_t ncx_ = 0, ncy_ = 0;
  double cell_w_ = 0, reach_ = 0, y_lo_ = 0;
};

}  // namespace silo::dem
