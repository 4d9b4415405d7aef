// Whole episodes on rendered images: a short converging one for each controller, and
// failures that end with their reason.

#include "harness/episode.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

EpisodeConfig Short(const std::string& controller) {
  EpisodeConfig c;
  c.controller.name = controller;
  c.controller.gains = Vector6d::Constant(0.1);
  c.calibration = "exact";
  c.calibration_noise = CalibrationPreset("exact");
  c.start.rotation_deg = 15;
  c.start.offset_E = Eigen::Vector3d(0.01, 0, -0.02);
  c.timeout_s = 20;
  return c;
}

TEST(EpisodeTest, Blob2dConvergesOnRenderedImages) {
  const EpisodeRecord r = RunEpisode(Short("blob2d"), testing::SharedRenderer());
  const EpisodeMetrics& m = r.metrics;
  EXPECT_EQ(m.reason, "converged") << m.reason_detail;
  EXPECT_TRUE(m.converged);
  EXPECT_LT(m.final_feature_error_px, 1.0);
  EXPECT_LT(m.final_position_error_mm, 5.0);
  EXPECT_LT(m.final_rotation_error_deg, 1.0);
  EXPECT_GT(m.initial_feature_error_px, 10.0);
  EXPECT_EQ(static_cast<int>(r.trace.size()), m.iterations + 1);
  EXPECT_EQ(m.min_rank, 6);
  EXPECT_GT(m.path_length_m, 0.01);
  // the trace starts where the metrics say and ends at the goal images
  EXPECT_NEAR(r.trace.back().image_error.cwiseAbs().maxCoeff(), m.final_feature_error_px, 1e-9);
}

TEST(EpisodeTest, Blob3dConvergesOnRenderedImages) {
  EpisodeConfig c = Short("blob3d");
  c.controller.gains << 0.1, 0.1, 0.1, 0.05, 0.05, 0.05;
  const EpisodeRecord r = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_LT(r.metrics.final_position_error_mm, 5.0);
}

TEST(EpisodeTest, SameConfigAndSeedGiveTheSameMetrics) {
  EpisodeConfig c = Short("blob2d");
  c.calibration_noise = CalibrationPreset("coarse");
  c.start.rotation_deg = 10;
  c.timeout_s = 3;
  const EpisodeRecord a = RunEpisode(c, testing::SharedRenderer());
  const EpisodeRecord b = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(a.metrics.iterations, b.metrics.iterations);
  EXPECT_EQ(a.metrics.final_feature_error_px, b.metrics.final_feature_error_px);
  EXPECT_EQ(a.metrics.final_position_error_mm, b.metrics.final_position_error_mm);
}

TEST(EpisodeTest, TargetOutOfViewEndsWithFeaturesLost) {
  EpisodeConfig c = Short("blob2d");
  c.start.offset_E = Eigen::Vector3d(0.25, 0, 0);   // the pliers leave both views
  const EpisodeRecord r = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "features_lost");
  EXPECT_FALSE(r.metrics.converged);
  EXPECT_FALSE(r.metrics.reason_detail.empty());
}

TEST(EpisodeTest, TimeoutIsRecorded) {
  EpisodeConfig c = Short("blob2d");
  c.timeout_s = 0.1;
  const EpisodeRecord r = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "timeout");
  EXPECT_GE(r.metrics.sim_time_s, 0.1);
}

// ideal perception needs no renderer, converges like the rendered loop, and its goal
// features are the ground truth that rendered perception must match
TEST(EpisodeTest, IdealPerceptionIsTheGroundTruthOfRenderedPerception) {
  EpisodeConfig c = Short("blob2d");
  c.perception = "ideal";
  const EpisodeRecord ideal = RunEpisode(c, nullptr);
  EXPECT_EQ(ideal.metrics.reason, "converged") << ideal.metrics.reason_detail;
  EXPECT_LT(ideal.metrics.final_position_error_mm, 5.0);
  c.perception = "rendered";
  c.timeout_s = 0.05;   // only the goal images are needed
  const EpisodeRecord rendered = RunEpisode(c, testing::SharedRenderer());
  const Eigen::VectorXd e = rendered.desired_image_features - ideal.desired_image_features;
  for (int i = 0; i < e.size(); ++i) {
    if (i % 3 == 2) {
      EXPECT_LT(std::abs(e[i]) * 180 / M_PI, 1.0) << i;
    } else {
      EXPECT_LT(std::abs(e[i]), 1.0) << i;
    }
  }
  c.perception = "psychic";
  EXPECT_THROW(RunEpisode(c, nullptr), std::invalid_argument);
  c.perception = "rendered";
  EXPECT_THROW(RunEpisode(c, nullptr), std::invalid_argument);
}

TEST(EpisodeTest, BadConfigurationsAreRefusedBeforeRunning) {
  EpisodeConfig c = Short("blob2d");
  c.scenario = "kitchen";
  EXPECT_THROW(RunEpisode(c, testing::SharedRenderer()), std::invalid_argument);
  c = Short("blob2d");
  c.controller.name = "pid";
  EXPECT_THROW(RunEpisode(c, testing::SharedRenderer()), std::invalid_argument);
  c = Short("blob2d");
  c.start.rotation_deg = 120;
  EXPECT_THROW(RunEpisode(c, testing::SharedRenderer()), std::invalid_argument);
  c = Short("blob2d");
  c.width = 640;   // the renderer is 320x240
  EXPECT_THROW(RunEpisode(c, testing::SharedRenderer()), std::invalid_argument);
}

}  // namespace
}  // namespace servobench
