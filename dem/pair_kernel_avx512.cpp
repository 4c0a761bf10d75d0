// Pass 1 of the pair kernel compiled for avx512 (flags in dem/CMakeLists.txt): eight pairs per
// block. Each block loads the eight records of its first grains and of its second grains (one
// 64-byte load each) and transposes them in registers into the fields' vectors, instead of one
// eight-lane gather per field and grain (twelve per block), which bounded the loop before
// (docs/performance.md). The pairs themselves go through the same pair_force as the other variants.
#include <cstring>

#include "dem/pair_kernel_loop.hpp"

namespace silo::dem {
namespace {

using Index8 = long __attribute__((vector_size(64)));

// Lanes (a0, b0, a2, b2, ...) and (a1, b1, a3, b3, ...): the unpack instructions.
inline Lanes8 even_lanes(Lanes8 a, Lanes8 b) { return __builtin_shuffle(a, b, Index8{0, 8, 2, 10, 4, 12, 6, 14}); }
inline Lanes8 odd_lanes(Lanes8 a, Lanes8 b) { return __builtin_shuffle(a, b, Index8{1, 9, 3, 11, 5, 13, 7, 15}); }
// Quarters (pairs of lanes) 0 and 2 of a, then of b; and quarters 1 and 3.
inline Lanes8 even_quarters(Lanes8 a, Lanes8 b) { return __builtin_shuffle(a, b, Index8{0, 1, 4, 5, 8, 9, 12, 13}); }
inline Lanes8 odd_quarters(Lanes8 a, Lanes8 b) { return __builtin_shuffle(a, b, Index8{2, 3, 6, 7, 10, 11, 14, 15}); }

// The records of grains idx[0..7] as the six field vectors (lane l: grain idx[l]). A record's
// quarters are (x, y), (vx, vy), (omega, radius), (unused).
[[gnu::always_inline]] inline GrainLanes<Lanes8> load_transposed(const GrainRecord* g, const std::uint32_t* idx) {
  Lanes8 r[8];
  for (int l = 0; l < 8; ++l) std::memcpy(&r[l], &g[idx[l]], sizeof(Lanes8));
  // te[m] = (x x, vx vx, w w, . .) and to[m] = (y y, vy vy, R R, . .) of grains 2m and 2m + 1.
  Lanes8 te[4], to[4];
  for (int m = 0; m < 4; ++m) {
    te[m] = even_lanes(r[2 * m], r[2 * m + 1]);
    to[m] = odd_lanes(r[2 * m], r[2 * m + 1]);
  }
  // (x x, w w, x x, w w) and (vx vx, ., vx vx, .) of grains 0-3 and 4-7; y, R and vy likewise.
  const Lanes8 xw0 = even_quarters(te[0], te[1]), xw1 = even_quarters(te[2], te[3]);
  const Lanes8 vx0 = odd_quarters(te[0], te[1]), vx1 = odd_quarters(te[2], te[3]);
  const Lanes8 yr0 = even_quarters(to[0], to[1]), yr1 = even_quarters(to[2], to[3]);
  const Lanes8 vy0 = odd_quarters(to[0], to[1]), vy1 = odd_quarters(to[2], to[3]);
  return {even_quarters(xw0, xw1), even_quarters(yr0, yr1), even_quarters(vx0, vx1),
          even_quarters(vy0, vy1), odd_quarters(xw0, xw1),  odd_quarters(yr0, yr1)};
}

// The inverse: grains i..i+7 of the field arrays into their eight records.
[[gnu::always_inline]] inline void store_transposed(const GrainArrays& a, std::size_t i, GrainRecord* records) {
  Lanes8 f[6];
  const double* fields[6] = {a.x, a.y, a.vx, a.vy, a.omega, a.radius};
  for (int m = 0; m < 6; ++m) std::memcpy(&f[m], fields[m] + i, sizeof(Lanes8));
  // (x y) (vx vy) (w R) of grains 0, 2, 4, 6 (even_lanes) and 1, 3, 5, 7 (odd_lanes), a quarter each.
  const Lanes8 xy_e = even_lanes(f[0], f[1]), xy_o = odd_lanes(f[0], f[1]);
  const Lanes8 v_e = even_lanes(f[2], f[3]), v_o = odd_lanes(f[2], f[3]);
  const Lanes8 wr_e = even_lanes(f[4], f[5]), wr_o = odd_lanes(f[4], f[5]);
  const Lanes8 zero{};
  // Quarters (0, 2) / (1, 3): grains (0, 4) / (2, 6) of the even set, (1, 5) / (3, 7) of the odd.
  const Lanes8 xv_e04 = even_quarters(xy_e, v_e), xv_e26 = odd_quarters(xy_e, v_e);
  const Lanes8 xv_o15 = even_quarters(xy_o, v_o), xv_o37 = odd_quarters(xy_o, v_o);
  const Lanes8 w_e04 = even_quarters(wr_e, zero), w_e26 = odd_quarters(wr_e, zero);
  const Lanes8 w_o15 = even_quarters(wr_o, zero), w_o37 = odd_quarters(wr_o, zero);
  const Lanes8 r[8] = {even_quarters(xv_e04, w_e04), even_quarters(xv_o15, w_o15),
                       even_quarters(xv_e26, w_e26), even_quarters(xv_o37, w_o37),
                       odd_quarters(xv_e04, w_e04),  odd_quarters(xv_o15, w_o15),
                       odd_quarters(xv_e26, w_e26),  odd_quarters(xv_o37, w_o37)};
  for (int l = 0; l < 8; ++l) std::memcpy(&records[i + l], &r[l], sizeof(Lanes8));
}

}  // namespace

void pack_grain_records_avx512(const GrainArrays& a, std::size_t i0, std::size_t i1, GrainRecord* records) {
  std::size_t i = i0;
  for (; i + 8 <= i1; i += 8) store_transposed(a, i, records);
  pack_loop(a, i, i1, records);
}

void pair_forces_avx512(const PairKernelInput& in, const PairKernelOutput& out) {
  const std::size_t blocks = in.pairs / 8;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t k = 8 * b;
    Lanes8 eta;
    std::memcpy(&eta, in.eta + k, sizeof eta);
    const PairForce<Lanes8> f =
        pair_force(in.law, load_transposed(in.grains, in.first + k), load_transposed(in.grains, in.second + k), eta);
    std::memcpy(out.fx + k, &f.fx, sizeof f.fx);
    std::memcpy(out.fy + k, &f.fy, sizeof f.fy);
    std::memcpy(out.ft + k, &f.ft, sizeof f.ft);
  }
  pair_force_loop(in, out, 8 * blocks, in.pairs);
}

}  // namespace silo::dem
