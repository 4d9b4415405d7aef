#pragma once
// Running one servoing episode of any scenario: reading its configuration against the
// registries (the scenario's and the law's descriptions), the Episode as a state machine
// (Reset, then Step a cycle at a time, as dm_control's Environment and EnvPool's envs do)
// and RunEpisode, a loop over Step. The scenario (scenario.h, one file each under
// harness/scenarios/) sets the episode up and says what each servo phase observes and
// commands; the one servo loop (servo_loop.h) runs every phase's cycles: render →
// perceive → control → command → physics at the control rate, until the law's goal is
// reached, it times out, loses its features, hits a joint limit or diverges. The types it
// reads and writes are below it: episode_config.h and episode_record.h.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "harness/episode_config.h"
#include "harness/episode_record.h"
#include "harness/termination.h"

namespace servobench {

class Renderer;
class Scenario;
class ServoLoop;
class ServoPhase;
struct Next;

/// Reads an episode configuration in the form records carry it ({scenario, controller:
/// {name, ...parameters}, seed, episode: {...}, scenario_params: {...}}); missing
/// fields take the scenario's and the law's defaults. Throws ConfigError with the JSON
/// path of the first problem.
EpisodeConfig EpisodeConfigFromJson(const Json& j, const std::string& path = "$");
/// The resolved configuration, every field written: the episode's identity.
Json EpisodeConfigToJson(const EpisodeConfig& config);
/// The episode's identity: its configuration (as EpisodeConfigToJson writes it) with every
/// field at its default left out (the scenario's parameters', the law's, the loop's and its
/// perturbations'), the scenario, the law's name and the seed always in. A field added
/// later at its default leaves every identity, and so every sweep's episode ids, as they
/// were; a default that changes changes what an id runs, which compare then sees.
Json EpisodeIdentity(const EpisodeConfig& config);
/// A scenario at its defaults with a law (empty: the scenario's default law).
EpisodeConfig DefaultEpisodeConfig(const std::string& scenario, const std::string& controller = "");

/// The summary group of an episode: the law with its non-default parameters, then what
/// the scenario groups by ("blob2d gains=0.1 calibration=coarse").
std::string GroupKey(const EpisodeConfig& config);
/// The law's part of the group key: its name, the parameters that differ from its
/// defaults, its gains ("point_ibvs[interaction=desired] gains=0.1").
std::string LawKey(const EpisodeConfig& config);

/// One episode, stepped. Reset sets the scenario up and runs on to the first cycle's
/// observation; each Step is one cycle: the law's step on that observation, carried out,
/// then the next cycle's observation (through the scenario's next phase when the goal was
/// reached), until the episode ends; Finish judges it and gives its record. Between Steps
/// the phase's law is due (law_due) with what phase() observed: an environment stepped
/// from outside reads it there and hands its law the action (python/module.cc).
/// Everything an episode does runs inside Reset and Step, on the caller's thread.
class Episode {
 public:
  /// Throws ConfigError for a renderer that does not fit the configuration (see RunEpisode).
  Episode(const EpisodeConfig& config, Renderer* renderer, const FrameSink& sink = {});
  ~Episode();
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;

  void Reset();
  void Step();
  /// Ends the episode now with this end (an environment reset or closed mid-episode); a
  /// no-op once it has ended.
  void Abort(EpisodeEnd end);
  bool done() const { return end_.has_value(); }
  /// Whether the next Step asks the law of phase() (on its observed cycle).
  bool law_due() const;
  /// The phase whose cycle is observed, null once done.
  const ServoPhase* phase() const;
  /// How many phases have begun (a new phase is a new number, whatever its address).
  int phases_begun() const { return phases_begun_; }
  const EpisodeConfig& config() const { return config_; }
  ServoLoop& loop() { return *loop_; }
  /// Judges the ended episode and returns its record; once.
  EpisodeRecord Finish();

 private:
  // runs the step given, the episode's end when it throws one (or any fault of its own)
  MaybeEnd Guarded(const std::function<MaybeEnd()>& step);
  // runs phases until one has observed its first cycle, or the episode has ended
  void Enter(Next next);
  // the episode's end; the phase that was running measures itself (its judge) first
  void End(EpisodeEnd end);
  // the running phase's judge, once; the end it failed with, if it threw
  MaybeEnd JudgePhase();

  const EpisodeConfig config_;
  const FrameSink sink_;   // the loop keeps a reference: the episode holds the sink
  std::unique_ptr<Scenario> scenario_;
  std::unique_ptr<ServoLoop> loop_;
  std::unique_ptr<ServoPhase> phase_;
  std::function<Next(int)> then_;
  std::function<void()> judge_;   // the running phase's, until it has run
  std::optional<EpisodeEnd> end_;   // once ended; "converged" when the task is done
  bool reset_ = false, finished_ = false;
  int phases_begun_ = 0;
};

/// Runs one episode: Reset, Step until done, Finish. Throws ConfigError for a renderer that does not fit the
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
