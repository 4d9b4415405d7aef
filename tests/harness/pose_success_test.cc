// Pose success as the image-based papers define it (ServoLoop::JudgeGoalPose), checked on
// the free camera against the goal pose rebuilt here from the configuration alone: the
// target's pose in E at the start and at the goal (t_m, θu) and the camera's first
// observed pose give X_WT, hence the goal X_WE* = X_WT X_ET*⁻¹; every pose error is then
// recomputed with Eigen's angle-axis, not the harness's SO(3) helpers.

#include "harness/episode.h"

#include <cmath>

#include <gtest/gtest.h>

#include "config/json_archive.h"

namespace servobench {
namespace {

Eigen::Isometry3d PoseOf(const Eigen::Vector3d& t, const Eigen::Vector3d& rotation_vector) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const double angle = rotation_vector.norm();
  if (angle > 0) X.linear() = Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
  X.translation() = t;
  return X;
}

struct PoseErrors {
  double mm, deg;
};
PoseErrors Errors(const Eigen::Isometry3d& X_WE_goal, const Eigen::Isometry3d& X_WE) {
  const Eigen::Isometry3d X_goal_E = X_WE_goal.inverse() * X_WE;
  return {1e3 * X_goal_E.translation().norm(), Eigen::AngleAxisd(X_goal_E.linear()).angle() * 180 / M_PI};
}

Eigen::Isometry3d TargetInE(const Json& pose) {
  const Eigen::Vector3d t(pose["t_m"][0], pose["t_m"][1], pose["t_m"][2]);
  const Eigen::Vector3d thetau(pose["thetau_deg"][0], pose["thetau_deg"][1], pose["thetau_deg"][2]);
  return PoseOf(t, thetau * M_PI / 180);
}

// the goal pose of a free-camera episode, from its configuration and first observation
Eigen::Isometry3d GoalPose(const EpisodeConfig& c, const EpisodeRecord& r) {
  const Eigen::Isometry3d X_WE0 = PoseOf(r.trace.front().p_WE, r.trace.front().r_WE);
  const Eigen::Isometry3d X_WT = X_WE0 * TargetInE(c.scenario_params["start"]);
  return X_WT * TargetInE(c.scenario_params["goal"]).inverse();
}

EpisodeConfig FreeCamera(const Json& episode) {
  return EpisodeConfigFromJson(
      {{"scenario", "free_camera"}, {"controller", {{"name", "point_ibvs"}}}, {"episode", episode}});
}

TEST(PoseSuccessTest, AConvergedEpisodeHeldAtTheGoalSucceedsLooseAndStrict) {
  // the feature test held for 60 cycles at 0.01 px: the 4 points fix the pose, so the
  // camera sits at the goal for the last 50 cycles
  const EpisodeConfig c =
      FreeCamera({{"perception", "ideal"}, {"converged_cycles", 60}, {"converged_px", 0.01}, {"converged_deg", 0.01}});
  const EpisodeRecord r = RunEpisode(c, nullptr);
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  const Eigen::Isometry3d X_WE_goal = GoalPose(c, r);
  const PoseErrors last = Errors(X_WE_goal, PoseOf(r.trace.back().p_WE, r.trace.back().r_WE));
  EXPECT_NEAR(r.metrics.values.at("final_position_error_mm"), last.mm, 1e-6);
  EXPECT_NEAR(r.metrics.values.at("final_rotation_error_deg"), last.deg, 1e-6);
  bool held = true;
  for (size_t k = r.trace.size() - 50; k < r.trace.size(); ++k) {
    const PoseErrors e = Errors(X_WE_goal, PoseOf(r.trace[k].p_WE, r.trace[k].r_WE));
    held &= e.mm < 1 && e.deg < 0.1;
  }
  EXPECT_TRUE(held) << "the last 50 poses are not within 1 mm and 0.1 deg";
  EXPECT_EQ(r.metrics.values.at("pose_success_strict"), held ? 1 : 0);
  EXPECT_EQ(r.metrics.values.at("pose_success_loose"), 1);
}

TEST(PoseSuccessTest, AnEpisodeStoppedFarFromTheGoalFailsLooseAndHasNoStrict) {
  // 0.3 s of a 50 deg, 0.2 m start: nowhere near; too few cycles for the strict criterion
  const EpisodeConfig c = FreeCamera({{"perception", "ideal"}, {"timeout_s", 0.3}});
  const EpisodeRecord r = RunEpisode(c, nullptr);
  ASSERT_EQ(r.metrics.reason, "timeout") << r.metrics.reason_detail;
  const PoseErrors last = Errors(GoalPose(c, r), PoseOf(r.trace.back().p_WE, r.trace.back().r_WE));
  ASSERT_TRUE(last.mm >= 50 || last.deg >= 10) << last.mm << " mm, " << last.deg << " deg";   // loose: 10% of 0.5 m
  EXPECT_NEAR(r.metrics.values.at("final_position_error_mm"), last.mm, 1e-6);
  EXPECT_EQ(r.metrics.values.at("pose_success_loose"), 0);
  EXPECT_EQ(r.metrics.values.count("pose_success_strict"), 0u);   // not measured, so absent
}

}  // namespace
}  // namespace servobench
