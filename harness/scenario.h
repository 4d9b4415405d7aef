#pragma once
// The scenario interface, in the spirit of dm_control's Task: a scenario owns what is
// specific to it — its scene and start (from its parameters and seed), what each of its
// servo phases observes and through which perception, which kind of command it takes,
// when it has failed and why, and the metrics it measures. It never writes its own loop:
// Initialize sets the episode up and returns its first phase with what follows it (a
// Next, servo_loop.h: each phase's continuation returns the next phase, or the end), the
// episode (episode.h) steps every phase's cycles through the one ServoLoop (which owns
// cycle timing, the termination reasons, the trace and the generic metrics), and Judge
// measures the result, however the episode ended.
//
// A scenario is one file under harness/scenarios/ (CMake picks it up) that registers
// itself, its own metrics declared in its entry (metrics.h):
//
//   class MyScenario : public Scenario {
//    public:
//     struct Params { ...; template <typename V> void Describe(V& v); void Validate() const; };
//     static constexpr CommandKind kCommand = CommandKind::kTwist;
//     MyScenario(const EpisodeConfig& config, const Params& params);
//     Next Initialize(ServoLoop& loop) override {   // the scene, the goal, the start
//       ...
//       return Then(std::make_unique<MyPhase>(...), [this, &loop](int cycles) { ...; return Done(); });
//     }
//     void Judge(ServoLoop& loop) override;         // the metrics, from the record
//   };
//   [[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<MyScenario>(
//       "mine", "…", {HigherIsBetter("view_angle_deg", "deg", "…").Gate(1, 0)}));

#include <functional>
#include <memory>
#include <optional>
#include <type_traits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "config/json_archive.h"
#include "config/registry.h"
#include "controllers/observables.h"
#include "harness/episode_config.h"
#include "harness/episode_record.h"
#include "harness/metrics.h"
#include "harness/termination.h"

namespace servobench {

class ServoLoop;
struct Next;

/// The kind of command a scenario's phases take, and so the registry its law comes from.
enum class CommandKind {
  kTwist,          // an end-effector (or camera) twist: Controllers()
  kTcpIncrement,   // an increment of the TCP's state: TcpServoLaws()
};

class Scenario {
 public:
  virtual ~Scenario() = default;
  /// Sets the episode up (the scene, the goal, the start) and returns its first phase and
  /// its continuation, or the end when it cannot start (servo_loop.h's Next). The
  /// continuations may capture this scenario and the loop: both outlive every phase.
  virtual Next Initialize(ServoLoop& loop) = 0;
  /// Measures the end, however the episode ended (converged or not, from wherever it
  /// stopped: a judge must cope with an episode that never reached its servo). The
  /// episode calls it once, at its end; a scenario never calls it itself.
  virtual void Judge(ServoLoop& loop) { (void)loop; }
};

/// A sweep-spec key with a grammar of its own (the pliers' "calibration", the head's
/// "head"): each value it expands to is a patch of the scenario's parameters.
struct SpecAxis {
  std::string key;
  std::function<std::vector<Json>(const Json& value, const std::string& path)> expand;
};

struct ScenarioEntry {
  std::string name;
  std::string description;
  CommandKind command = CommandKind::kTwist;
  std::string default_controller;   // empty: the user must name one
  bool ideal_perception = false;    // has a render-free perception
  Json defaults;                    // its Params at their defaults
  std::vector<ParameterDoc> parameters;   // each leaf of them, for describe
  std::function<Json(const Json& params, const std::string& path)> resolve;
  std::function<void(LoopConfig*)> loop_defaults;          // image size, timeout …
  // what summaries group by: the label, then every other parameter that differs from
  // its default except those the label covers (and the start, which a group's episodes
  // draw)
  std::function<std::string(const Json& params)> group_label;
  std::set<std::string> labelled;
  std::vector<SpecAxis> axes;       // spec keys other than its parameters' names
  std::vector<MetricSpec> metrics;  // its own (metrics.task), named without "task."
  std::vector<FlagAlias> flags;     // its run flags (T::Flags(), if it has them)
  // whether the episode's seed draws anything with these parameters (pliers: only when
  // there is calibration noise): episodes that differ only by a seed that draws nothing
  // are one episode
  std::function<bool(const Json& params)> draws_from_seed;
  // what its observation holds with these parameters (controllers/observables.h), so that
  // a law that cannot work on it is refused before any episode runs; nullopt: unstated
  std::function<std::optional<Observables>(const Json& params)> observables;
  // the figures its records are drawn as (scripts/figures.py's kinds: "oriented_blobs",
  // "points", "head_phases", "optical_axis"), written into every record; none: the generic
  // one (the feature errors against the cycle), never another scenario's
  std::vector<std::string> figures;
  // the declared metrics that say most of how one of its episodes went, besides whether it
  // converged (the free camera's: retreat, excursion, straightness), written into every
  // record: what the report's headline table and the figures' titles show of it (none
  // declared: its own task metrics)
  std::vector<std::string> headline_metrics;
  std::function<std::unique_ptr<Scenario>(const EpisodeConfig& config)> make;
};

template <typename T, typename = void>
struct HasObservablesOf : std::false_type {};
template <typename T>
struct HasObservablesOf<T, std::void_t<decltype(T::ObservablesOf(std::declval<const typename T::Params&>()))>>
    : std::true_type {};

template <typename T, typename = void>
struct HasFiguresOf : std::false_type {};
template <typename T>
struct HasFiguresOf<T, std::void_t<decltype(T::Figures())>> : std::true_type {};
template <typename T, typename = void>
struct HasHeadlineMetricsOf : std::false_type {};
template <typename T>
struct HasHeadlineMetricsOf<T, std::void_t<decltype(T::HeadlineMetrics())>> : std::true_type {};

/// The entry of scenario class T (see the top of this file). T also defines
///   static void LoopDefaults(LoopConfig*);
///   static std::string GroupLabel(const Params&);
///   static std::set<std::string> Labelled();   // the parameters GroupLabel covers
///   static std::vector<SpecAxis> SpecAxes();
///   static bool DrawsFromSeed(const Params&);   // does the episode's seed draw anything
///   static Observables ObservablesOf(const Params&);   // optional: what it observes
///   static std::vector<std::string> Figures();          // optional: its records' figures
///   static std::vector<std::string> HeadlineMetrics();  // optional: declared metrics, in order
///   static constexpr const char* kDefaultController; static constexpr bool kIdealPerception;
template <typename T>
ScenarioEntry ScenarioEntryFor(std::string name, std::string description, std::vector<MetricSpec> metrics = {}) {
  using Params = typename T::Params;
  ScenarioEntry e;
  e.name = std::move(name);
  e.description = std::move(description);
  e.command = T::kCommand;
  e.default_controller = T::kDefaultController;
  e.ideal_perception = T::kIdealPerception;
  e.defaults = ToJson(Params{});
  e.parameters = DocumentParameters<Params>();
  e.resolve = [](const Json& params, const std::string& path) {
    return ToJson(ConfigFromJson<Params>(params, path));
  };
  e.loop_defaults = [](LoopConfig* loop) { T::LoopDefaults(loop); };
  e.group_label = [](const Json& params) { return T::GroupLabel(ConfigFromJson<Params>(params)); };
  e.labelled = T::Labelled();
  e.axes = T::SpecAxes();
  e.metrics = std::move(metrics);
  e.flags = FlagsOf<T>();
  e.draws_from_seed = [](const Json& params) { return T::DrawsFromSeed(ConfigFromJson<Params>(params)); };
  e.observables = [](const Json& params) -> std::optional<Observables> {
    if constexpr (HasObservablesOf<T>::value) {
      return T::ObservablesOf(ConfigFromJson<Params>(params));
    } else {
      (void)params;
      return std::nullopt;
    }
  };
  if constexpr (HasFiguresOf<T>::value) e.figures = T::Figures();
  if constexpr (HasHeadlineMetricsOf<T>::value) {
    e.headline_metrics = T::HeadlineMetrics();
  } else {
    for (const MetricSpec& m : e.metrics) e.headline_metrics.push_back(kTaskMetricPrefix + m.name);
  }
  e.make = [](const EpisodeConfig& config) -> std::unique_ptr<Scenario> {
    return std::make_unique<T>(config, ConfigFromJson<Params>(config.scenario_params));
  };
  return e;
}

/// --sampled-start and --start-seed, for a scenario whose start (scenario_params.start)
/// has `sampled` and `seed`.
std::vector<FlagAlias> SampledStartFlags();
/// A flag of `count` numbers written at a path as an array ("--start-axis X Y Z").
FlagAlias VectorFlag(std::string name, std::string path, int count, std::string help);

using ScenarioRegistry = Registry<ScenarioEntry>;

/// What `run` and a sweep spec run without a scenario named: Cervera et al.'s task.
inline constexpr const char* kDefaultScenario = "pliers";

/// Every scenario: each registers itself from its file, as tests and plug-ins may.
ScenarioRegistry& Scenarios();

}  // namespace servobench
