#include "harness/metrics.h"

#include <map>

#include "harness/scenario.h"

namespace servobench {
namespace {

MetricRegistry BuildLoopMetrics() {
  MetricRegistry r("metric");
  // the summary's, over a group's recorded episodes
  r.Register(HigherIsBetter(kSuccessRate, "1", "share of a group's recorded episodes that converged").Gate(0.10, 0));
  // the loop's, every episode
  r.Register(LowerIsBetter("iterations", "cycles", "control cycles run, every phase's").Gate(2, 0.10));
  r.Register(LowerIsBetter("sim_time_s", "s", "simulated time at the episode's end"));
  r.Register(Measured("initial_feature_error_px", "px", "largest pixel error against the goal images at the first cycle"));
  // over converged episodes these are below the convergence threshold by definition: reported, not gated
  r.Register(LowerIsBetter("final_feature_error_px", "px", "largest pixel error against the goal images at the end"));
  r.Register(LowerIsBetter("final_feature_error_deg", "deg", "largest angle error (line angles) at the end"));
  r.Register(LowerIsBetter("path_length_m", "m", "length of the tool's (camera's) path, observation to observation")
                 .Gate(0.01, 0.2));
  r.Register(HigherIsBetter("min_rank", "1", "smallest rank of the law's interaction matrix or Jacobian"));
  r.Register(LowerIsBetter("max_condition", "1", "largest condition number of the law's matrix"));
  r.Register(LowerIsBetter("peak_linear_velocity_mps", "m/s", "largest commanded linear speed (twist laws)"));
  r.Register(LowerIsBetter("peak_angular_velocity_radps", "rad/s", "largest commanded angular speed (twist laws)"));
  r.Register(Measured("dropped_frames", "frames", "frames lost to the dropout perturbation"));
  // measured by the scenarios with a pose goal (pliers, dots, free_camera)
  r.Register(LowerIsBetter("final_position_error_mm", "mm", "distance of the tool's final pose from the goal pose")
                 .Gate(0.2, 0.2));
  r.Register(LowerIsBetter("final_rotation_error_deg", "deg", "angle of the tool's final rotation from the goal's")
                 .Gate(0.05, 0.2));
  // pose success as the image-based papers define it (ServoLoop::JudgeGoalPose)
  r.Register(HigherIsBetter("pose_success_loose", "1",
                            "1 when the final pose is within 10% of the goal's target distance and 10 deg of the goal")
                 .Gate(0, 0));
  r.Register(HigherIsBetter("pose_success_strict", "1",
                            "1 when the last 50 cycles' poses are all within 1 mm and 0.1 deg of the goal "
                            "(absent for an episode of fewer cycles)")
                 .Gate(0, 0));
  // the pliers' (Cervera et al. Fig. 7): how straight the blobs' image paths are
  r.Register(HigherIsBetter("image_straightness", "1", "mean over the blobs of chord / image path length (1: straight)")
                 .Gate(0.05, 0));
  r.Register(LowerIsBetter("image_max_deviation", "1", "mean over the blobs of the largest deviation / chord"));
  // the dots scenarios' (Gans et al.'s canonical tasks)
  r.Register(LowerIsBetter("max_feature_excursion_px", "px", "furthest any dot's image went outside the start and goal"));
  r.Register(LowerIsBetter("max_camera_retreat_m", "m", "how far the camera backed away beyond the start and goal depth"));
  r.Register(HigherIsBetter("camera_path_straightness", "1", "chord / length of the camera's 3D path (1: straight)"));
  r.Register(LowerIsBetter("camera_path_max_deviation", "1", "largest deviation of the camera's path / chord"));
  r.Register(LowerIsBetter("cycles_to_converge", "cycles", "cycles until the goal test first held for good"));
  r.Register(LowerIsBetter("time_to_converge_s", "s", "simulated time from the first to the last image"));
  return r;
}

}  // namespace

const MetricRegistry& LoopMetrics() {
  static const MetricRegistry registry = BuildLoopMetrics();
  return registry;
}

const char* BetterName(Better better) {
  switch (better) {
    case Better::kLower: return "lower";
    case Better::kHigher: return "higher";
    case Better::kNeither: return "neither";
  }
  return "neither";
}

std::vector<MetricSpec> DeclaredMetrics() {
  std::vector<MetricSpec> all = LoopMetrics().entries();
  std::map<std::string, bool> seen;
  for (const MetricSpec& m : all) seen[m.name] = true;
  for (const ScenarioEntry& s : Scenarios().entries()) {
    for (MetricSpec m : s.metrics) {
      m.name = kTaskMetricPrefix + m.name;
      // two scenarios may measure one task metric (optical_axis, inspection: the axis)
      if (seen.emplace(m.name, true).second) all.push_back(std::move(m));
    }
  }
  return all;
}

std::optional<MetricSpec> FindDeclaredMetric(const std::string& name) {
  for (MetricSpec& m : DeclaredMetrics()) {
    if (m.name == name) return std::move(m);
  }
  return std::nullopt;
}

}  // namespace servobench
