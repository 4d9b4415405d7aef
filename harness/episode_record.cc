#include "harness/episode_record.h"

#include <cmath>

namespace servobench {

Json MetricsToJson(const EpisodeMetrics& m) {
  auto finite = [](double x) { return std::isfinite(x) ? Json(x) : Json(); };   // JSON has no infinity
  Json j = {{"converged", m.converged},
            {"reason", m.reason},
            {"reason_detail", m.reason_detail},
            {"iterations", m.iterations},
            {"sim_time_s", m.sim_time_s}};
  for (const auto& [k, v] : m.values) j[k] = finite(v);
  if (!m.task.empty() || !m.task_labels.empty()) {
    Json task = Json::object();
    for (const auto& [k, v] : m.task) task[k] = finite(v);
    for (const auto& [k, v] : m.task_labels) task[k] = v;
    j["task"] = task;
  }
  return j;
}

}  // namespace servobench
