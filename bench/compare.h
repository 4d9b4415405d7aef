#pragma once
// `servobench compare BASE NEW [--tolerances FILE] [--population] [--alpha A]
// [--allow-spec-change]`: compares two sweep summaries and exits 1 on a regression.
// It answers one of two questions:
// - paired (the default when both summaries list the same episodes: the same resolved
//   configurations, run by two builds): every episode whose outcome changed is listed;
//   converged → failed, or a gated metric worse than its tolerance, is a regression. A
//   single episode's regression is always visible. CI uses this.
// - population (--population, or summaries without common episodes: other specs,
//   controllers or machines): per group, a change beyond tolerance that is also
//   significant at α: Fisher's exact test for success rates, Mann–Whitney U for the
//   metrics' distributions over converged episodes (as Google Benchmark's compare.py).
// What it gates and reports are the declared metrics (harness/metrics.h: DeclaredMetrics)
// at their default tolerances: a gated metric worse than max(abs, rel · |base|) is a
// regression, an ungated one that moves beyond it is reported. Lost groups are one
// regression line each; summaries of different specs are refused
// (exit 2) unless allow_spec_change.

#include <string>
#include <vector>


namespace servobench {

struct CompareOptions {
  std::string tolerances_path;   // JSON {metric: {abs, rel}} over the defaults: any
                                 // declared metric, which it gates
  bool allow_spec_change = false;
  bool population = false;       // the population test even where episodes pair up
  double alpha = 0.05;           // significance level of the population test
};

int RunCompareCommand(const std::string& base_path, const std::string& new_path, const CompareOptions& options);

}  // namespace servobench
