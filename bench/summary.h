#pragma once
// summary.json of a sweep (servobench.summary/2): per group (GroupKey: the law with its
// parameters and what the scenario groups by) the success rate with its 95% Wilson
// interval and, over converged episodes, the median, quartiles, interquartile mean and a
// 95% bootstrap interval of the median of every metric they measured, with metadata.

#include <vector>

#include <nlohmann/json.hpp>

#include "bench/sweep_spec.h"

namespace servobench {

/// {median, q1, q3, n} of the values, quartiles by linear interpolation between order
/// statistics (Hyndman and Fan's type 7, numpy's default); null quartiles without values.
nlohmann::json Quartiles(std::vector<double> values);

/// Quartiles plus the interquartile mean ("iqm") and a 95% bootstrap interval of the
/// median ("median_ci95", seeded from seed_text: deterministic).
nlohmann::json Distribution(const std::vector<double>& values, const std::string& seed_text);

/// Records that are not episodes of this spec (another spec, another code version) are
/// left out; episodes without a record are counted as missing.
nlohmann::json Summarize(const SweepSpec& spec, const std::vector<nlohmann::json>& records);

}  // namespace servobench
