#include "compare/stats/block_average.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gsl/gsl_statistics_double.h>

namespace silo {
namespace {

// Mean and s / sqrt(n) of values that are taken as independent.
Estimate independent_mean(const std::vector<double>& values, std::size_t block_length) {
  Estimate e;
  e.count = values.size();
  e.block_length = block_length;
  e.mean = gsl_stats_mean(values.data(), 1, values.size());
  e.std_error = gsl_stats_sd_m(values.data(), 1, values.size(), e.mean) /
                std::sqrt(static_cast<double>(values.size()));
  return e;
}

Estimate blocks(std::span<const double> series, std::size_t block_count, std::size_t block_length,
                const char* who) {
  if (block_count < 2 || block_length == 0) {
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(series.size()) +
                                " samples give fewer than 2 blocks (block length " +
                                std::to_string(block_length) + ")");
  }
  const std::size_t skip = series.size() - block_count * block_length;  // leftover at the start
  std::vector<double> means(block_count);
  for (std::size_t b = 0; b < block_count; ++b) {
    means[b] = gsl_stats_mean(series.data() + skip + b * block_length, 1, block_length);
  }
  return independent_mean(means, block_length);
}

}  // namespace

Estimate block_mean_by_count(std::span<const double> series, std::size_t block_count) {
  const std::size_t length = block_count == 0 ? 0 : series.size() / block_count;
  return blocks(series, block_count, length, "block_mean_by_count");
}

Estimate block_mean_by_length(std::span<const double> series, std::size_t block_length) {
  const std::size_t count = block_length == 0 ? 0 : series.size() / block_length;
  return blocks(series, count, block_length, "block_mean_by_length");
}

Estimate mean_across_runs(std::span<const double> run_values) {
  if (run_values.size() < 2) {
    throw std::invalid_argument("mean_across_runs: needs at least 2 runs, got " +
                                std::to_string(run_values.size()));
  }
  return independent_mean(std::vector<double>(run_values.begin(), run_values.end()), 1);
}

DriftTest drift_test(std::span<const double> series, std::size_t block_length) {
  const std::size_t half = series.size() / 2;
  DriftTest t;
  t.first_half = block_mean_by_length(series.subspan(0, half), block_length);
  t.second_half = block_mean_by_length(series.subspan(series.size() - half, half), block_length);
  const double se = std::hypot(t.first_half.std_error, t.second_half.std_error);
  t.z = (t.second_half.mean - t.first_half.mean) / se;
  return t;
}

}  // namespace silo
