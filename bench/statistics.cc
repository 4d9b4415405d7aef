#include "bench/statistics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace servobench {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) throw std::invalid_argument("Quantile of no values");
  std::sort(v.begin(), v.end());
  const double x = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(x));
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (v[j] - v[i]) * (x - i);
}

std::pair<double, double> WilsonInterval(int k, int n) {
  if (n <= 0) return {0.0, 1.0};
  constexpr double z = 1.959963984540054;   // the 97.5% point of the standard normal
  const double p = static_cast<double>(k) / n;
  const double z2n = z * z / n;
  const double centre = (p + z2n / 2) / (1 + z2n);
  const double half = z / (1 + z2n) * std::sqrt(p * (1 - p) / n + z2n / (4 * n));
  // exactly 0 and 1 at the ends, where rounding would leave them a hair inside
  return {k == 0 ? 0.0 : std::max(0.0, centre - half), k == n ? 1.0 : std::min(1.0, centre + half)};
}

double InterquartileMean(std::vector<double> v) {
  if (v.empty()) throw std::invalid_argument("InterquartileMean of no values");
  std::sort(v.begin(), v.end());
  const size_t cut = v.size() / 4;
  return std::accumulate(v.begin() + cut, v.end() - cut, 0.0) / (v.size() - 2 * cut);
}

std::pair<double, double> BootstrapMedianInterval(const std::vector<double>& values, uint64_t seed,
                                                  int resamples) {
  if (values.empty()) throw std::invalid_argument("BootstrapMedianInterval of no values");
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, values.size() - 1);
  std::vector<double> medians(resamples), sample(values.size());
  for (int b = 0; b < resamples; ++b) {
    for (double& x : sample) x = values[pick(rng)];
    medians[b] = Quantile(sample, 0.5);
  }
  return {Quantile(medians, 0.025), Quantile(medians, 0.975)};
}

}  // namespace servobench
