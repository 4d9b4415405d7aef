#include "harness/episode.h"

#include <cmath>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>

#include "controllers/external.h"
#include "harness/errors.h"
#include "harness/renderer.h"
#include "harness/scenario.h"
#include "harness/servo_loop.h"

namespace servobench {
namespace {

std::string ControllerKind(CommandKind kind) {
  return kind == CommandKind::kTwist ? "twist law" : "TCP-increment law";
}

// the law's entry for a scenario's kind of command: its defaults and its resolver
struct LawInfo {
  Json defaults;
  std::function<Json(const Json&, const std::string&)> resolve;
  std::function<std::optional<std::string>(const Json&, const Observables&)> refuses;
  std::function<ObservationNeeds(const Json&)> needs;
  std::vector<GroupKeyField> key_fields;
};

LawInfo FindLaw(CommandKind kind, const std::string& name, const std::string& path) {
  try {
    if (kind == CommandKind::kTwist) {
      const auto& e = Controllers().Find(name);
      return {e.defaults, e.resolve, e.refuses, e.needs, e.key_fields};
    }
    const auto& e = TcpServoLaws().Find(name);
    return {e.defaults, e.resolve, e.refuses, e.needs, e.key_fields};
  } catch (const ConfigError& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

}  // namespace

EpisodeConfig EpisodeConfigFromJson(const Json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path + ": expected an object, got " + j.type_name());
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const std::set<std::string> kKeys = {"scenario", "controller", "seed", "episode", "scenario_params"};
    if (!kKeys.count(it.key())) {
      throw ConfigError(path + "." + it.key() + ": unknown key (known here: controller, episode, scenario, "
                                                "scenario_params, seed)");
    }
  }
  EpisodeConfig c;
  if (j.contains("scenario")) FromJson(j["scenario"], path + ".scenario", &c.scenario);
  const ScenarioEntry* scenario = nullptr;
  try {
    scenario = &Scenarios().Find(c.scenario);
  } catch (const ConfigError& e) {
    throw ConfigError(path + ".scenario: " + e.what());
  }
  if (j.contains("seed")) FromJson(j["seed"], path + ".seed", &c.seed);

  // the loop's settings: the scenario's defaults, then what is given
  scenario->loop_defaults(&c.episode);
  FromJson(j.contains("episode") ? j["episode"] : Json::object(), path + ".episode", &c.episode);
  if (c.episode.perception == "ideal" && !scenario->ideal_perception) {
    throw ConfigError(path + ".episode.perception: scenario " + c.scenario + " has no ideal perception");
  }

  // the law: its name, then its parameters against its description
  const std::string cpath = path + ".controller";
  Json params = j.contains("controller") ? j["controller"] : Json::object();
  if (!params.is_object()) throw ConfigError(cpath + ": expected an object {name, parameters…}");
  c.controller.name = scenario->default_controller;
  if (params.contains("name")) FromJson(params["name"], cpath + ".name", &c.controller.name);
  params.erase("name");
  if (c.controller.name.empty()) {
    throw ConfigError(cpath + ".name: scenario " + c.scenario + " needs a " + ControllerKind(scenario->command) +
                      " (known: " + (scenario->command == CommandKind::kTwist ? Controllers().Names()
                                                                              : TcpServoLaws().Names()) + ")");
  }
  const LawInfo law = FindLaw(scenario->command, c.controller.name, cpath + ".name");
  c.controller.params = law.resolve(params, cpath);

  c.scenario_params = scenario->resolve(j.contains("scenario_params") ? j["scenario_params"] : Json::object(),
                                        path + ".scenario_params");
  // a law that cannot work on what the scenario observes, refused now rather than on
  // every episode's first cycle
  const std::optional<Observables> observed = scenario->observables(c.scenario_params);
  if (observed && law.refuses) {
    if (const std::optional<std::string> why = law.refuses(c.controller.params, *observed)) {
      throw ConfigError(cpath + ".name: " + c.controller.name + " cannot work on scenario " + c.scenario +
                        " with these parameters: " + *why);
    }
  }
  if (c.episode.perception == "ideal" && c.episode.perturbation.image.Any()) {
    throw ConfigError(path + ".episode.perturbation.image: ideal perception renders no image to perturb");
  }
  // images and depth maps are rendered: ideal perception has none to give
  const ObservationNeeds needs = law.needs ? law.needs(c.controller.params) : ObservationNeeds{};
  if (c.episode.perception == "ideal" && (needs.images || needs.depth == DepthNeed::kDense || needs.regions)) {
    throw ConfigError(path + ".episode.perception: " + c.controller.name + " sees " +
                      (needs.images ? "images" : needs.regions ? "the blobs' rendered regions" : "depth maps") +
                      ", and ideal perception renders none");
  }
  return c;
}

Json EpisodeConfigToJson(const EpisodeConfig& c) {
  Json controller = {{"name", c.controller.name}};
  controller.update(c.controller.params);
  Json j = ToJson(c);   // scenario, seed, episode
  j["controller"] = controller;
  j["scenario_params"] = c.scenario_params;
  return j;
}

Json EpisodeIdentity(const EpisodeConfig& c) {
  const ScenarioEntry& scenario = Scenarios().Find(c.scenario);
  const LawInfo law = FindLaw(scenario.command, c.controller.name, "$.controller");
  LoopConfig loop_defaults;
  scenario.loop_defaults(&loop_defaults);
  Json identity = {{"scenario", c.scenario}, {"seed", c.seed}};
  Json controller = NonDefaultMembers(c.controller.params, law.defaults);
  controller["name"] = c.controller.name;
  identity["controller"] = std::move(controller);
  if (Json episode = NonDefaultMembers(ToJson(c.episode), ToJson(loop_defaults)); !episode.empty()) {
    identity["episode"] = std::move(episode);
  }
  if (Json params = NonDefaultMembers(c.scenario_params, scenario.defaults); !params.empty()) {
    identity["scenario_params"] = std::move(params);
  }
  return identity;
}

EpisodeConfig DefaultEpisodeConfig(const std::string& scenario, const std::string& controller) {
  Json j = {{"scenario", scenario}};
  if (!controller.empty()) j["controller"] = {{"name", controller}};
  return EpisodeConfigFromJson(j);
}

std::string GroupKey(const EpisodeConfig& c) {
  const ScenarioEntry& scenario = Scenarios().Find(c.scenario);
  std::string key = LawKey(c);
  std::set<std::string> skip = scenario.labelled;
  skip.insert("start");
  const std::string others = DifferingFields(c.scenario_params, scenario.defaults, skip);
  key += " " + scenario.group_label(c.scenario_params) + (others.empty() ? "" : " " + others);
  // the perturbations where there are any: a group is one way of corrupting the loop
  const std::string perturbed = DifferingFields(ToJson(c.episode.perturbation), ToJson(PerturbationConfig{}));
  return perturbed.empty() ? key : key + " perturbation[" + perturbed + "]";
}

std::string LawKey(const EpisodeConfig& c) {
  const ScenarioEntry& scenario = Scenarios().Find(c.scenario);
  const LawInfo law = FindLaw(scenario.command, c.controller.name, "$.controller");
  std::string key = c.controller.name;
  // a law that carries a label (an external one) goes by it rather than by its command
  std::set<std::string> skip;
  const std::string label = c.controller.params.value("label", std::string());
  if (!label.empty()) {
    key += "(" + label + ")";
    skip.insert({"label", "command"});
  }
  // the fields the law's key always names (its declaration: blob2d's gains, a TCP law's s
  // and η), then the other parameters where they differ from the law's defaults
  std::string leading, trailing;
  for (const GroupKeyField& f : law.key_fields) {
    skip.insert(f.path);
    if (!c.controller.params.contains(f.path)) continue;
    const std::string shown = f.label + "=" + GroupKeyValue(c.controller.params[f.path]);
    if (f.after_brackets) {
      trailing += " " + shown;
    } else {
      leading += (leading.empty() ? "" : ",") + shown;
    }
  }
  const std::string differing = DifferingFields(c.controller.params, law.defaults, skip);
  const std::string bracketed = leading + (!leading.empty() && !differing.empty() ? "," : "") + differing;
  if (!bracketed.empty()) key += "[" + bracketed + "]";
  return key + trailing;
}

std::vector<std::string> ScenarioNames() {
  std::vector<std::string> names;
  for (const ScenarioEntry& e : Scenarios().entries()) names.push_back(e.name);
  return names;
}

Episode::Episode(const EpisodeConfig& config, Renderer* renderer, const FrameSink& sink)
    : config_(config), sink_(sink) {
  const LoopConfig& L = config_.episode;
  ValidateConfig(L);
  const bool rendered = L.perception == "rendered";
  if (rendered && !renderer) throw ConfigError("rendered perception needs a renderer");
  if (rendered && (renderer->options().width != L.width || renderer->options().height != L.height ||
                   renderer->options().multisamples != L.multisamples)) {
    throw ConfigError("renderer is " + std::to_string(renderer->options().width) + "x" +
                      std::to_string(renderer->options().height) + " with " +
                      std::to_string(renderer->options().multisamples) + " samples but the episode asks for " +
                      std::to_string(L.width) + "x" + std::to_string(L.height) + " with " +
                      std::to_string(L.multisamples));
  }
  scenario_ = Scenarios().Find(config_.scenario).make(config_);
  TakeContainmentUsed();   // what an earlier episode of this process started is not this one's
  loop_ = std::make_unique<ServoLoop>(config_, rendered ? renderer : nullptr, sink_);
}

// the phase (and its continuation, which may hold the scenario's state) before the
// scenario and the loop they refer to
Episode::~Episode() {
  phase_.reset();
  then_ = nullptr;
}

// the one place an episode ends: a phase's end, a scenario's, or what escapes as an
// exception, which is not an episode's end but a fault, recorded as such so that the
// sweep goes on
MaybeEnd Episode::Guarded(const std::function<MaybeEnd()>& step) {
  try {
    return step();
  } catch (const EnvironmentError&) {
    throw;   // the machine, not the episode: a missing model, a dead renderer
  } catch (const ControllerProcessError& e) {
    // an external law that is late, malformed or gone: this episode's, the sweep goes on
    return EpisodeEnd{"controller_error", e.what()};
  } catch (const std::exception& e) {
    // anything else that goes wrong inside an episode ends it, with what it said
    return EpisodeEnd{"error", e.what()};
  }
}

void Episode::Reset() {
  if (reset_) throw std::logic_error("an Episode is reset once: make a new one");
  reset_ = true;
  Next first;
  if (MaybeEnd failed = Guarded([&] {
        first = scenario_->Initialize(*loop_);
        return MaybeEnd();
      })) {
    End(*failed);
    return;
  }
  Enter(std::move(first));
}

void Episode::Enter(Next next) {
  if (!next.phase) {
    End(next.end ? *next.end : EpisodeEnd{"converged", ""});
    return;
  }
  phase_ = std::move(next.phase);
  then_ = std::move(next.then);
  judge_ = std::move(next.judge);
  ++phases_begun_;
  loop_->BeginPhase(*phase_);
  if (MaybeEnd stopped = Guarded([&] { return loop_->ObserveCycle(); })) End(*stopped);
}

MaybeEnd Episode::JudgePhase() {
  if (!judge_) return std::nullopt;
  const std::function<void()> judge = std::move(judge_);
  judge_ = nullptr;
  return Guarded([&] {
    judge();
    return MaybeEnd();
  });
}

void Episode::End(EpisodeEnd end) {
  if (done()) return;
  // the episode's end stays the one that ended it; a judge that fails then says so
  if (const MaybeEnd failed = JudgePhase()) {
    loop_->record().details["phase_judge_failed"] = {{"reason", failed->reason}, {"detail", failed->detail}};
  }
  end_ = std::move(end);
}

void Episode::Step() {
  if (!reset_ || done()) throw std::logic_error("Step on an episode that is not running");
  bool reached = false;
  if (MaybeEnd stopped = Guarded([&]() -> MaybeEnd {
        const Outcome<bool> acted = loop_->ActCycle();
        if (!acted.ok()) return acted.end();
        reached = acted.value();
        return std::nullopt;
      })) {
    End(*stopped);
    return;
  }
  if (!reached) {
    if (MaybeEnd stopped = Guarded([&] { return loop_->ObserveCycle(); })) End(*stopped);
    return;
  }
  if (MaybeEnd failed = JudgePhase()) {   // a judge that fails ends the episode, as any fault does
    End(*failed);
    return;
  }
  // the phase is over before the next begins (an external TCP law's process with it): what
  // a continuation needs of it, its judge kept
  const int cycles = loop_->phase_cycles();
  loop_->EndPhase();
  phase_.reset();
  Next next;
  if (MaybeEnd failed = Guarded([&] {
        next = then_ ? then_(cycles) : Done();
        return MaybeEnd();
      })) {
    End(*failed);
    return;
  }
  Enter(std::move(next));
}

void Episode::Abort(EpisodeEnd end) {
  if (done()) return;
  reset_ = true;
  End(std::move(end));
}

bool Episode::law_due() const { return !done() && loop_->phase() && loop_->law_due(); }

const ServoPhase* Episode::phase() const { return done() ? nullptr : phase_.get(); }

EpisodeRecord Episode::Finish() {
  if (!done()) throw std::logic_error("Finish before the episode has ended");
  if (finished_) throw std::logic_error("an Episode is finished once");
  finished_ = true;
  // the phases are over (as their laws: an external TCP law's process ends with its phase)
  phase_.reset();
  then_ = nullptr;
  judge_ = nullptr;
  // the judge is called whatever the end was; the run's end comes first
  const MaybeEnd judge_end = Guarded([&] {
    scenario_->Judge(*loop_);
    return MaybeEnd();
  });
  EpisodeEnd end = end_->reason != "converged" ? *end_ : judge_end ? *judge_end : *end_;
  if (end.detail.empty()) end.detail = loop_->record().metrics.reason_detail;
  EpisodeRecord record = loop_->Finish(end.reason, end.detail);
  if (const std::optional<LawContainment> c = TakeContainmentUsed()) {
    record.metadata["law_process"] = {{"containment", ContainmentName(*c)}};
  }
  return record;
}

EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer* renderer, const FrameSink& sink) {
  Episode episode(config, renderer, sink);
  episode.Reset();
  while (!episode.done()) episode.Step();
  return episode.Finish();
}

}  // namespace servobench
