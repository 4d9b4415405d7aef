#pragma once
// Statistics a summary and compare report, after Agarwal et al. (2021), "Deep RL at the
// edge of the statistical precipice" (rliable): intervals rather than bare point
// estimates, and the tests Google Benchmark's compare.py applies.

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace servobench {

/// The q-quantile (0 ≤ q ≤ 1) by linear interpolation between order statistics (Hyndman
/// and Fan's type 7, numpy's default). values need not be sorted; they must not be empty.
double Quantile(std::vector<double> values, double q);

/// The 95% Wilson score interval of a success rate of k in n (Wilson 1927), which, unlike
/// the normal approximation, stays inside [0, 1] and is honest for small n and rates near
/// 0 or 1. n = 0 gives [0, 1].
std::pair<double, double> WilsonInterval(int k, int n);

/// The interquartile mean: the mean of the middle half, floor(n/4) values dropped at
/// each end (scipy.stats.trim_mean(x, 0.25), as rliable computes it).
double InterquartileMean(std::vector<double> values);

/// The bootstrap distribution of the (type-7) median, computed exactly rather than by
/// resampling: every value the median of a resample (n draws with replacement) can take,
/// with its probability, sorted by value. With N_i ~ Binomial(n, i/n) the number of draws
/// of rank ≤ i, the a-th order statistic is x_(i) where N_(i-1) < a ≤ N_i; an even n's
/// median pairs the n/2-th and the next, which given N_i = n/2 is the first rank above i
/// that the other draws hit (Hutson & Ernst 2000: the exact bootstrap of L-estimators).
/// It is what infinitely many resamples converge to: deterministic, no seed, and fast
/// enough for summaries of 10^5 episodes.
std::vector<std::pair<double, double>> BootstrapMedianDistribution(std::vector<double> values);

/// The 95% percentile-bootstrap interval of the median: the 2.5% and 97.5% quantiles of
/// BootstrapMedianDistribution (the smallest value whose probability up to it reaches them).
std::pair<double, double> BootstrapMedianInterval(const std::vector<double>& values);

/// The probability that A beats B on paired episodes, as rliable's probability of
/// improvement with one run per task (each pair is a task): the mean of S over pairs,
/// S = 1 where A is better, 1/2 on a tie, 0 where B is; scores hold S per pair. With its
/// 95% percentile-bootstrap interval over pairs, from `resamples` multinomial resamples
/// drawn from seed (deterministic).
struct Improvement {
  double probability = 0.5;
  double low = 0, high = 1;
};
Improvement ProbabilityOfImprovement(const std::vector<double>& scores, uint64_t seed, int resamples = 2000);

/// The 95% stratified-bootstrap interval of a statistic of several strata of values
/// (rliable's stratified bootstrap: each resample draws every stratum's values with
/// replacement from that stratum alone, so each stratum keeps its size): the 2.5% and 97.5%
/// quantiles of the statistic over `resamples` resamples drawn from seed (deterministic).
/// An empty stratum stays empty.
std::pair<double, double> StratifiedBootstrapInterval(
    const std::vector<std::vector<double>>& strata,
    const std::function<double(const std::vector<std::vector<double>>&)>& statistic, uint64_t seed,
    int resamples = 2000);

/// The two-sided p-value of Fisher's exact test that successes k1 of n1 and k2 of n2 come
/// from one rate: the probability, under the hypergeometric law of the 2×2 table's
/// margins, of every table no more likely than the observed (scipy.stats.fisher_exact).
double FisherExactTest(int k1, int n1, int k2, int n2);

/// The two-sided p-value of the Mann–Whitney U test that x and y come from one
/// distribution (scipy.stats.mannwhitneyu, method "auto"): exact for samples without
/// ties where either has at most 8 values, else the normal approximation with tie and
/// continuity corrections. 1 when either sample is empty.
double MannWhitneyUTest(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace servobench
