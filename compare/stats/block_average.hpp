// Means with honest standard errors for correlated time series (flow rate samples, field snapshots)
// and for ensembles of independent runs. Pure functions.
//
// Block averaging (Flyvbjerg & Petersen 1989): cut the series into n_b non-overlapping blocks of L
// consecutive samples; if L is much longer than the correlation time the block means are nearly
// independent, and
//   mean = (1/n_b) sum_b m_b,   stderr = sqrt( sum_b (m_b - mean)^2 / (n_b (n_b - 1)) ).
// When N is not a multiple of L the N - n_b L leftover samples are dropped from the START of the
// series (the samples nearest the transient). At least 2 blocks are needed (else
// std::invalid_argument).
#pragma once

#include <cstddef>
#include <limits>
#include <span>

namespace silo {

struct Estimate {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std_error = std::numeric_limits<double>::quiet_NaN();
  std::size_t count = 0;         // blocks (or runs) the error was estimated from
  std::size_t block_length = 0;  // samples per block (1 for runs)
};

// Splits the series into `block_count` blocks of floor(N / block_count) samples.
Estimate block_mean_by_count(std::span<const double> series, std::size_t block_count);

// Blocks of `block_length` samples; floor(N / block_length) of them.
Estimate block_mean_by_length(std::span<const double> series, std::size_t block_length);

// Mean over independent runs (one value per run) and its standard error s / sqrt(n), s the sample
// standard deviation (n - 1). Needs at least 2 values.
Estimate mean_across_runs(std::span<const double> run_values);

// Drift test for a steady window: the first and second halves of the series (the middle sample
// dropped if N is odd) are each block averaged with blocks of `block_length` samples, and
//   z = (mean_2 - mean_1) / sqrt(stderr_1^2 + stderr_2^2).
// |z| > ~3 means the window is not steady. Needs at least 2 blocks per half.
struct DriftTest {
  Estimate first_half, second_half;
  double z = std::numeric_limits<double>::quiet_NaN();
};
DriftTest drift_test(std::span<const double> series, std::size_t block_length);

}  // namespace silo
