#pragma once
// `servobench describe [NAME]`: what the registries hold, from the same descriptions that
// read specs and records. Without a name: every scenario, law and declared metric, one
// line each. With a scenario's or a law's name (or "episode", "metrics"): each of its
// parameters (path, type, default, doc) and, for a scenario, its own metrics.

#include <string>

#include <nlohmann/json.hpp>

namespace servobench {

/// Every declaration, as data: {"scenarios": [{name, description, command, default_controller,
/// ideal_perception, parameters: [{path, type, default, range, doc}], spec_keys, metrics}],
/// "laws": [{name, kind ("twist" | "tcp_increment"), description, parameters, needs}],
/// "image_perturbations": [{name, description, stage, parameters}],
/// "metrics": [{name, unit, better, gated, abs, rel, description}] (every declared metric,
/// the scenarios' as task.NAME), "episode": [parameters]}: what `describe --json` prints and
/// the Python module's scenarios(), laws() and metrics() return, so that scripts read the
/// declarations rather than name a scenario, law or metric.
nlohmann::json Declarations();

/// The overview `run --help` ends with: scenarios and laws, one line each.
std::string RegistryOverview();

/// Prints the description (as_json: Declarations(), or the named scenario's or law's entry of
/// it); throws UsageError for a name no registry has.
void RunDescribeCommand(const std::string& name, bool as_json = false);

}  // namespace servobench
