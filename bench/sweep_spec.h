#pragma once
// Sweep specs (format 1, documented in docs/sweeps.md): scenario, controllers with their
// parameters and gains, the scenario's parameters and its own spec keys, start poses,
// perturbations, seeds and episode limits, expanded as a Cartesian product into
// fully resolved episode configurations.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "harness/episode.h"

namespace servobench {

/// How many episodes a spec may expand to unless --max-episodes says otherwise: about
/// 0.6 GB of resolved configurations, and 10^5 episodes are a large cluster sweep.
constexpr int64_t kDefaultMaxEpisodes = 100000;

struct SweepEpisode {
  int index = 0;             // position in the expansion (controller, gain, calibration, start, seed)
  EpisodeConfig config;
  std::string id;            // hash of the resolved configuration and the code version
  std::string group_key;     // GroupKey(config)
  int setting = 0;           // the scenario variant and seed: episodes of one setting differ only by their law
  std::string part;          // a spec of parts: the part's name (its group keys start with it)
  nlohmann::json tags;       // and the part's tags ({"task": .., "condition": ..}), null without
};

struct SweepSpec {
  nlohmann::json source;     // the spec as given
  std::string name;
  std::vector<SweepEpisode> episodes;   // empty where they went to a sink (ParseSweepSpec)
  int64_t episode_count = 0;            // the distinct episodes made
  int width = 320, height = 240, multisamples = 0;   // the workers' renderer
  int collapsed = 0;             // product entries that repeated an episode (left out)
  std::vector<std::string> warnings;   // what the user should know of the expansion
  // whether some episode draws its calibration noise, or its perturbation, from its seed
  bool seeds_draw_calibration = false, seeds_draw_perturbation = false;
};

/// Where the expansion puts each episode, in order, instead of SweepSpec::episodes: a
/// reader of 10^5 episodes (the summary) keeps what it needs of each, not each config.
using EpisodeSink = std::function<void(SweepEpisode&&)>;

/// Parses and validates a spec, then expands it into distinct episodes. A spec of parts
/// ({"format": 1, "controllers": [..], "parts": [{"name": .., "tags": {..}, "scenario": ..,
/// ...}, ...]}) is the union of its parts, each a spec of its own (any scenario) but for the
/// controllers, and the seeds and episode settings the top level gives them (a part's own
/// episode fields win). A product entry
/// that differs from an earlier one only by a seed that draws nothing (no calibration
/// noise, say) is the same episode and is left out, with a warning. Throws UsageError
/// naming the JSON path of the first problem ("$.controllers[1].gains[0]: ...").
/// A spec that expands to more than max_episodes episodes (before repeats are left out) is
/// refused before its episodes are made: a typo of 10^4 x 10^4 would fill the memory.
/// With a sink, the episodes go to it as they are made (episodes stays empty).
SweepSpec ParseSweepSpec(const nlohmann::json& spec, const std::string& code_version,
                         int64_t max_episodes = kDefaultMaxEpisodes, const EpisodeSink& sink = nullptr);
/// Reads a spec file; an unreadable file is an EnvironmentError, malformed JSON (a key
/// given twice, nesting deeper than kMaxJsonDepth included) a UsageError.
SweepSpec LoadSweepSpec(const std::string& path, const std::string& code_version,
                        int64_t max_episodes = kDefaultMaxEpisodes);

/// The embedded default spec: Cervera et al.'s 2D vs 3D comparison across gains and
/// calibration noise levels.
const char* DefaultSweepSpec();

/// A stable 64-bit FNV-1a hash, as 16 hex digits.
std::string StableHash(const std::string& text);

}  // namespace servobench
