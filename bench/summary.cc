#include "bench/summary.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <thread>

#include "harness/head_tasks.h"

namespace servobench {
namespace {

using nlohmann::json;

// median and quartiles by linear interpolation; null without data
json Quartiles(std::vector<double> v) {
  if (v.empty()) return {{"median", nullptr}, {"q1", nullptr}, {"q3", nullptr}, {"n", 0}};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const double x = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(x));
    const size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (v[j] - v[i]) * (x - i);
  };
  return {{"median", at(0.5)}, {"q1", at(0.25)}, {"q3", at(0.75)}, {"n", v.size()}};
}

std::string FormatGains(const Vector6d& g) {
  std::ostringstream s;
  if ((g.array() == g[0]).all()) {
    s << g[0];
  } else {
    for (int i = 0; i < 6; ++i) s << (i ? "," : "") << g[i];
  }
  return s.str();
}

constexpr const char* kStatistics[] = {
    "iterations", "sim_time_s", "final_feature_error_px", "final_feature_error_deg",
    "final_position_error_mm", "final_rotation_error_deg", "path_length_m",
    "image_straightness", "image_max_deviation"};

}  // namespace

std::string GroupKey(const EpisodeConfig& c) {
  if (IsHeadScenario(c.scenario)) {
    const HeadTaskConfig& h = c.head_task;
    std::ostringstream key;
    key << h.servo.name << "[s=" << h.servo.servo_factor << ",eta=" << h.servo.eta_px << "]"
        << " peg=" << h.peg << " head=" << h.head.pan_rad << "," << h.head.tilt_rad << ","
        << h.head.verge_left_rad << "," << h.head.zoom;
    return key.str();
  }
  // parameters other than the defaults make a controller variant of its own
  std::string name = c.controller.name;
  const ControllerConfig defaults;
  if (c.controller.interaction != defaults.interaction) {
    name += std::string("[interaction=") + InteractionAtName(c.controller.interaction) + "]";
  }
  if (c.controller.name == "blob2d" && c.controller.angle_unit != defaults.angle_unit) {
    name += "[angle_unit=" + c.controller.angle_unit + "]";
  }
  return name + " gains=" + FormatGains(c.controller.gains) + " calibration=" + c.calibration;
}

json Summarize(const SweepSpec& spec, const std::vector<json>& records) {
  std::map<std::string, const json*> by_id;
  for (const json& r : records) {
    if (r.contains("id") && r["id"].is_string()) by_id[r["id"].get<std::string>()] = &r;
  }
  struct Group {
    const EpisodeConfig* config = nullptr;
    int episodes = 0, recorded = 0, converged = 0;
    std::map<std::string, int> reasons;
    std::map<std::string, std::vector<double>> values;
    std::map<std::string, std::vector<double>> task;   // the scenario's own metrics
  };
  std::vector<std::string> order;
  std::map<std::string, Group> groups;
  json metadata;
  int recorded = 0;
  for (const SweepEpisode& e : spec.episodes) {
    const std::string key = GroupKey(e.config);
    if (!groups.count(key)) order.push_back(key);
    Group& g = groups[key];
    g.config = &e.config;
    ++g.episodes;
    const auto it = by_id.find(e.id);
    if (it == by_id.end()) continue;
    const json& r = *it->second;
    ++g.recorded;
    ++recorded;
    if (metadata.is_null() && r.contains("metadata")) metadata = r["metadata"];
    const json& m = r["metrics"];
    const std::string reason = m.value("reason", "unknown");
    ++g.reasons[reason];
    if (m.value("converged", false)) {
      ++g.converged;
      for (const char* k : kStatistics) {
        if (m.contains(k) && m[k].is_number()) g.values[k].push_back(m[k].get<double>());
      }
      if (m.contains("task")) {
        for (const auto& [k, v] : m["task"].items()) {
          if (v.is_number()) g.task[k].push_back(v.get<double>());
        }
      }
    }
  }
  json out_groups = json::array();
  for (const std::string& key : order) {
    const Group& g = groups[key];
    json j = {{"key", key},
              {"controller", key.substr(0, key.find(' '))},
              {"gains", std::vector<double>(g.config->controller.gains.data(), g.config->controller.gains.data() + 6)},
              {"gain", g.config->controller.gains[0]},
              {"calibration", g.config->calibration},
              {"episodes", g.episodes},
              {"recorded", g.recorded},
              {"converged", g.converged},
              {"success_rate", g.recorded ? double(g.converged) / g.recorded : 0.0},
              {"reasons", g.reasons}};
    for (const char* k : kStatistics) {
      const auto v = g.values.find(k);
      j[k] = Quartiles(v == g.values.end() ? std::vector<double>{} : v->second);
    }
    if (IsHeadScenario(g.config->scenario)) {
      j["controller"] = g.config->head_task.servo.name;
      j["servo_factor"] = g.config->head_task.servo.servo_factor;
      j["peg"] = g.config->head_task.peg;
      j["zoom"] = g.config->head_task.head.zoom;
      j.erase("gains");
      j.erase("gain");
      j.erase("calibration");
      json task = json::object();
      for (const auto& [k, v] : g.task) task[k] = Quartiles(v);
      j["task"] = task;
    }
    out_groups.push_back(j);
  }
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  json meta = {{"spec_name", spec.name},
               {"spec", spec.source},
               {"episodes", spec.episodes.size()},
               {"recorded", recorded},
               {"missing", static_cast<int>(spec.episodes.size()) - recorded},
               {"summarised_on", {{"hostname", host}, {"cores", std::thread::hardware_concurrency()}}}};
  if (!metadata.is_null()) {
    for (const char* k : {"git_commit", "servobench_version", "mujoco_version", "gl", "machine"}) {
      if (metadata.contains(k)) meta[k] = metadata[k];
    }
  }
  return {{"schema", "servobench.summary/1"}, {"metadata", meta}, {"groups", out_groups}};
}

}  // namespace servobench
