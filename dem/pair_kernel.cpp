#include "dem/pair_kernel.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace silo::dem {

std::string_view kernel_name(KernelVariant v) {
  switch (v) {
    case KernelVariant::scalar: return "scalar";
    case KernelVariant::avx2: return "avx2";
    case KernelVariant::avx512: return "avx512";
  }
  return "unknown";
}

bool kernel_supported(KernelVariant v) {
  switch (v) {
    case KernelVariant::scalar: return true;
    case KernelVariant::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case KernelVariant::avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl");
  }
  return false;
}

KernelVariant default_kernel_variant() {
  if (const char* env = std::getenv("SILOFLOW_DEM_KERNEL"); env && *env) {
    for (const auto v : {KernelVariant::scalar, KernelVariant::avx2, KernelVariant::avx512}) {
      if (kernel_name(v) != env) continue;
      if (!kernel_supported(v))
        throw std::invalid_argument("SILOFLOW_DEM_KERNEL=" + std::string(env) +
                                    ": this CPU does not support it");
      return v;
    }
    throw std::invalid_argument("SILOFLOW_DEM_KERNEL=" + std::string(env) +
                                ": expected scalar, avx2 or avx512");
  }
  if (kernel_supported(KernelVariant::avx512)) return KernelVariant::avx512;
  if (kernel_supported(KernelVariant::avx2)) return KernelVariant::avx2;
  return KernelVariant::scalar;
}

void pair_forces(KernelVariant v, const PairKernelInput& in, const PairKernelOutput& out) {
  switch (v) {
    case KernelVariant::avx512: pair_forces_avx512(in, out); return;
    case KernelVariant::avx2: pair_forces_avx2(in, out); return;
    case KernelVariant::scalar: pair_forces_scalar(in, out); return;
  }
}

void pack_grain_records(KernelVariant v, const GrainArrays& a, std::size_t i0, std::size_t i1,
                        GrainRecord* records) {
  if (v == KernelVariant::avx512) pack_grain_records_avx512(a, i0, i1, records);
  else pack_grain_records_scalar(a, i0, i1, records);
}

// The order of the sums is that of the single scattering loop this kernel replaced (gravity, then
// the pairs the grain is partner in, in list order, then the grain's own pairs summed from 0).
void sum_pair_forces(const PairSumInput& in, double* __restrict fx, double* __restrict fy,
                     double* __restrict torque) {
  const double* __restrict pfx = in.pair_fx;
  const double* __restrict pfy = in.pair_fy;
  const double* __restrict pft = in.pair_ft;
  for (std::size_t i = 0; i < in.grains; ++i) {
    const double ri = in.radius[i];
    double sx = in.gravity_x * in.mass[i], sy = in.gravity_y * in.mass[i], st = 0;
    // As partner: -F (Newton's third law) and tau_j = -R_j F_t.
    for (std::uint32_t q = in.in_start[i]; q < in.in_start[i + 1]; ++q) {
      const std::uint32_t k = in.in_pair[q];
      sx -= pfx[k];
      sy -= pfy[k];
      st -= ri * pft[k];
    }
    double ox = 0, oy = 0, ot = 0;
    for (std::uint32_t k = in.start[i]; k < in.start[i + 1]; ++k) {
      ox += pfx[k];
      oy += pfy[k];
      ot -= ri * pft[k];
    }
    fx[i] = sx + ox;
    fy[i] = sy + oy;
    torque[i] = st + ot;
  }
}

}  // namespace silo::dem
