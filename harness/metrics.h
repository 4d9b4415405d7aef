#pragma once
// Metrics are declared once: name, unit, which way is better, the compare tolerance and a
// one-line meaning. The loop declares its own and those several scenarios share
// (LoopMetrics(), metrics.cc); a scenario declares its own in its registry entry
// (ScenarioEntry::metrics, recorded under metrics.task). Summaries keep every metric a
// record holds, compare gates or reports them by these declarations, tolerance files may
// name any of them, and `run` and `describe` print them: nothing else lists metric names.

#include <optional>
#include <string>
#include <vector>

#include "config/registry.h"

namespace servobench {

enum class Better { kLower, kHigher, kNeither };

struct MetricSpec {
  // as a summary names it: "path_length_m", or a scenario's own "task.axis_angle_deg"
  std::string name;
  std::string unit;                  // "mm", "deg", "px", "1" (a ratio or a flag) …
  Better better = Better::kLower;
  std::string description;           // one line: what it measures
  // compare's default gate: a change worse than max(abs, rel·|base|) is a regression.
  // Ungated metrics are reported when they change; a tolerance file can gate any of them
  bool gated = false;
  double abs_tolerance = 0, rel_tolerance = 0;

  MetricSpec Gate(double abs, double rel) const {
    MetricSpec m = *this;
    m.gated = true;
    m.abs_tolerance = abs;
    m.rel_tolerance = rel;
    return m;
  }
};

inline MetricSpec LowerIsBetter(std::string name, std::string unit, std::string description) {
  return {std::move(name), std::move(unit), Better::kLower, std::move(description)};
}
inline MetricSpec HigherIsBetter(std::string name, std::string unit, std::string description) {
  return {std::move(name), std::move(unit), Better::kHigher, std::move(description)};
}
/// A measurement with no better direction (a start's property, a count of events).
inline MetricSpec Measured(std::string name, std::string unit, std::string description) {
  return {std::move(name), std::move(unit), Better::kNeither, std::move(description)};
}

using MetricRegistry = Registry<MetricSpec>;

/// The loop's metrics and those scenarios share (EpisodeMetrics::values, iterations,
/// sim_time_s) and the summary's success_rate.
const MetricRegistry& LoopMetrics();

/// Every declared metric: the loop's, then each registered scenario's own under "task."
/// (a name two scenarios declare is listed once, as the first declares it).
std::vector<MetricSpec> DeclaredMetrics();
std::optional<MetricSpec> FindDeclaredMetric(const std::string& name);

/// "lower" | "higher" | "neither"
const char* BetterName(Better better);

/// The summary's share of converged episodes (a group's, declared with the loop's).
inline constexpr const char* kSuccessRate = "success_rate";

/// The prefix of a scenario's own metrics in summaries and tolerance files.
inline constexpr const char* kTaskMetricPrefix = "task.";

}  // namespace servobench
