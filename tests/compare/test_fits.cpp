// Fits on synthetic data with Gaussian noise (fixed seeds): the known parameters are recovered
// within 3 reported standard errors, and over many noise realisations the reported errors match
// the actual scatter of the estimates (ratio within [0.75, 1.33]) and cover ~95 % at 2 sigma.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "compare/fits/fits.hpp"

namespace silo {
namespace {

struct Truth {
  std::string name;
  double value;
};

// Runs `fit` on M noisy data sets; fit(rng) returns the estimated parameters with their errors.
void check_errors_are_honest(const std::vector<Truth>& truth,
                             const std::function<std::vector<FitParameter>(std::mt19937_64&)>& fit,
                             unsigned seed) {
  std::mt19937_64 rng(seed);
  constexpr int M = 300;
  const std::size_t p = truth.size();
  std::vector<double> sum(p, 0), sum2(p, 0), err_sum(p, 0);
  std::vector<int> within2(p, 0);
  for (int m = 0; m < M; ++m) {
    const auto est = fit(rng);
    ASSERT_EQ(est.size(), p);
    for (std::size_t j = 0; j < p; ++j) {
      const double dev = est[j].value - truth[j].value;
      if (m == 0) {  // one realisation: within 3 reported standard errors
        EXPECT_LT(std::abs(dev), 3 * est[j].error) << truth[j].name;
      }
      sum[j] += est[j].value;
      sum2[j] += est[j].value * est[j].value;
      err_sum[j] += est[j].error;
      if (std::abs(dev) < 2 * est[j].error) ++within2[j];
    }
  }
  for (std::size_t j = 0; j < p; ++j) {
    SCOPED_TRACE(truth[j].name);
    const double mean = sum[j] / M;
    const double sd = std::sqrt((sum2[j] - M * mean * mean) / (M - 1));
    const double mean_err = err_sum[j] / M;
    EXPECT_NEAR(mean, truth[j].value, 4 * sd / std::sqrt(double(M)) + 0.1 * sd);  // ~unbiased
    EXPECT_GT(mean_err / sd, 0.75);
    EXPECT_LT(mean_err / sd, 1.33);
    EXPECT_GT(within2[j], int(0.88 * M));
  }
}

TEST(Beverloo, RecoversParametersUnweighted) {
  const double C = 1.46, k = 0.8, phi0 = 0.84;
  std::vector<double> D;
  for (double d = 8; d <= 20; d += 1) D.push_back(d);
  check_errors_are_honest({{"C", C}, {"k", k}}, [&](std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, 1.0);
    std::vector<double> m;
    for (double d : D) m.push_back(beverloo_rate(d, C, k, phi0) + noise(rng));
    const BeverlooFit f = fit_beverloo(D, m, {}, phi0);
    EXPECT_TRUE(f.status.converged) << f.status.message;
    EXPECT_FALSE(f.status.weighted);
    EXPECT_EQ(f.status.dof, D.size() - 2);
    return std::vector<FitParameter>{f.C, f.k};
  }, 1);
}

TEST(Beverloo, RecoversParametersWeighted) {
  const double C = 1.46, k = 0.5, phi0 = 0.84;
  const std::vector<double> D{9, 10, 11, 12, 13, 14};  // the paper's orifices
  check_errors_are_honest({{"C", C}, {"k", k}}, [&](std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, 1.0);
    std::vector<double> m, sigma;
    for (double d : D) {
      const double exact = beverloo_rate(d, C, k, phi0);
      sigma.push_back(0.01 * exact);
      m.push_back(exact + sigma.back() * noise(rng));
    }
    const BeverlooFit f = fit_beverloo(D, m, sigma, phi0);
    EXPECT_TRUE(f.status.converged) << f.status.message;
    EXPECT_TRUE(f.status.weighted);
    EXPECT_GT(f.correlation, 0.5);  // a larger C' with a larger k fits nearly as well
    return std::vector<FitParameter>{f.C, f.k};
  }, 2);
}

TEST(Beverloo, NoiseFreeDataIsExact) {
  const std::vector<double> D{9, 10, 11, 12, 13, 14};
  std::vector<double> m;
  for (double d : D) m.push_back(beverloo_rate(d, 1.23, 0.7));
  const BeverlooFit f = fit_beverloo(D, m);
  EXPECT_NEAR(f.C.value, 1.23, 1e-9);
  EXPECT_NEAR(f.k.value, 0.7, 1e-8);
  EXPECT_THROW(fit_beverloo(std::vector<double>{9, 10}, std::vector<double>{1, 2}),
               std::invalid_argument);  // 2 points leave no degree of freedom
}

TEST(Janssen, ModelLimits) {
  // z -> 0: hydrostatic gamma z; z -> infinity: gamma W / (2 mu_w K); K -> 0: gamma z.
  EXPECT_NEAR(janssen_stress(1e-6, 0.6, 0.84, 40, 0.4), 0.84e-6, 1e-8 * 0.84e-6);
  EXPECT_NEAR(janssen_stress(1e5, 0.6, 0.84, 40, 0.4), 0.84 * 40 / (2 * 0.4 * 0.6), 1e-9);
  EXPECT_DOUBLE_EQ(janssen_stress(50, 0.0, 0.84, 40, 0.4), 0.84 * 50);
  EXPECT_NEAR(janssen_stress(50, 1e-12, 0.84, 40, 0.4), 0.84 * 50, 1e-9);
}

void janssen_case(bool weighted, unsigned seed) {
  const double K = 0.6, gamma = 0.84, W = 40, mu_w = 0.4;
  std::vector<double> z;
  for (double d = 25; d <= 350; d += 25) z.push_back(d);
  check_errors_are_honest({{"K", K}}, [&](std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, 1.0);
    std::vector<double> s, sigma;
    for (double d : z) {
      sigma.push_back(weighted ? 0.2 + 0.01 * d : 0.5);
      s.push_back(janssen_stress(d, K, gamma, W, mu_w) + sigma.back() * noise(rng));
    }
    const JanssenFit f = fit_janssen(z, s, gamma, W, mu_w, weighted ? sigma : std::vector<double>{});
    EXPECT_TRUE(f.status.converged) << f.status.message;
    EXPECT_EQ(f.status.weighted, weighted);
    return std::vector<FitParameter>{f.K};
  }, seed);
}

TEST(Janssen, RecoversKUnweighted) { janssen_case(false, 3); }
TEST(Janssen, RecoversKWeighted) { janssen_case(true, 4); }

std::vector<double> log_spaced(double lo, double hi, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(lo * std::pow(hi / lo, double(i) / (n - 1)));
  return v;
}

void mu_of_I_case(bool weighted, unsigned seed) {
  const double mu_s = 0.26, mu_2 = 0.65, I0 = 0.12;
  const auto I = log_spaced(1e-3, 1.0, 30);
  check_errors_are_honest({{"mu_s", mu_s}, {"mu_2", mu_2}, {"I0", I0}}, [&](std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, 1.0);
    std::vector<double> mu, sigma;
    for (double i : I) {
      sigma.push_back(weighted ? 0.003 + 0.01 * i : 0.005);
      mu.push_back(mu_of_I(i, mu_s, mu_2, I0) + sigma.back() * noise(rng));
    }
    const MuOfIFit f = fit_mu_of_I(I, mu, weighted ? sigma : std::vector<double>{});
    EXPECT_TRUE(f.status.converged) << f.status.message;
    EXPECT_DOUBLE_EQ(f.I_min, 1e-3);
    EXPECT_DOUBLE_EQ(f.I_max, 1.0);
    return std::vector<FitParameter>{f.mu_s, f.mu_2, f.I0};
  }, seed);
}

TEST(MuOfI, RecoversParametersUnweighted) { mu_of_I_case(false, 5); }
TEST(MuOfI, RecoversParametersWeighted) { mu_of_I_case(true, 6); }

TEST(MuOfI, TomlBlockParsesBackAsTheFit) {
  const auto I = log_spaced(1e-3, 0.5, 20);
  std::vector<double> mu;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.004);
  for (double i : I) mu.push_back(mu_of_I(i, 0.25, 0.6, 0.3) + noise(rng));
  mu[3] = std::nan("");  // dropped
  const MuOfIFit f = fit_mu_of_I(I, mu);
  EXPECT_EQ(f.status.n_points, 19u);
  const std::string text = rheology_toml(f);
  const toml::table t = toml::parse(text);
  const auto* r = t["rheology"].as_table();
  ASSERT_NE(r, nullptr) << text;
  EXPECT_EQ(r->size(), 3u);
  EXPECT_NEAR(t["rheology"]["mu_s"].value<double>().value(), f.mu_s.value, 1e-5 * f.mu_s.value);
  EXPECT_NEAR(t["rheology"]["mu_2"].value<double>().value(), f.mu_2.value, 1e-5 * f.mu_2.value);
  EXPECT_NEAR(t["rheology"]["I0"].value<double>().value(), f.I0.value, 1e-5 * f.I0.value);
  EXPECT_NE(text.find("# +- "), std::string::npos);
  EXPECT_NE(text.find("scaled by chi2/dof"), std::string::npos);
}

TEST(Collapse, PerfectAndImperfectScaling) {
  // v_k(x) = s_k (2 - 0.5 x), sampled on different x: linear interpolation is exact.
  const std::vector<double> s{1.0, 2.0, 3.5};
  std::vector<Curve> curves;
  for (std::size_t k = 0; k < s.size(); ++k) {
    Curve c;
    for (double x = -3.0 + 0.3 * double(k); x <= 3.0; x += 0.5 + 0.1 * double(k)) {
      c.x.push_back(x);
      c.v.push_back(s[k] * (2 - 0.5 * x));
    }
    curves.push_back(c);
  }
  const CollapseQuality good = collapse_quality(curves, s);
  EXPECT_LT(good.mean_relative_spread, 1e-14);
  EXPECT_GT(good.n_points, 10u);
  EXPECT_NEAR(good.x_min, -2.4, 1e-12);

  // Wrong scales for two curves of amplitude 1 and 2: u = f, 2f, so r = sd/mean = 0.7071/1.5.
  const std::vector<Curve> two{curves[0], curves[1]};
  const std::vector<double> ones{1.0, 1.0};
  const CollapseQuality bad = collapse_quality(two, ones);
  EXPECT_NEAR(bad.mean_relative_spread, std::sqrt(0.5) / 1.5, 1e-12);
  EXPECT_NEAR(bad.max_relative_spread, std::sqrt(0.5) / 1.5, 1e-12);

  EXPECT_THROW(collapse_quality(std::vector<Curve>{curves[0]}, std::vector<double>{1.0}),
               std::invalid_argument);
  Curve far{{10, 11}, {1, 1}};
  EXPECT_THROW(collapse_quality(std::vector<Curve>{curves[0], far}, ones), std::invalid_argument);
}

}  // namespace
}  // namespace silo
