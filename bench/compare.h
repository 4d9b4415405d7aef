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
  std::string pair;              // --pair FIELD or K=V1:K=V2: a paired analysis instead (below)
};

/// `compare BASE NEW --pair WHAT` (BASE and NEW may be one summary): what a change did.
/// WHAT is `K=V1:K=V2` (groups of BASE whose field K is V1 against the groups of NEW whose K
/// is V2, all their other fields equal; K names a group field as summary --pool does:
/// gains, law, calibration, task, perturbation.pixel_noise_px) or a field alone (groups
/// equal in everything but it). Episodes pair by their order in their group (the spec's
/// expansion order: the same starts, seeds and noise draws where the specs differ only in
/// the paired field; groups of other sizes are left out and named). Per pair of groups:
/// the difference in success rate with its 95% bootstrap interval and McNemar's exact
/// p-value, and for each declared metric both measured, the median of the paired
/// differences over episodes that converged on both sides, its 95% bootstrap interval and
/// the sign test's exact p-value. An analysis, not a gate: exit 0 (2 for bad input).
int RunPairedAnalysis(const std::string& base_path, const std::string& new_path, const CompareOptions& options);

int RunCompareCommand(const std::string& base_path, const std::string& new_path, const CompareOptions& options);

}  // namespace servobench
