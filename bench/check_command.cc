#include "bench/check_command.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/plugins.h"
#include "bench/suite.h"
#include "harness/episode.h"
#include "controllers/external.h"
#include "harness/errors.h"
#include "harness/renderer.h"
#include "harness/scenario.h"

namespace servobench {
namespace {

using nlohmann::json;

constexpr double kOffsetM = 0.01, kTurnDeg = 3.0;
constexpr int kHoldCycles = 60, kRestoreCycles = 5;

struct Check {
  std::string name;
  bool pass = false;
  std::string detail;
};

// One check's episode: the law from the scenario's goal moved by offset (m) and turned by
// turn (deg, added to θu), for `cycles` cycles (no early end on convergence)
EpisodeRecord CheckEpisode(const CheckOptions& o, const ScenarioEntry& scenario, const json& controller,
                           const Eigen::Vector3d& offset, const Eigen::Vector3d& turn, int cycles,
                           std::unique_ptr<Renderer>* renderer) {
  const json& goal = scenario.defaults["goal"];
  json params = {{"start", {{"t_m", goal["t_m"]}, {"thetau_deg", goal["thetau_deg"]}}}};
  for (int i = 0; i < 3; ++i) {
    params["start"]["t_m"][i] = goal["t_m"][i].get<double>() + offset[i];
    params["start"]["thetau_deg"][i] = goal["thetau_deg"][i].get<double>() + turn[i];
  }
  // a spec's gains are a list of values: the law takes one (a number as a 6-vector)
  json law = controller;
  const json gains = controller.value("gains", json());
  if (gains.is_array() && !gains.empty() && (gains[0].is_array() || gains.size() == 1)) {
    law["gains"] = gains[0].is_array() ? gains[0] : json::array({gains[0], gains[0], gains[0], gains[0], gains[0],
                                                                 gains[0]});
  }
  const json config = {{"scenario", o.scenario},
                       {"controller", law},
                       {"scenario_params", params},
                       {"episode", {{"timeout_s", cycles / 30.0 + 1e-6}, {"converged_cycles", 1000},
                                    {"perception", o.ideal ? "ideal" : "rendered"}}}};
  EpisodeConfig c;
  try {
    c = EpisodeConfigFromJson(config);
  } catch (const ConfigError& e) {
    throw UsageError(std::string("check: ") + e.what());
  }
  if (!o.ideal && !*renderer) *renderer = std::make_unique<Renderer>(RenderOptions{});
  return RunEpisode(c, renderer->get());
}

}  // namespace

int RunCheckCommand(const CheckOptions& o) {
  if (o.controller.empty()) throw UsageError("check: --controller is required");
  const ScenarioEntry& scenario = Scenarios().Find(o.scenario);
  if (scenario.command != CommandKind::kTwist) {
    throw UsageError("check: scenario " + o.scenario + " takes TCP-increment laws; the checks are a twist law's");
  }
  if (!scenario.defaults.contains("goal") || !scenario.defaults.contains("start") ||
      !scenario.defaults["start"].contains("t_m")) {
    throw UsageError("check: scenario " + o.scenario +
                     " has no start pose of the target in E (free_camera, dots, poster and clutter have)");
  }
  const json controller = ControllerEntry(o.controller);
  // an external law's command runs only where the command line allows it
  if (controller.contains("command") && controller["command"].is_string()) {
    CheckCommandAllowed(controller["command"].get<std::string>(), "check --controller");
  }
  std::unique_ptr<Renderer> renderer;
  auto episode = [&](const Eigen::Vector3d& offset, const Eigen::Vector3d& turn, int cycles) {
    return CheckEpisode(o, scenario, controller, offset, turn, cycles, &renderer);
  };
  std::vector<Check> checks;
  char text[160];
  {
    const EpisodeRecord at_goal = episode(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kHoldCycles);
    if (at_goal.trace.empty()) throw EnvironmentError("check: the episode at the goal ran no cycle");
    const Vector6d twist = at_goal.trace.front().twist_E;
    const double v = twist.head<3>().norm(), w = twist.tail<3>().norm();
    std::snprintf(text, sizeof(text), "|v| %.3g m/s, |w| %.3g rad/s", v, w);
    checks.push_back({"zero twist at the goal", v < 1e-6 && w < 1e-6, text});
    const json m = MetricsToJson(at_goal.metrics);
    const double mm = m.value("final_position_error_mm", NAN), deg = m.value("final_rotation_error_deg", NAN);
    std::snprintf(text, sizeof(text), "%.3g mm, %.3g deg after %d cycles (%s)", mm, deg, kHoldCycles,
                  m.value("reason", "?").c_str());
    checks.push_back({"holds at the goal", mm < 0.5 && deg < 0.05, text});
  }
  const char* axes = "xyz";
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3d offset = Eigen::Vector3d::Zero(), turn = Eigen::Vector3d::Zero();
    const bool rotation = i >= 3;
    (rotation ? turn : offset)[i % 3] = rotation ? kTurnDeg : kOffsetM;
    const EpisodeRecord r = episode(offset, turn, kRestoreCycles);
    const json m = MetricsToJson(r.metrics);
    const double before = rotation ? kTurnDeg : 1000 * kOffsetM;
    const double after = m.value(rotation ? "final_rotation_error_deg" : "final_position_error_mm", NAN);
    std::snprintf(text, sizeof(text), "%.3g %s -> %.3g after %d cycles (%s)", before, rotation ? "deg" : "mm", after,
                  kRestoreCycles, m.value("reason", "?").c_str());
    checks.push_back({std::string(rotation ? "restores a turn about " : "restores an offset along ") + axes[i % 3],
                      std::isfinite(after) && after < before, text});
  }
  std::printf("check %s on %s (%s perception):\n", controller.dump().c_str(), o.scenario.c_str(),
              o.ideal ? "ideal" : "rendered");
  int passed = 0;
  for (const Check& c : checks) {
    std::printf("  %-30s %s  %s\n", c.name.c_str(), c.pass ? "pass" : "FAIL", c.detail.c_str());
    passed += c.pass;
  }
  std::printf("check: %d of %zu pass\n", passed, checks.size());
  return passed == static_cast<int>(checks.size()) ? 0 : 1;
}

}  // namespace servobench
