#include "bench/describe_command.h"

#include <cstdio>
#include <vector>

#include "controllers/registry.h"
#include "harness/errors.h"
#include "harness/arm.h"
#include "harness/episode_config.h"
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
  std::printf("  its own metrics (metrics.task; name, unit, better, compare, meaning):\n");
  PrintMetrics(kTaskMetricPrefix, s.metrics);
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

}  // namespace

std::string RegistryOverview() {
  std::string out = "scenarios:\n";
  for (const ScenarioEntry& s : Scenarios().entries()) {
    out += "  " + s.name + " (" + CommandName(s.command) + "): " + s.description + "\n";
  }
  ListLaws(Controllers(), "twist laws", &out);
  ListLaws(TcpServoLaws(), "TCP-increment laws", &out);
  out += "servobench describe NAME lists a scenario's or a law's parameters and metrics";
  return out;
}

void RunDescribeCommand(const std::string& name) {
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
  if (!found) {
    throw UsageError("describe: no scenario or law '" + name + "' (known: " + Scenarios().Names() + "; " +
                     Controllers().Names() + "; " + TcpServoLaws().Names() + "; episode, metrics, arm, render, hand_tip)");
  }
}

}  // namespace servobench
