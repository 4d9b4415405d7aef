#include "bench/describe_command.h"

#include <cstdio>
#include <vector>

#include "controllers/registry.h"
#include "harness/errors.h"
#include "harness/arm.h"
#include "harness/episode_config.h"
#include "harness/image_perturbation.h"
#include "harness/metrics.h"
#include "harness/renderer.h"
#include "perception/hand_tip.h"
#include "harness/scenario.h"

namespace servobench {
namespace {

const char* CommandName(CommandKind kind) {
  return kind == CommandKind::kTwist ? "twist laws" : "TCP-increment laws";
}

void PrintParameters(const std::string& prefix, const std::vector<ParameterDoc>& parameters) {
  std::printf("  parameters (%sPATH; type, default, range, meaning):\n", prefix.c_str());
  for (const ParameterDoc& p : parameters) {
    std::printf("    %-36s %-10s %-14s %-16s %s\n", p.path.c_str(), p.type.c_str(), p.default_value.dump().c_str(),
                p.range.empty() ? "-" : p.range.c_str(), p.doc.c_str());
  }
}

void PrintMetrics(const std::string& prefix, const std::vector<MetricSpec>& metrics) {
  for (const MetricSpec& m : metrics) {
    const std::string gate = m.gated ? "gated: max(" + FormatNumber(m.abs_tolerance) + ", " +
                                           FormatNumber(m.rel_tolerance) + " x base)"
                                     : "reported";
    std::printf("    %-36s %-7s %-7s %-28s %s\n", (prefix + m.name).c_str(), m.unit.c_str(), BetterName(m.better),
                gate.c_str(), m.description.c_str());
  }
}

void DescribeScenario(const ScenarioEntry& s) {
  std::printf("scenario %s: %s\n", s.name.c_str(), s.description.c_str());
  std::printf("  takes %s (default: %s)%s\n", CommandName(s.command),
              s.default_controller.empty() ? "none, name one" : s.default_controller.c_str(),
              s.ideal_perception ? "; has ideal perception" : "");
  PrintParameters("scenario_params.", s.parameters);
  if (!s.axes.empty()) {
    std::string keys;
    for (const SpecAxis& a : s.axes) keys += (keys.empty() ? "" : ", ") + a.key;
    std::printf("  sweep-spec keys of its own: %s\n", keys.c_str());
  }
  if (s.metrics.empty()) {
    std::printf("  no metrics of its own (those of every episode: describe metrics)\n");
  } else {
    std::printf("  its own metrics (metrics.task; name, unit, better, compare, meaning):\n");
    PrintMetrics(kTaskMetricPrefix, s.metrics);
  }
}

nlohmann::json ParametersJson(const std::vector<ParameterDoc>& parameters) {
  nlohmann::json out = nlohmann::json::array();
  for (const ParameterDoc& p : parameters) {
    out.push_back({{"path", p.path}, {"type", p.type}, {"default", p.default_value}, {"range", p.range}, {"doc", p.doc}});
  }
  return out;
}

nlohmann::json MetricJson(const MetricSpec& m, const std::string& prefix) {
  return {{"name", prefix + m.name}, {"unit", m.unit},        {"better", BetterName(m.better)}, {"gated", m.gated},
          {"abs", m.abs_tolerance},  {"rel", m.rel_tolerance}, {"description", m.description}};
}

template <typename Registry>
void AppendLaws(const Registry& registry, const char* kind, nlohmann::json* out) {
  for (const auto& law : registry.entries()) {
    nlohmann::json entry = {{"name", law.name}, {"kind", kind}, {"description", law.description},
                            {"parameters", ParametersJson(law.parameters)}};
    if (law.needs) {   // what it observes besides features, at its defaults
      const ObservationNeeds needs = law.needs(law.defaults);
      entry["needs"] = {{"images", needs.images}, {"depth", DepthNeedName(needs.depth)}, {"regions", needs.regions}};
    }
    out->push_back(std::move(entry));
  }
}

template <typename Registry>
bool DescribeLaw(const Registry& registry, const std::string& name, const char* kind) {
  if (!registry.Has(name)) return false;
  const auto& law = registry.Find(name);
  std::printf("%s %s: %s\n", kind, law.name.c_str(), law.description.c_str());
  PrintParameters("controller.", law.parameters);
  return true;
}

template <typename Registry>
void ListLaws(const Registry& registry, const char* kind, std::string* out) {
  *out += std::string(kind) + ":\n";
  for (const auto& law : registry.entries()) out->append("  " + law.name + ": " + law.description + "\n");
}

constexpr const char* kImagePerturbationPrefix = "episode.perturbation.image.";

std::vector<ParameterDoc> Prefixed(std::vector<ParameterDoc> parameters, const std::string& prefix) {
  for (ParameterDoc& p : parameters) p.path = prefix + p.path;
  return parameters;
}

}  // namespace

nlohmann::json Declarations() {
  nlohmann::json scenarios = nlohmann::json::array();
  for (const ScenarioEntry& s : Scenarios().entries()) {
    nlohmann::json keys = nlohmann::json::array(), metrics = nlohmann::json::array();
    for (const SpecAxis& a : s.axes) keys.push_back(a.key);
    for (const MetricSpec& m : s.metrics) metrics.push_back(MetricJson(m, kTaskMetricPrefix));
    scenarios.push_back({{"name", s.name},
                         {"description", s.description},
                         {"command", s.command == CommandKind::kTwist ? "twist" : "tcp_increment"},
                         {"default_controller", s.default_controller},
                         {"ideal_perception", s.ideal_perception},
                         {"parameters", ParametersJson(s.parameters)},
                         {"spec_keys", keys},
                         {"metrics", metrics},
                         {"figures", s.figures},
                         {"headline_metrics", s.headline_metrics}});
  }
  nlohmann::json laws = nlohmann::json::array();
  AppendLaws(Controllers(), "twist", &laws);
  AppendLaws(TcpServoLaws(), "tcp_increment", &laws);
  nlohmann::json metrics = nlohmann::json::array();
  for (const MetricSpec& m : DeclaredMetrics()) metrics.push_back(MetricJson(m, ""));
  nlohmann::json image_perturbations = nlohmann::json::array();
  for (const ImagePerturbationEntry& e : ImagePerturbations().entries()) {
    image_perturbations.push_back({{"name", e.name},
                                   {"description", e.description},
                                   {"stage", ImageStageName(e.stage)},
                                   {"parameters", ParametersJson(Prefixed(e.parameters, kImagePerturbationPrefix))}});
  }
  return {{"scenarios", scenarios},
          {"laws", laws},
          {"image_perturbations", image_perturbations},
          {"metrics", metrics},
          {"episode", ParametersJson(DocumentParameters<EpisodeConfig>())}};
}

std::string RegistryOverview() {
  std::string out = "scenarios:\n";
  for (const ScenarioEntry& s : Scenarios().entries()) {
    out += "  " + s.name + " (" + CommandName(s.command) + "): " + s.description + "\n";
  }
  ListLaws(Controllers(), "twist laws", &out);
  ListLaws(TcpServoLaws(), "TCP-increment laws", &out);
  out += "image perturbations (episode.perturbation.image, in the order they act):\n";
  for (const ImagePerturbationEntry* e : ImagePerturbations().Chain()) out += "  " + e->name + " (" + ImageStageName(e->stage) + "): " + e->description + "\n";
  out += "servobench describe NAME lists a scenario's, a law's or a perturbation's parameters and metrics";
  return out;
}

void RunDescribeCommand(const std::string& name, bool as_json) {
  if (as_json) {
    const nlohmann::json all = Declarations();
    if (name.empty()) {
      std::printf("%s\n", all.dump(1).c_str());
      return;
    }
    nlohmann::json named = nlohmann::json::array();
    for (const char* kind : {"scenarios", "laws", "image_perturbations"}) {
      for (const nlohmann::json& entry : all[kind]) {
        if (entry["name"] == name) named.push_back(entry);
      }
    }
    if (name == "metrics") named = all["metrics"];
    if (name == "episode") named = all["episode"];
    if (named.empty()) {
      throw UsageError("describe: no scenario or law '" + name + "' (known: " + Scenarios().Names() + "; " +
                       Controllers().Names() + "; " + TcpServoLaws().Names() + "; " + ImagePerturbations().Names() +
                       "; episode, metrics)");
    }
    std::printf("%s\n", named.dump(1).c_str());
    return;
  }
  if (name.empty()) {
    std::printf("%s\n", RegistryOverview().c_str());
    std::printf("metrics of every episode (name, unit, better, compare, meaning):\n");
    PrintMetrics("", LoopMetrics().entries());
    return;
  }
  if (name == "episode") {
    std::printf("episode: what every episode has (controller.* and scenario_params.*: describe NAME)\n");
    PrintParameters("", DocumentParameters<EpisodeConfig>());
    return;
  }
  // the described configurations that are not a scenario's or a law's
  if (name == "arm" || name == "render" || name == "hand_tip") {
    std::printf("%s: %s\n", name.c_str(),
                name == "arm"      ? "the arm's resolved-rate control (ArmConfig, harness/arm.h)"
                : name == "render" ? "the renderer of `servobench render` (RenderOptions, harness/renderer.h)"
                                   : "the head tasks' finger-tip markers (HandTipOptions, perception/hand_tip.h)");
    PrintParameters("", name == "arm"      ? DocumentParameters<ArmConfig>()
                        : name == "render" ? DocumentParameters<RenderOptions>()
                                           : DocumentParameters<HandTipOptions>());
    return;
  }
  if (name == "metrics") {
    std::printf("every declared metric (name, unit, better, compare, meaning):\n");
    PrintMetrics("", DeclaredMetrics());
    return;
  }
  bool found = false;
  if (Scenarios().Has(name)) {
    DescribeScenario(Scenarios().Find(name));
    found = true;
  }
  found |= DescribeLaw(Controllers(), name, "twist law");
  found |= DescribeLaw(TcpServoLaws(), name, "TCP-increment law");
  if (ImagePerturbations().Has(name)) {
    const ImagePerturbationEntry& e = ImagePerturbations().Find(name);
    std::printf("image perturbation %s (%s): %s\n", e.name.c_str(), ImageStageName(e.stage), e.description.c_str());
    PrintParameters(kImagePerturbationPrefix, e.parameters);
    found = true;
  }
  if (!found) {
    throw UsageError("describe: no scenario or law '" + name + "' (known: " + Scenarios().Names() + "; " +
                     Controllers().Names() + "; " + TcpServoLaws().Names() + "; " + ImagePerturbations().Names() +
                     "; episode, metrics, arm, render, hand_tip)");
  }
}

}  // namespace servobench
