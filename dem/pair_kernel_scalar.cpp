// Pass 1 of the pair kernel compiled for scalar (flags in dem/CMakeLists.txt).
#define SILOFLOW_PAIR_KERNEL_SCALAR  // no omp simd; -fno-tree-vectorize in dem/CMakeLists.txt
#include "dem/pair_kernel_loop.hpp"

namespace silo::dem {

void pack_grain_records_scalar(const GrainArrays& a, std::size_t i0, std::size_t i1, GrainRecord* records) {
  pack_loop(a, i0, i1, records);
}

void pair_forces_scalar(const PairKernelInput& in, const PairKernelOutput& out) {
  pair_force_loop(in, out, 0, in.pairs);
}

}  // namespace silo::dem
