#include "harness/head_tasks.h"

#include "harness/head_task.h"

namespace servobench {

using head_task::Clock;
using head_task::FindPeg;
using head_task::HeadTask;
using head_task::TaskFailure;

bool IsHeadScenario(const std::string& scenario) {
  return scenario == "optical_axis" || scenario == "inspection" || scenario == "peg_in_hole";
}

EpisodeRecord RunHeadTaskEpisode(const EpisodeConfig& config, Renderer& renderer,
                                 const FrameSink& sink) {
  const auto wall_start = Clock::now();
  HeadTask t(config, renderer, sink);
  std::string reason = "converged", detail;
  try {
    if (config.scenario == "optical_axis") {
      head_task::RunOpticalAxis(t);
      detail = "the hand tip reached the image centre in every plane";
    } else if (config.scenario == "inspection") {
      const std::string chosen = head_task::RunInspection(t);
      if (chosen != FindPeg(config.head_task.peg).hole) {
        throw TaskFailure{"wrong_hole", "inspection chose the " + chosen + " hole for the " +
                                            config.head_task.peg + " (its hole: " +
                                            FindPeg(config.head_task.peg).hole + ")"};
      }
      detail = "inspection chose the " + chosen + " hole";
    } else if (config.scenario == "peg_in_hole") {
      head_task::RunPegInHole(t);
      detail = "the peg is in its hole";
    } else {
      throw std::invalid_argument("unknown head scenario '" + config.scenario + "'");
    }
  } catch (const TaskFailure& f) {
    reason = f.reason;
    detail = f.detail;
  }
  EpisodeRecord& record = t.record();
  record.metrics.reason = reason;
  record.metrics.reason_detail = detail;
  record.metrics.converged = reason == "converged";
  record.metrics.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  return std::move(record);
}

}  // namespace servobench
