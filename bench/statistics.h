#pragma once
// Statistics a summary reports per group, after Agarwal et al. (2021), "Deep RL at the edge
// of the statistical precipice" (rliable): intervals rather than bare point estimates.

#include <cstdint>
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

/// A 95% percentile-bootstrap interval of the median: `resamples` resamples with
/// replacement drawn from seed, the 2.5% and 97.5% quantiles of their medians. The same
/// values and seed give the same interval.
std::pair<double, double> BootstrapMedianInterval(const std::vector<double>& values, uint64_t seed,
                                                  int resamples = 2000);

}  // namespace servobench
