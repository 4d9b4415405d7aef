#include "bench/summary.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <thread>

#include "bench/statistics.h"
#include "bench/sweep.h"


namespace servobench {
namespace {

using nlohmann::json;

}  // namespace

json Quartiles(std::vector<double> v) {
  if (v.empty()) return {{"median", nullptr}, {"q1", nullptr}, {"q3", nullptr}, {"n", 0}};
  return {{"median", Quantile(v, 0.5)}, {"q1", Quantile(v, 0.25)}, {"q3", Quantile(v, 0.75)}, {"n", v.size()}};
}

json Distribution(const std::vector<double>& v, const std::string& seed_text) {
  json j = Quartiles(v);
  if (v.empty()) return j;
  j["iqm"] = InterquartileMean(v);
  // seeded by what is summarised, so that any worker count or order gives the same interval
  const auto [lo, hi] = BootstrapMedianInterval(v, std::stoull(StableHash(seed_text), nullptr, 16));
  j["median_ci95"] = {lo, hi};
  return j;
}

namespace {

constexpr const char* kStatistics[] = {
    "iterations", "sim_time_s", "final_feature_error_px", "final_feature_error_deg",
    "final_position_error_mm", "final_rotation_error_deg", "path_length_m",
    "image_straightness", "image_max_deviation"};

struct Group {
  const EpisodeConfig* config = nullptr;
  int episodes = 0, recorded = 0, converged = 0;
  std::map<std::string, int> reasons;
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, std::vector<double>> task;   // the scenario's own metrics
};

json GroupJson(const std::string& key, const Group& g) {
  // what the group shares: the law and its parameters, the scenario's settings but the
  // start (which its episodes draw)
  json settings = g.config->scenario_params;
  settings.erase("start");
  json j = {{"key", key},
            {"scenario", g.config->scenario},
            {"controller", g.config->controller.name},
            {"parameters", g.config->controller.params},
            {"settings", settings},
            {"episodes", g.episodes},
            {"recorded", g.recorded},
            {"converged", g.converged},
            {"success_rate", g.recorded ? double(g.converged) / g.recorded : 0.0},
            {"success_rate_ci95", {WilsonInterval(g.converged, g.recorded).first,
                                   WilsonInterval(g.converged, g.recorded).second}},
            {"reasons", g.reasons}};
  for (const char* k : kStatistics) {
    const auto v = g.values.find(k);
    if (v != g.values.end()) j[k] = Distribution(v->second, key + "\n" + k);
  }
  if (!g.task.empty()) {
    json task = json::object();
    for (const auto& [k, v] : g.task) task[k] = Distribution(v, key + "\ntask." + k);
    j["task"] = task;
  }
  return j;
}

}  // namespace

json Summarize(const SweepSpec& spec, const std::vector<json>& records) {
  std::map<std::string, const json*> by_id;
  for (const json& r : records) {
    if (r.contains("id") && r["id"].is_string()) by_id[r["id"].get<std::string>()] = &r;
  }
  std::vector<std::string> order;
  std::map<std::string, Group> groups;
  json metadata;
  int recorded = 0;
  std::map<std::string, int> builds;   // every build whose records were summarised, and how many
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
    ++builds[RecordBuild(r)];
    const json& m = r["metrics"];
    const std::string reason = m.value("reason", "unknown");
    ++g.reasons[reason];
    if (m.value("converged", false)) {
      ++g.converged;
      // only what the episode measured: a metric it does not report is absent, not 0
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
  for (const std::string& key : order) out_groups.push_back(GroupJson(key, groups[key]));
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  json meta = {{"spec_name", spec.name},
               {"spec", spec.source},
               {"episodes", spec.episodes.size()},
               {"recorded", recorded},
               {"missing", static_cast<int>(spec.episodes.size()) - recorded},
               {"builds", builds},
               {"collapsed", spec.collapsed},
               {"summarised_on", {{"hostname", host}, {"cores", std::thread::hardware_concurrency()}}}};
  if (!metadata.is_null()) {
    for (const char* k : {"git_commit", "servobench_version", "mujoco_version", "gl", "machine"}) {
      if (metadata.contains(k)) meta[k] = metadata[k];
    }
  }
  return {{"schema", "servobench.summary/2"}, {"metadata", meta}, {"groups", out_groups}};
}

}  // namespace servobench
