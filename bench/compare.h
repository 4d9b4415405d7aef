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
// Lost groups are one regression line each; summaries of different specs are refused
// (exit 2) unless allow_spec_change.

#include <string>
#include <vector>

namespace servobench {

struct Tolerance {
  const char* metric;       // summary field ("task.NAME": the scenario's own metric NAME)
  bool higher_is_better;
  double abs, rel;          // a change worse than max(abs, rel · |base|) is beyond tolerance
};

/// The gates compare applies by default: only metrics that can get worse in a real
/// sweep (the final feature errors are not among them: over converged episodes they are
/// below the convergence threshold by definition).
std::vector<Tolerance> DefaultTolerances();

struct CompareOptions {
  std::string tolerances_path;   // JSON {metric: {abs, rel}} over the defaults
  bool allow_spec_change = false;
  bool population = false;       // the population test even where episodes pair up
  double alpha = 0.05;           // significance level of the population test
};

int RunCompareCommand(const std::string& base_path, const std::string& new_path, const CompareOptions& options);

}  // namespace servobench
