// The pair force kernel (physics.md section 2, docs/performance.md): two passes over the half
// Verlet list instead of one scattering loop.
//   1. pair_forces: for every listed pair k = (i_k, j_k), the contact force on i_k (zero when the
//      disks do not touch) and its F_t, written to per-pair arrays. The loop has no branches and no
//      writes to grain arrays, so it vectorises over pairs (gathers of the grain state); it calls
//      the same pure contact_force that the tests use.
//   2. sum_pair_forces: for every grain, gravity minus the forces of the pairs it is partner in
//      (the list's transposed index) plus those of the pairs it heads (contiguous in the CSR
//      list), and tau = -R F_t of each. No scatter, so no write conflicts, and the order of every
//      sum is fixed by the list: a run is deterministic for a given build and machine. The order is
//      the one of the scattering loop this replaced (which keeps the trajectories of the tests'
//      small systems close to the old ones; bit for bit they differ: the old loop was compiled
//      with reassociation). The variants evaluate the same per-pair expressions (IEEE sqrt and
//      divide; the compiler contracts them alike in the release build), so they give the same
//      forces bit for bit there (tested).
// Variants of pass 1: the same loop compiled for AVX-512, AVX2+FMA and without vectorisation
// (dem/pair_kernel_*.cpp), chosen at run time: the widest the CPU supports, or
// SILOFLOW_DEM_KERNEL=scalar|avx2|avx512 (benchmarks; a checkpoint must resume with the variant
// that wrote it to continue bit for bit).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "dem/contact_law.hpp"

namespace silo::dem {

enum class KernelVariant { scalar, avx2, avx512 };

std::string_view kernel_name(KernelVariant v);
bool kernel_supported(KernelVariant v);  // the CPU can run it
// The widest supported variant, or the one SILOFLOW_DEM_KERNEL names (std::invalid_argument if it
// names an unknown or unsupported one).
KernelVariant default_kernel_variant();

// The grain state the pair kernel reads, one 64-byte record (a cache line) per grain, packed from
// Particles at the start of every force pass (pack_grain_records). A pair's two grains are then two
// cache lines instead of twelve scattered doubles, and the AVX-512 variant loads eight records and
// transposes them in registers instead of gathering each field (docs/performance.md).
struct alignas(64) GrainRecord {
  double x, y, vx, vy, omega, radius;
  double unused[2];  // to 64 bytes (kept 0)
};
static_assert(sizeof(GrainRecord) == 64);

struct GrainArrays {
  const double *x, *y, *vx, *vy, *omega, *radius;
};

// records[i] = grain i's state for i in [i0, i1), by the variant's own code (the AVX-512 one
// transposes eight grains at a time in registers); every variant writes the same records.
void pack_grain_records(KernelVariant v, const GrainArrays& a, std::size_t i0, std::size_t i1,
                        GrainRecord* records);

struct PairKernelInput {
  const GrainRecord* grains;                       // grain state (pack_grain_records)
  const std::uint32_t *first, *second;             // pair k = (first[k], second[k])
  const double* eta;                               // eta_n of each pair
  std::size_t pairs;
  ContactLaw law;
};

struct PairKernelOutput {
  double *fx, *fy, *ft;  // per pair: force on first[k] (second[k] gets -f), and F_t
};

void pair_forces(KernelVariant v, const PairKernelInput& in, const PairKernelOutput& out);

// The variants themselves (one translation unit each).
void pack_grain_records_scalar(const GrainArrays& a, std::size_t i0, std::size_t i1, GrainRecord* records);
void pack_grain_records_avx512(const GrainArrays& a, std::size_t i0, std::size_t i1, GrainRecord* records);
void pair_forces_scalar(const PairKernelInput& in, const PairKernelOutput& out);
void pair_forces_avx2(const PairKernelInput& in, const PairKernelOutput& out);
void pair_forces_avx512(const PairKernelInput& in, const PairKernelOutput& out);

struct PairSumInput {
  std::size_t grains;
  const double *mass, *radius;
  double gravity_x, gravity_y;
  const std::uint32_t* start;     // pairs headed by i: [start[i], start[i+1])
  const std::uint32_t* in_start;  // pairs with i as partner: in_pair[in_start[i] .. in_start[i+1])
  const std::uint32_t* in_pair;
  const double *pair_fx, *pair_fy, *pair_ft;
};

// fx = m g_x + sum of pair forces, fy likewise, torque = sum of -R F_t (pass 2).
void sum_pair_forces(const PairSumInput& in, double* fx, double* fy, double* torque);

}  // namespace silo::dem
