#pragma once
// summary.json of a sweep: per (controller, gains, calibration) group the success rate and
// the median and quartiles of iterations to converge, final feature and pose errors, path
// length and image-trajectory straightness (over converged episodes), with metadata.

#include <vector>

#include <nlohmann/json.hpp>

#include "bench/sweep_spec.h"

namespace servobench {

/// Records that are not episodes of this spec (another spec, another code version) are
/// left out; episodes without a record are counted as missing.
nlohmann::json Summarize(const SweepSpec& spec, const std::vector<nlohmann::json>& records);

/// The group key of an episode: "blob2d gains=0.1 calibration=coarse".
std::string GroupKey(const EpisodeConfig& config);

}  // namespace servobench
