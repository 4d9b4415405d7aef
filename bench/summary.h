#pragma once
// summary.json of a sweep (servobench.summary/2): per group (GroupKey: the law with its
// parameters and what the scenario groups by) the success rate and, over converged
// episodes, the median and quartiles of every metric they measured, with metadata.

#include <vector>

#include <nlohmann/json.hpp>

#include "bench/sweep_spec.h"

namespace servobench {

/// Records that are not episodes of this spec (another spec, another code version) are
/// left out; episodes without a record are counted as missing.
nlohmann::json Summarize(const SweepSpec& spec, const std::vector<nlohmann::json>& records);

}  // namespace servobench
