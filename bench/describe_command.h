#pragma once
// `servobench describe [NAME]`: what the registries hold, from the same descriptions that
// read specs and records. Without a name: every scenario, law and declared metric, one
// line each. With a scenario's or a law's name (or "episode", "metrics"): each of its
// parameters (path, type, default, doc) and, for a scenario, its own metrics.

#include <string>

namespace servobench {

/// The overview `run --help` ends with: scenarios and laws, one line each.
std::string RegistryOverview();

/// Prints the description; throws UsageError for a name no registry has.
void RunDescribeCommand(const std::string& name);

}  // namespace servobench
