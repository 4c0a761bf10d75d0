// Block averages against the exact standard error of the mean of an AR(1) series.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "compare/stats/block_average.hpp"

namespace silo {
namespace {

// x_t = mu + y_t, y_t = a y_{t-1} + e_t, e_t ~ N(0, s^2), started from the stationary distribution.
std::vector<double> ar1(std::size_t n, double a, double s, double mu, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, s);
  std::vector<double> x(n);
  double y = noise(rng) / std::sqrt(1 - a * a);
  for (std::size_t t = 0; t < n; ++t) {
    x[t] = mu + y;
    y = a * y + noise(rng);
  }
  return x;
}

// Var(mean) = (s^2 / (1 - a^2)) / N [1 + 2 sum_{k=1}^{N-1} (1 - k/N) a^k].
double ar1_stderr_of_mean(std::size_t n, double a, double s) {
  const double N = static_cast<double>(n);
  double sum = 0, ak = 1;
  for (std::size_t k = 1; k < n && ak > 1e-300; ++k) {
    ak *= a;
    sum += (1 - static_cast<double>(k) / N) * ak;
  }
  return std::sqrt(s * s / (1 - a * a) / N * (1 + 2 * sum));
}

TEST(BlockAverage, Ar1StandardErrorMatchesTheory) {
  const std::size_t n = 200000;
  const double a = 0.9, s = 1.0, mu = 3.0;
  const auto x = ar1(n, a, s, mu, 12345);
  const double theory = ar1_stderr_of_mean(n, a, s);

  const Estimate e = block_mean_by_count(x, 50);  // blocks of 4000 >> correlation time ~ 19
  EXPECT_EQ(e.count, 50u);
  EXPECT_EQ(e.block_length, 4000u);
  EXPECT_NEAR(e.std_error / theory, 1.0, 0.3);
  EXPECT_NEAR(e.mean, mu, 4 * theory);

  const Estimate by_length = block_mean_by_length(x, 4000);
  EXPECT_DOUBLE_EQ(by_length.mean, e.mean);
  EXPECT_DOUBLE_EQ(by_length.std_error, e.std_error);

  // Treating correlated samples as independent underestimates the error by sqrt((1+a)/(1-a)) ~ 4.4.
  const Estimate naive = block_mean_by_length(x, 1);
  EXPECT_LT(naive.std_error, theory / 3);
}

TEST(BlockAverage, LeftoverSamplesAreDroppedFromTheStart) {
  const std::vector<double> x{100, 1, 2, 3, 4, 5, 6};  // 7 samples, 3 blocks of 2
  const Estimate e = block_mean_by_count(x, 3);
  EXPECT_DOUBLE_EQ(e.mean, 3.5);  // means 1.5, 3.5, 5.5
  EXPECT_DOUBLE_EQ(e.std_error, 2.0 / std::sqrt(3.0));
  EXPECT_THROW(block_mean_by_count(x, 1), std::invalid_argument);
  EXPECT_THROW(block_mean_by_length(x, 4), std::invalid_argument);  // one block only
}

TEST(BlockAverage, MeanAcrossRuns) {
  const std::vector<double> runs{1, 2, 3, 4};
  const Estimate e = mean_across_runs(runs);
  EXPECT_DOUBLE_EQ(e.mean, 2.5);
  EXPECT_NEAR(e.std_error, std::sqrt(5.0 / 3.0) / 2, 1e-15);
  EXPECT_EQ(e.count, 4u);
  EXPECT_THROW(mean_across_runs(std::vector<double>{1}), std::invalid_argument);
}

TEST(BlockAverage, DriftTestSeesATrendButNotNoise) {
  const std::size_t n = 100000;
  auto x = ar1(n, 0.9, 1.0, 0.0, 777);
  const DriftTest steady = drift_test(x, 2000);
  EXPECT_EQ(steady.first_half.count, 25u);
  EXPECT_LT(std::abs(steady.z), 3.5);
  // A linear drift of 1 over the window: the half means differ by 0.5, ~8 combined errors (0.063).
  for (std::size_t t = 0; t < n; ++t) x[t] += 1.0 * static_cast<double>(t) / static_cast<double>(n);
  const DriftTest drifting = drift_test(x, 2000);
  EXPECT_GT(drifting.z, 5.0);
}

}  // namespace
}  // namespace silo
