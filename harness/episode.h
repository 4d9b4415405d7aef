#pragma once
// Running one servoing episode of any scenario: reading its configuration against the
// registries (the scenario's and the law's descriptions) and RunEpisode. The scenario
// (scenario.h, one file each under harness/scenarios/) sets the episode up and says what
// each servo phase observes and commands; the one servo loop (servo_loop.h) runs every
// phase: render → perceive → control → command → physics at the control rate, until the
// law's goal is reached, it times out, loses its features, hits a joint limit or diverges.
// The types it reads and writes are below it: episode_config.h and episode_record.h.

#include <string>
#include <vector>

#include "harness/episode_config.h"
#include "harness/episode_record.h"

namespace servobench {

class Renderer;

/// Reads an episode configuration in the form records carry it ({scenario, controller:
/// {name, ...parameters}, seed, episode: {...}, scenario_params: {...}}); missing
/// fields take the scenario's and the law's defaults. Throws ConfigError with the JSON
/// path of the first problem.
EpisodeConfig EpisodeConfigFromJson(const Json& j, const std::string& path = "$");
/// The resolved configuration, every field written: the episode's identity.
Json EpisodeConfigToJson(const EpisodeConfig& config);
/// A scenario at its defaults with a law (empty: the scenario's default law).
EpisodeConfig DefaultEpisodeConfig(const std::string& scenario, const std::string& controller = "");

/// The summary group of an episode: the law with its non-default parameters, then what
/// the scenario groups by ("blob2d gains=0.1 calibration=coarse").
std::string GroupKey(const EpisodeConfig& config);
/// The law's part of the group key: its name, the parameters that differ from its
/// defaults, its gains ("point_ibvs[interaction=desired] gains=0.1").
std::string LawKey(const EpisodeConfig& config);

/// Runs one episode. Throws ConfigError for a renderer that does not fit the
/// configuration and EnvironmentError for a missing model; every failure of the episode
/// itself ends it with a reason instead. renderer may be null with ideal perception; the
/// sink sees frames only with rendered perception.
EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer* renderer,
                         const FrameSink& sink = {});
inline EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer& renderer,
                                const FrameSink& sink = {}) {
  return RunEpisode(config, &renderer, sink);
}

/// The registered scenarios' names.
std::vector<std::string> ScenarioNames();

}  // namespace servobench
