#include "dem/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dem/thread_share.hpp"

namespace silo::dem {

void NeighborList::rebuild(Particles& p, const ContactLaw& law, double skin, double x_min,
                           double x_max, double wall_band_y, int t, int nt) {
  const std::size_t n = p.size();
#pragma omp single
  {
    double r_max = 0, y_lo = std::numeric_limits<double>::max(), y_hi = -y_lo;
    for (std::size_t i = 0; i < n; ++i) {
      r_max = std::max(r_max, p.radius[i]);
      y_lo = std::min(y_lo, p.y[i]);
      y_hi = std::max(y_hi, p.y[i]);
    }
    // Cells at least as wide as the longest listed pair distance, so the 3x3 stencil is enough.
    reach_ = 2 * r_max + skin;
    y_lo_ = y_lo;
    const double width = x_max - x_min;
    ncx_ = static_cast<std::size_t>(std::max(1.0, std::floor(width / reach_)));
    cell_w_ = width / static_cast<double>(ncx_);
    ncy_ = static_cast<std::size_t>(std::floor((y_hi - y_lo) / reach_)) + 1;
    const std::size_t ncell = ncx_ * ncy_;
    // Counting sort of the grains by cell (row-major in y).
    cell_of_.resize(n);
    cell_start_.assign(ncell + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const double cx = std::clamp(std::floor((p.x[i] - x_min) / cell_w_), 0.0,
                                   static_cast<double>(ncx_ - 1));
      const double cy = std::floor((p.y[i] - y_lo) / reach_);
      cell_of_[i] = static_cast<std::uint32_t>(static_cast<std::size_t>(cy) * ncx_ +
                                                static_cast<std::size_t>(cx));
      ++cell_start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
    order_.resize(n);
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    scratch_.resize(n);
    scratch_id_.resize(n);
    bands_.resize(static_cast<std::size_t>(nt));
  }
  // Permute every array (grain ranges per thread; each array's swap once all are copied).
  const auto [k0, k1] = thread_share(n, t, nt);
  for (auto* array : p.real_arrays()) {
    for (std::size_t k = k0; k < k1; ++k) scratch_[k] = (*array)[order_[k]];
#pragma omp barrier
#pragma omp single
    array->swap(scratch_);
  }
  for (std::size_t k = k0; k < k1; ++k) scratch_id_[k] = p.id[order_[k]];
#pragma omp barrier
#pragma omp single
  p.id.swap(scratch_id_);
  for (std::size_t k = k0; k < k1; ++k) {
    p.x_ref[k] = p.x[k];
    p.y_ref[k] = p.y[k];
  }
#pragma omp barrier

  // Half stencil: own cell (j > i) and the cells east, north-west, north and north-east. This
  // thread's band of cell rows, into its own buffers.
  Band& band = bands_[static_cast<std::size_t>(t)];
  band.partner.clear();
  band.first.clear();
  band.eta.clear();
  band.near_wall.clear();
  band.ends.clear();
  const std::size_t ncx = ncx_, ncy = ncy_;
  const auto [row0, row1] = thread_share(ncy, t, nt);
  const int stencil[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  for (std::size_t cy = row0; cy < row1; ++cy) {
    for (std::size_t cx = 0; cx < ncx; ++cx) {
      const std::size_t c = cy * ncx + cx;
      for (std::uint32_t i = cell_start_[c]; i < cell_start_[c + 1]; ++i) {
        const double xi = p.x[i], yi = p.y[i], ri = p.radius[i], mi = p.mass[i];
        auto consider = [&](std::uint32_t j) {
          const double dx = xi - p.x[j], dy = yi - p.y[j];
          const double sum = ri + p.radius[j];
          const double d2 = dx * dx + dy * dy;
          if (d2 < (sum + skin) * (sum + skin)) {
            band.partner.push_back(j);
            band.first.push_back(i);
            band.eta.push_back(law.eta_n(effective_mass(mi, p.mass[j])));
          }
        };
        for (std::uint32_t j = i + 1; j < cell_start_[c + 1]; ++j) consider(j);
        for (const auto& s : stencil) {
          const long nx = static_cast<long>(cx) + s[0], ny = static_cast<long>(cy) + s[1];
          if (nx < 0 || nx >= static_cast<long>(ncx) || ny >= static_cast<long>(ncy)) continue;
          const std::size_t nc = static_cast<std::size_t>(ny) * ncx + static_cast<std::size_t>(nx);
          for (std::uint32_t j = cell_start_[nc]; j < cell_start_[nc + 1]; ++j) consider(j);
        }
        band.ends.push_back(static_cast<std::uint32_t>(band.partner.size()));
        if (xi - x_min < ri + skin || x_max - xi < ri + skin || yi < wall_band_y + ri + skin)
          band.near_wall.push_back(i);
      }
    }
  }
#pragma omp barrier
#pragma omp single
  {
    // The bands in order: the serial list.
    start.assign(n + 1, 0);
    partner.clear();
    first.clear();
    pair_eta.clear();
    near_wall.clear();
    std::size_t grain = 0;
    for (const Band& b : bands_) {
      const auto offset = static_cast<std::uint32_t>(partner.size());
      partner.insert(partner.end(), b.partner.begin(), b.partner.end());
      first.insert(first.end(), b.first.begin(), b.first.end());
      pair_eta.insert(pair_eta.end(), b.eta.begin(), b.eta.end());
      near_wall.insert(near_wall.end(), b.near_wall.begin(), b.near_wall.end());
      for (const std::uint32_t e : b.ends) start[++grain] = offset + e;
    }
    // The transposed index: a counting sort of the pairs by partner, stable in k.
    in_start.assign(n + 1, 0);
    for (const std::uint32_t j : partner) ++in_start[j + 1];
    for (std::size_t i = 0; i < n; ++i) in_start[i + 1] += in_start[i];
    in_pair.resize(partner.size());
    std::vector<std::uint32_t> fill(in_start.begin(), in_start.end() - 1);
    for (std::size_t k = 0; k < partner.size(); ++k) in_pair[fill[partner[k]]++] = static_cast<std::uint32_t>(k);
    ++builds;
  }
}

}  // namespace silo::dem
