// Summary statistics against their definitions.

#include "bench/summary.h"

#include <cmath>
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

TEST(SummaryTest, BootstrapIntervalOfTheMedianIsSeededAndAsWideAsTheory) {
  EXPECT_EQ(BootstrapMedianInterval({2, 2, 2}, 1), std::make_pair(2.0, 2.0));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> x(401);
  for (double& v : x) v = normal(rng);
  const auto a = BootstrapMedianInterval(x, 11), b = BootstrapMedianInterval(x, 11);
  EXPECT_EQ(a, b);   // deterministic for a seed
  const double median = Quantile(x, 0.5);
  EXPECT_LT(a.first, median);
  EXPECT_GT(a.second, median);
  // the median of n normals has standard error sqrt(π / 2n): the interval is about
  // 2 · 1.96 of it wide
  const double expected = 2 * 1.959964 * std::sqrt(M_PI / (2 * x.size()));
  EXPECT_NEAR(a.second - a.first, expected, 0.3 * expected);
  // a summary's distribution carries both
  const Json d = Distribution(x, "group\nmetric");
  EXPECT_EQ(d["median_ci95"].size(), 2u);
  EXPECT_DOUBLE_EQ(d["iqm"].get<double>(), InterquartileMean(x));
}

}  // namespace
}  // namespace servobench
