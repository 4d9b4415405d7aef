// The planar-target scenarios: the free camera integrates its twist exactly, the dots are
// labelled by colour whatever the rotation, rendered perception agrees with the ideal
// one, the classic laws' known behaviours appear in closed loop, and a dot leaving the
// image is a reason of its own.

#include "harness/episode.h"

#include <cmath>

#include <gtest/gtest.h>

#include "config/json_archive.h"
#include "geometry/spatial.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

EpisodeConfig Dots(const std::string& scenario, const std::string& law, const Json& params = Json::object(),
                   const Json& episode = {{"perception", "ideal"}}, const Json& controller = Json::object()) {
  Json c = controller;
  c["name"] = law;
  return EpisodeConfigFromJson({{"scenario", scenario}, {"controller", c}, {"scenario_params", params},
                                {"episode", episode}});
}

double Metric(const EpisodeRecord& r, const std::string& name) {
  const auto it = r.metrics.values.find(name);
  return it == r.metrics.values.end() ? NAN : it->second;
}

Eigen::Isometry3d Pose(const CycleRecord& c) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const double angle = c.r_WE.norm();
  if (angle > 0) X.linear() = Eigen::AngleAxisd(angle, c.r_WE / angle).toRotationMatrix();
  X.translation() = c.p_WE;
  return X;
}

TEST(DotsTest, TheFreeCameraMovesByTheExponentialOfItsTwist) {
  const EpisodeConfig c = Dots("free_camera", "point_ibvs");
  const EpisodeRecord r = RunEpisode(c, nullptr);
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  ASSERT_GT(r.trace.size(), 1u);
  const double dt = r.trace[1].t_s - r.trace[0].t_s;   // the period run, as the trace times it
  ASSERT_GT(r.trace.size(), 10u);
  for (size_t k = 0; k + 1 < r.trace.size(); ++k) {
    const Eigen::Isometry3d expected = Pose(r.trace[k]) * SE3Exp(r.trace[k].twist_E * dt);
    const Eigen::Isometry3d next = Pose(r.trace[k + 1]);
    EXPECT_LT((expected.translation() - next.translation()).norm(), 1e-9) << "cycle " << k;
    EXPECT_LT(RotationLog(expected.linear().transpose() * next.linear()).norm(), 1e-9) << "cycle " << k;
  }
  // at the goal: the target 0.5 m ahead, centred, unrotated
  EXPECT_LT(Metric(r, "final_position_error_mm"), 5);
  EXPECT_EQ(Metric(r, "cycles_to_converge"), r.metrics.iterations);
  // what this scenario does not measure is absent (the pliers' image straightness)
  EXPECT_EQ(r.metrics.values.count("image_straightness"), 0u);
}

TEST(DotsTest, RenderedDotsAgreeWithTheIdealOnesAndAreLabelledByColourAfterAHalfTurn) {
  for (const double turn : {0.0, 180.0}) {
    const Json params = {{"canonical", {{"task", "optical_axis_rotation"}, {"amount", turn}}}, {"camera", "stereo"}};
    Json rendered_loop = {{"perception", "rendered"}, {"max_cycles_per_phase", 1}};
    Json ideal_loop = {{"perception", "ideal"}, {"max_cycles_per_phase", 1}};
    const EpisodeRecord rendered =
        RunEpisode(Dots("free_camera", "point_ibvs", params, rendered_loop), testing::SharedRenderer());
    const EpisodeRecord ideal = RunEpisode(Dots("free_camera", "point_ibvs", params, ideal_loop), nullptr);
    ASSERT_EQ(rendered.trace.size(), 1u) << rendered.metrics.reason_detail;
    ASSERT_EQ(ideal.trace.size(), 1u);
    const Eigen::VectorXd d = rendered.trace[0].image_features - ideal.trace[0].image_features;
    ASSERT_EQ(d.size(), 16);   // 4 dots, (u, v), both cameras
    // the disc's centroid against its projected centre: detection is sub-pixel
    EXPECT_LT(d.cwiseAbs().maxCoeff(), 0.3) << "turn " << turn << ": " << d.transpose();
    // a half turn swaps the dots' places: dot 0 now where dot 2 was at the goal
    if (turn == 180) {
      const std::vector<double> goal = ideal.details["desired"]["image_features"].get<std::vector<double>>();
      ASSERT_EQ(goal.size(), 16u);
      EXPECT_LT((ideal.trace[0].image_features.segment<2>(0) - Eigen::Vector2d(goal[4], goal[5])).norm(), 1.0);
    }
  }
}

TEST(DotsTest, ImageBasedServoingRetreatsOnAHalfTurnWhilePositionBasedDoesNot) {
  const Json turn = {{"canonical", {{"task", "optical_axis_rotation"}, {"amount", 150}}}};
  const Json current = {{"interaction", "current"}};   // depths held at the goal's: it comes back
  const EpisodeRecord ibvs = RunEpisode(Dots("free_camera", "point_ibvs", turn, {{"perception", "ideal"}}, current), nullptr);
  const EpisodeRecord pbvs = RunEpisode(Dots("free_camera", "pbvs", turn), nullptr);
  ASSERT_EQ(ibvs.metrics.reason, "converged") << ibvs.metrics.reason_detail;
  ASSERT_EQ(pbvs.metrics.reason, "converged") << pbvs.metrics.reason_detail;
  // Chaumette 1998: the points' straight image paths pass near the centre, so the camera
  // backs off along its axis; a turn about the axis needs none of that
  EXPECT_GT(Metric(ibvs, "max_camera_retreat_m"), 0.25);   // half the 0.5 m depth
  EXPECT_LT(Metric(pbvs, "max_camera_retreat_m"), 1e-3);
  EXPECT_LT(Metric(pbvs, "path_length_m"), 1e-3);          // it only turns
}

TEST(DotsTest, ADotLeavingTheImageIsAReasonOfItsOwn) {
  // the goal's target 0.3 m to the side at 0.5 m: outside the 58° horizontal field of view
  const Json away = {{"goal", {{"t_m", {0.3, 0, 0.5}}}}};
  const EpisodeRecord r = RunEpisode(Dots("free_camera", "pbvs", away), nullptr);
  EXPECT_EQ(r.metrics.reason, "features_left_image") << r.metrics.reason_detail;
  EXPECT_NE(r.metrics.reason_detail.find("left the camera's image"), std::string::npos) << r.metrics.reason_detail;
}

TEST(DotsTest, TheArmServoesOntoTheDotsOnRenderedImages) {
  const EpisodeConfig c = Dots("dots", "point_ibvs", Json::object(), {{"perception", "rendered"}, {"timeout_s", 20}});
  const EpisodeRecord r = RunEpisode(c, testing::SharedRenderer());
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_LT(Metric(r, "final_position_error_mm"), 10);
  EXPECT_GT(Metric(r, "path_length_m"), 0.05);
}

TEST(DotsTest, BadParametersAreRefusedByName) {
  auto refused = [](const Json& params, const std::string& scenario = "free_camera") {
    try {
      Dots(scenario, "point_ibvs", params);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refused({{"camera", "fisheye"}}).find("camera: unknown value 'fisheye'"), std::string::npos);
  EXPECT_NE(refused({{"canonical", {{"task", "spiral"}}}}).find("canonical.task: unknown value 'spiral'"), std::string::npos);
  EXPECT_NE(refused({{"goal", {{"t_m", {0, 0, 0.01}}}}}).find("goal.t_m"), std::string::npos);
  EXPECT_NE(refused({{"target", {{"count", 9}}}}).find("target.count: 9 is out of range [3, 6]"), std::string::npos);
  EXPECT_NE(refused({{"camera", "mono"}}, "dots").find("the arm carries the stereo rig"), std::string::npos);
}

}  // namespace
}  // namespace servobench
