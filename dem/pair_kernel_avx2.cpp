// Pass 1 of the pair kernel compiled for avx2 (flags in dem/CMakeLists.txt): the loop vectorised
// by the compiler, four pairs per iteration, each field gathered from the grain records.
#include "dem/pair_kernel_loop.hpp"

namespace silo::dem {

void pair_forces_avx2(const PairKernelInput& in, const PairKernelOutput& out) {
  pair_force_loop(in, out, 0, in.pairs);
}

}  // namespace silo::dem
