#pragma once
// `servobench compare BASE NEW [--tolerances FILE] [--allow-spec-change]`: matches the
// groups of two sweep summaries, prints each gated metric's base, new and delta, marks
// regressions beyond tolerance. Returns 1 when there is any, 0 otherwise; summaries of
// different specs are refused (exit 2) unless allow_spec_change.

#include <string>
#include <vector>

namespace servobench {

struct Tolerance {
  const char* metric;       // summary field ("task.NAME": the scenario's own metric NAME)
  bool higher_is_better;
  double abs, rel;          // a change worse than max(abs, rel · |base|) is a regression
};

/// The gates compare applies by default: only metrics that can get worse in a real
/// sweep (the final feature errors are not among them: over converged episodes they are
/// below the convergence threshold by definition).
std::vector<Tolerance> DefaultTolerances();

int RunCompareCommand(const std::string& base_path, const std::string& new_path,
                      const std::string& tolerances_path, bool allow_spec_change = false);

}  // namespace servobench
