#include "bench/statistics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>

namespace servobench {
namespace {

double LogChoose(double n, double k) { return std::lgamma(n + 1) - std::lgamma(k + 1) - std::lgamma(n - k + 1); }

// P(Binomial(n, p) = k)
double BinomialPmf(int k, int n, double p) {
  if (k < 0 || k > n) return 0;
  if (p <= 0) return k == 0 ? 1 : 0;
  if (p >= 1) return k == n ? 1 : 0;
  return std::exp(LogChoose(n, k) + k * std::log(p) + (n - k) * std::log1p(-p));
}

// P(Binomial(n, p) ≥ k), summed from the nearer end by the ratio of successive terms
double BinomialTail(int k, int n, double p) {
  if (k <= 0) return 1;
  if (k > n) return 0;
  if (p <= 0) return 0;
  if (p >= 1) return 1;
  const double odds = p / (1 - p);
  double sum = 0;
  if (k > n * p) {   // the upper tail, terms shrinking away from the mode
    double term = BinomialPmf(k, n, p);
    for (int j = k; j <= n && term > 1e-18 * sum; ++j) {
      sum += term;
      term *= odds * (n - j) / (j + 1);
    }
    return std::min(1.0, sum);
  }
  double term = BinomialPmf(k - 1, n, p);
  for (int j = k - 1; j >= 0 && term > 1e-18 * sum; --j) {
    sum += term;
    term *= j / (odds * (n - j + 1));
  }
  return std::max(0.0, 1 - sum);
}

double NormalUpperTail(double z) { return 0.5 * std::erfc(z / std::sqrt(2.0)); }

// P(U ≥ u) for the Mann–Whitney U of samples of m and n without ties: the coefficients
// of the Gaussian binomial [m + n choose m]_q = ∏_{i=1..m} (1 − q^(n+i)) / (1 − q^i),
// whose q^u coefficient counts the orderings with U = u
double ExactUUpperTail(int m, int n, int u) {
  if (m > n) std::swap(m, n);
  const int degree = m * n;
  std::vector<double> c(degree + 1, 0.0);
  c[0] = 1;
  for (int i = 1; i <= m; ++i) {
    const int up = n + i;
    for (int d = degree; d >= up; --d) c[d] -= c[d - up];   // × (1 − q^(n+i))
    for (int d = i; d <= degree; ++d) c[d] += c[d - i];     // ÷ (1 − q^i)
  }
  const double total = std::accumulate(c.begin(), c.end(), 0.0);
  double tail = 0;
  for (int d = std::max(0, u); d <= degree; ++d) tail += c[d];
  return tail / total;
}

}  // namespace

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

std::vector<std::pair<double, double>> BootstrapMedianDistribution(std::vector<double> x) {
  if (x.empty()) throw std::invalid_argument("BootstrapMedianDistribution of no values");
  std::sort(x.begin(), x.end());
  const int n = static_cast<int>(x.size());
  const int a = n % 2 ? (n + 1) / 2 : n / 2;   // the (lower) middle order statistic
  // P(the a-th order statistic of a resample is x_(i)) = P(N_i ≥ a) − P(N_(i−1) ≥ a)
  std::vector<double> at_least(n + 1);
  for (int i = 0; i <= n; ++i) at_least[i] = BinomialTail(a, n, double(i) / n);
  std::map<double, double> mass;   // value → probability
  for (int i = 1; i <= n; ++i) {
    const double p_i = at_least[i] - at_least[i - 1];
    if (p_i < 1e-15) continue;   // ranks that far from the middle never make the median
    if (n % 2) {
      mass[x[i - 1]] += p_i;
      continue;
    }
    // even n: the median is (x_(i) + x_(j)) / 2 with j the (a+1)-th order statistic; j > i
    // needs N_i = a exactly (and N_(i−1) < a), then the n − a other draws, uniform over
    // the ranks above i, first hit rank j
    const double q_i = std::max(0.0, BinomialPmf(a, n, double(i) / n) -
                                         BinomialPmf(a, n, double(i - 1) / n) *
                                             std::pow(double(n - i) / (n - i + 1), n - a));
    mass[x[i - 1]] += std::max(0.0, p_i - q_i);   // j = i: rank i drawn at least twice across a
    for (int j = i + 1; j <= n && q_i > 0; ++j) {
      const double none_below = std::pow(double(n - j + 1) / (n - i), n - a);
      const double none_to = std::pow(double(n - j) / (n - i), n - a);
      mass[0.5 * (x[i - 1] + x[j - 1])] += q_i * (none_below - none_to);
      if (none_to < 1e-16) break;
    }
  }
  return {mass.begin(), mass.end()};
}

std::pair<double, double> BootstrapMedianInterval(const std::vector<double>& values) {
  const auto distribution = BootstrapMedianDistribution(values);
  double total = 0;
  for (const auto& [v, p] : distribution) total += p;
  auto quantile = [&](double q) {
    double cumulative = 0;
    for (const auto& [v, p] : distribution) {
      cumulative += p / total;
      if (cumulative >= q - 1e-12) return v;
    }
    return distribution.back().first;
  };
  return {quantile(0.025), quantile(0.975)};
}

Improvement ProbabilityOfImprovement(const std::vector<double>& scores, uint64_t seed, int resamples) {
  Improvement out;
  if (scores.empty()) return out;
  const int n = static_cast<int>(scores.size());
  int wins = 0, ties = 0;
  for (double s : scores) {
    wins += s > 0.75;
    ties += s > 0.25 && s < 0.75;
  }
  out.probability = (wins + 0.5 * ties) / n;
  // a resample of the pairs is a multinomial draw of (wins, ties, losses): two binomials
  std::mt19937_64 rng(seed);
  std::binomial_distribution<int> draw_wins(n, double(wins) / n);
  const double p_tie_rest = wins < n ? std::min(1.0, double(ties) / (n - wins)) : 0.0;
  std::vector<double> means(resamples);
  for (double& m : means) {
    const int w = draw_wins(rng);
    const int t = ties > 0 && w < n ? std::binomial_distribution<int>(n - w, p_tie_rest)(rng) : 0;
    m = (w + 0.5 * t) / n;
  }
  out.low = Quantile(means, 0.025);
  out.high = Quantile(means, 0.975);
  return out;
}

std::pair<double, double> StratifiedBootstrapInterval(
    const std::vector<std::vector<double>>& strata,
    const std::function<double(const std::vector<std::vector<double>>&)>& statistic, uint64_t seed, int resamples) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<double>> resample(strata.size());
  std::vector<double> values(resamples);
  for (double& value : values) {
    for (size_t s = 0; s < strata.size(); ++s) {
      const std::vector<double>& from = strata[s];
      resample[s].resize(from.size());
      // an index uniform in [0, n): the top bits of a 64-bit draw times n, which (unlike
      // std::uniform_int_distribution) is the same with every standard library
      for (double& x : resample[s]) {
        x = from[static_cast<size_t>((static_cast<unsigned __int128>(rng()) * from.size()) >> 64)];
      }
    }
    value = statistic(resample);
  }
  return {Quantile(values, 0.025), Quantile(values, 0.975)};
}

double FisherExactTest(int k1, int n1, int k2, int n2) {
  if (n1 <= 0 || n2 <= 0) return 1;
  const int successes = k1 + k2, total = n1 + n2;
  // P(X = x) for X successes among the n1 of the first sample
  auto pmf = [&](int x) {
    if (x < 0 || x > n1 || successes - x < 0 || successes - x > n2) return 0.0;
    return std::exp(LogChoose(n1, x) + LogChoose(n2, successes - x) - LogChoose(total, successes));
  };
  const double observed = pmf(k1) * (1 + 1e-7);   // R's and scipy's tolerance for equal probabilities
  double p = 0;
  for (int x = std::max(0, successes - n2); x <= std::min(n1, successes); ++x) {
    if (pmf(x) <= observed) p += pmf(x);
  }
  return std::min(1.0, p);
}

double MannWhitneyUTest(const std::vector<double>& x, const std::vector<double>& y) {
  const int n1 = static_cast<int>(x.size()), n2 = static_cast<int>(y.size());
  if (n1 == 0 || n2 == 0) return 1;
  // midranks of the pooled sample, and the tie groups' sizes
  std::vector<std::pair<double, int>> pooled;
  for (double v : x) pooled.push_back({v, 0});
  for (double v : y) pooled.push_back({v, 1});
  std::sort(pooled.begin(), pooled.end());
  const int n = n1 + n2;
  double rank_sum_x = 0, tie_term = 0;
  bool ties = false;
  for (int i = 0; i < n;) {
    int j = i;
    while (j < n && pooled[j].first == pooled[i].first) ++j;
    const double midrank = 0.5 * (i + 1 + j);
    for (int k = i; k < j; ++k) rank_sum_x += pooled[k].second == 0 ? midrank : 0;
    const double t = j - i;
    tie_term += t * t * t - t;
    ties |= t > 1;
    i = j;
  }
  const double u1 = rank_sum_x - n1 * (n1 + 1) / 2.0;
  const double u = std::max(u1, double(n1) * n2 - u1);
  if (!ties && (n1 <= 8 || n2 <= 8)) {
    return std::min(1.0, 2 * ExactUUpperTail(n1, n2, static_cast<int>(std::lround(u))));
  }
  const double sd = std::sqrt(n1 * double(n2) / 12 * ((n + 1) - tie_term / (double(n) * (n - 1))));
  if (sd == 0) return 1;
  return std::min(1.0, 2 * NormalUpperTail((u - n1 * double(n2) / 2 - 0.5) / sd));
}

}  // namespace servobench
