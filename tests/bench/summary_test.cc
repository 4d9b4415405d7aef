// Summary statistics against their definitions.

#include "bench/summary.h"

#include <cmath>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "bench/statistics.h"

namespace servobench {
namespace {

// Hyndman and Fan's type 7 (numpy.percentile's default "linear"): for 1, 2, 3, 4 the
// quartiles are 1.75, 2.5, 3.25; for 1..5 they are 2, 3, 4
TEST(SummaryTest, QuartilesInterpolateLinearlyBetweenOrderStatistics) {
  const Json q = Quartiles({4, 1, 3, 2});
  EXPECT_DOUBLE_EQ(q["q1"].get<double>(), 1.75);
  EXPECT_DOUBLE_EQ(q["median"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(q["q3"].get<double>(), 3.25);
  EXPECT_EQ(q["n"], 4);
  const Json odd = Quartiles({5, 3, 1, 4, 2});
  EXPECT_DOUBLE_EQ(odd["q1"].get<double>(), 2);
  EXPECT_DOUBLE_EQ(odd["median"].get<double>(), 3);
  EXPECT_DOUBLE_EQ(odd["q3"].get<double>(), 4);
  const Json one = Quartiles({7});
  EXPECT_DOUBLE_EQ(one["q1"].get<double>(), 7);
  EXPECT_DOUBLE_EQ(one["q3"].get<double>(), 7);
  EXPECT_TRUE(Quartiles({})["median"].is_null());
}

// Wilson's interval against its closed forms at the ends (k = 0: upper = z²/(n + z²)),
// its symmetry W(k, n) = 1 − W(n − k, n), and its coverage by simulation
TEST(SummaryTest, WilsonIntervalMatchesItsClosedFormsAndCovers95Percent) {
  const double z2 = 1.959963984540054 * 1.959963984540054;
  for (int n : {1, 3, 10, 50}) {
    const auto [lo0, hi0] = WilsonInterval(0, n);
    EXPECT_NEAR(lo0, 0, 1e-12);
    EXPECT_NEAR(hi0, z2 / (n + z2), 1e-12) << n;
    for (int k = 0; k <= n; ++k) {
      const auto [lo, hi] = WilsonInterval(k, n);
      const auto [mlo, mhi] = WilsonInterval(n - k, n);
      EXPECT_NEAR(lo, 1 - mhi, 1e-12);
      EXPECT_NEAR(hi, 1 - mlo, 1e-12);
      EXPECT_LE(lo, double(k) / n);
      EXPECT_GE(hi, double(k) / n);
    }
  }
  EXPECT_EQ(WilsonInterval(0, 0), std::make_pair(0.0, 1.0));
  std::mt19937_64 rng(7);
  std::bernoulli_distribution success(0.3);
  int covered = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    int k = 0;
    for (int i = 0; i < 40; ++i) k += success(rng);
    const auto [lo, hi] = WilsonInterval(k, 40);
    covered += lo <= 0.3 && 0.3 <= hi;
  }
  EXPECT_NEAR(double(covered) / trials, 0.95, 0.02);
}

TEST(SummaryTest, InterquartileMeanDropsAQuarterAtEachEnd) {
  EXPECT_DOUBLE_EQ(InterquartileMean({8, 1, 7, 2, 6, 3, 5, 4}), 4.5);          // mean of 3..6
  EXPECT_DOUBLE_EQ(InterquartileMean({1, 2, 3, 4, 5, 6, 7, 8, 9, 100}), 5.5);  // 3..8: the outlier is gone
  EXPECT_DOUBLE_EQ(InterquartileMean({5}), 5);
}

// The exact bootstrap distribution of the median against its definition, resampling: for
// odd and even n, with ties, every value's probability within 5 standard errors of its
// frequency over 200,000 resamples, and the probabilities summing to 1
TEST(SummaryTest, ExactBootstrapOfTheMedianMatchesResampling) {
  std::mt19937_64 rng(5);
  for (const std::vector<double>& x : std::vector<std::vector<double>>{
           {3, 1, 4, 1.5, 9}, {2, 7, 1, 8, 2.5, 9.5}, {1, 2, 2, 3, 5, 5, 5, 8}, {4, 4, 4}, {6, 1}}) {
    const auto exact = BootstrapMedianDistribution(x);
    double total = 0;
    for (const auto& [v, p] : exact) total += p;
    EXPECT_NEAR(total, 1, 1e-9) << x.size();
    const int resamples = 200000;
    std::map<double, int> counts;
    std::uniform_int_distribution<size_t> pick(0, x.size() - 1);
    std::vector<double> sample(x.size());
    for (int b = 0; b < resamples; ++b) {
      for (double& v : sample) v = x[pick(rng)];
      ++counts[Quantile(sample, 0.5)];
    }
    for (const auto& [v, p] : exact) {
      const double frequency = double(counts[v]) / resamples;
      EXPECT_NEAR(frequency, p, 5 * std::sqrt(p * (1 - p) / resamples) + 1e-9) << "n " << x.size() << " value " << v;
      counts.erase(v);
    }
    for (const auto& [v, c] : counts) EXPECT_EQ(c, 0) << "resampling gave a median the exact distribution lacks: " << v;
  }
  EXPECT_EQ(BootstrapMedianInterval({2, 2, 2}), std::make_pair(2.0, 2.0));
}

TEST(SummaryTest, BootstrapIntervalOfTheMedianIsAsWideAsTheory) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0, 1);
  for (size_t n : {401, 400}) {
    std::vector<double> x(n);
    for (double& v : x) v = normal(rng);
    const auto a = BootstrapMedianInterval(x);
    const double median = Quantile(x, 0.5);
    EXPECT_LT(a.first, median);
    EXPECT_GT(a.second, median);
    // the median of n normals has standard error sqrt(π / 2n): the interval is about
    // 2 · 1.96 of it wide
    const double expected = 2 * 1.959964 * std::sqrt(M_PI / (2 * x.size()));
    EXPECT_NEAR(a.second - a.first, expected, 0.3 * expected) << n;
    const Json d = Distribution(x);
    EXPECT_EQ(d["median_ci95"].size(), 2u);
    EXPECT_DOUBLE_EQ(d["iqm"].get<double>(), InterquartileMean(x));
  }
}

// scipy 1.10.1 (Debian 12), scipy.stats.fisher_exact([[k1, n1 - k1], [k2, n2 - k2]])[1]
TEST(SummaryTest, FisherExactTestMatchesScipy) {
  EXPECT_NEAR(FisherExactTest(3, 10, 9, 10), 0.019766611097880443, 1e-12);
  EXPECT_NEAR(FisherExactTest(18, 20, 12, 20), 0.06483316160735517, 1e-12);
  EXPECT_NEAR(FisherExactTest(0, 5, 5, 5), 0.007936507936507938, 1e-12);
  EXPECT_NEAR(FisherExactTest(50, 100, 60, 100), 0.20070760013598074, 1e-10);
  EXPECT_NEAR(FisherExactTest(7, 8, 2, 9), 0.015220074043603458, 1e-12);
  EXPECT_DOUBLE_EQ(FisherExactTest(4, 8, 4, 8), 1.0);
}

// scipy 1.10.1, scipy.stats.mannwhitneyu(x, y).pvalue (two-sided, method "auto")
TEST(SummaryTest, MannWhitneyUTestMatchesScipy) {
  // exact: no ties, fewer than 9 values on a side
  EXPECT_NEAR(MannWhitneyUTest({1.1, 2.3, 0.7, 4.5, 3.3}, {5.1, 6.2, 2.9, 7.7, 8.8, 9.1}), 0.017316017316017316, 1e-12);
  // asymptotic with continuity correction, no ties
  std::vector<double> x2, y2;
  for (int i = 1; i <= 12; ++i) x2.push_back(i);
  for (int i = 13; i <= 22; ++i) y2.push_back(i);
  EXPECT_NEAR(MannWhitneyUTest(x2, y2), 8.733926588357827e-05, 1e-12);
  // asymptotic with ties (values rounded to 0.1)
  const std::vector<double> a = {0.3, 0.8, 0.3, -1.3, 0.9, 0.4, -0.5, 0.6, 0.4, 0.3, 0.0, 0.5, -0.7, -0.2, -0.5,
                                 0.6, 0.0, -0.3, -0.8, -0.3, 0.0, -0.3, 1.3, 1.0, -2.7, -1.9, -0.2, -0.4, 0.2, 0.2};
  const std::vector<double> b = {2.6, -0.6, 0.1, 2.5, 1.1, 1.2, -0.0, -1.1, 0.7, 0.6, -0.7, -0.2, 0.4, -0.4,
                                 0.4, 0.6, 0.5, -0.0, 1.1, 1.4, 0.8, -0.3, 1.2, -0.0, 1.4, -0.6, 1.4, 0.5,
                                 -0.7, 0.2, 0.6, 0.8, -0.5, -0.6, 0.7, 0.0, 0.7, 1.3, -1.1, 0.8};
  EXPECT_NEAR(MannWhitneyUTest(a, b), 0.03811626006368199, 1e-12);
  EXPECT_DOUBLE_EQ(MannWhitneyUTest(a, a), 1.0);
  EXPECT_DOUBLE_EQ(MannWhitneyUTest({}, a), 1.0);
}

// rliable's probability of improvement over paired episodes: its identities (all wins,
// all ties, a mix) and an interval that holds the estimate and is deterministic
TEST(SummaryTest, ProbabilityOfImprovementIsTheMeanScoreWithAnInterval) {
  const Improvement all = ProbabilityOfImprovement(std::vector<double>(20, 1.0), 1);
  EXPECT_DOUBLE_EQ(all.probability, 1);
  EXPECT_DOUBLE_EQ(all.low, 1);
  const Improvement ties = ProbabilityOfImprovement(std::vector<double>(20, 0.5), 1);
  EXPECT_DOUBLE_EQ(ties.probability, 0.5);
  EXPECT_DOUBLE_EQ(ties.low, 0.5);
  EXPECT_DOUBLE_EQ(ties.high, 0.5);
  std::vector<double> mix(100, 0.0);
  for (int i = 0; i < 70; ++i) mix[i] = 1;
  for (int i = 70; i < 80; ++i) mix[i] = 0.5;
  const Improvement m = ProbabilityOfImprovement(mix, 9), again = ProbabilityOfImprovement(mix, 9);
  EXPECT_DOUBLE_EQ(m.probability, 0.75);
  EXPECT_EQ(m.low, again.low);
  EXPECT_LT(m.low, 0.75);
  EXPECT_GT(m.high, 0.75);
  // a mean of n scores of variance s²: the interval about 2 · 1.96 · s / sqrt(n) wide
  const double var = (0.7 * 1 + 0.1 * 0.25) - 0.75 * 0.75;
  EXPECT_NEAR(m.high - m.low, 2 * 1.96 * std::sqrt(var / 100), 0.02);
}

}  // namespace
}  // namespace servobench
