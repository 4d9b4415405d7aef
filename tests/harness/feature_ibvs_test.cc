// feature_ibvs (controllers/feature_ibvs.h) on rendered images of the poster:
// - its L against finite differences of rendered images: the keypoints matched between
//   the images at +δ and −δ about a pose moved by ±δ along each axis, their measured
//   displacement against 2 L δ at their midpoints (the renderer knows nothing of L);
// - closed loop from the poster's default start (0.2 m and 50° off) with each detector;
// - too few inliers ends the episode with its own reason;
// - a wrong-sign control (its twist negated) that does not converge.

#include <cmath>

#include <gtest/gtest.h>

#include "controllers/feature_ibvs.h"
#include "controllers/point_ibvs.h"
#include "controllers/registry.h"
#include "geometry/spatial.h"
#include "harness/calibration.h"
#include "harness/episode.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "tests/harness/shared_renderer.h"
#include "tests/harness/wrong_sign_law.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Controllers().Register(
    LawEntryFor<testing::WrongSign<FeatureIbvsController>>(
        "test_feature_ibvs_wrong_sign", "feature_ibvs with its twist negated (tests/harness/feature_ibvs_test.cc)"));

TEST(FeatureIbvsTest, InteractionMatchesFiniteDifferencesOfMatchedKeypoints) {
  const int width = 320, height = 240;
  Renderer& renderer = testing::SharedRenderer({width, height});
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("poster_free_camera")));
  world->ResetToKeyframe("home");
  const RigInfo mono{"mono", "free_camera_mono", "free_camera_mono"};
  const int body = world->BodyId("free_camera"), camera = world->CameraId(mono.left_camera);
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
  X_WE.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_WE.translation() = Eigen::Vector3d(0.59, -0.04, 0.4502);
  const double Z = 0.45;   // the poster's face, everywhere in view
  auto observe_at = [&](const Eigen::Isometry3d& X) {
    world->SetMocapPose(body, X * Eigen::Translation3d(0, 0, -0.06));
    StereoBlobObservation o;
    o.cameras = 1;
    o.images.push_back(renderer.Render(*world, camera).bgr);
    o.depth_prior_m = Z;
    return o;
  };
  const StereoCalibration calibration = TrueCalibration(*world, mono, "eye_in_hand_E", width, height);
  for (const std::string detector : {"orb", "akaze", "sift"}) {
    FeatureIbvsController::Params params;
    params.detector = detector;
    params.ransac_px = 1;
    const FeatureIbvsController law(params, 1.0 / 30);
    // a few pixels of image motion along each axis: 5 mm across, 10 mm along, 0.5°, 1.5° about z
    const double steps[6] = {5e-3, 5e-3, 10e-3, 8.7e-3, 8.7e-3, 26e-3};
    for (int axis = 0; axis < 6; ++axis) {
      Vector6d delta = Vector6d::Zero();
      delta[axis] = steps[axis];
      const auto pairs = law.Inliers(observe_at(X_WE * SE3Exp(delta)), observe_at(X_WE * SE3Exp(-delta)), kLeft);
      ASSERT_GT(pairs.size(), 20u) << detector << ", axis " << axis;
      double dot = 0, predicted_sq = 0, measured_sq = 0;
      for (const auto& [plus, minus] : pairs) {
        const Eigen::Vector2d measured = plus - minus;
        const Eigen::Vector2d predicted =
            PointInteraction((plus + minus) / 2, Z, calibration.camera[kLeft].intrinsics) * (2 * delta);
        dot += measured.dot(predicted);
        predicted_sq += predicted.squaredNorm();
        measured_sq += measured.squaredNorm();
      }
      // ORB's keypoints sit on its pyramid's levels: their positions are the coarsest (0.979
      // measured about z, 0.99 and more elsewhere)
      EXPECT_GT(dot / std::sqrt(predicted_sq * measured_sq), 0.97) << detector << ", axis " << axis;
      EXPECT_NEAR(dot / predicted_sq, 1.0, 0.05) << detector << ", axis " << axis;
    }
  }
}

Json PosterRun(const Json& controller) {
  return {{"scenario", "poster"}, {"controller", controller}, {"episode", {{"timeout_s", 20}}}};
}

TEST(FeatureIbvsTest, ConvergesFromThePostersStartWithEachDetector) {
  // measured on this machine: 58–59 cycles, 1.3–1.9 mm and 0.10–0.15° at the end
  for (const std::string detector : {"orb", "akaze", "sift"}) {
    const EpisodeRecord r =
        RunEpisode(EpisodeConfigFromJson(PosterRun({{"name", "feature_ibvs"}, {"detector", detector}})),
                   &testing::SharedRenderer());
    ASSERT_EQ(r.metrics.reason, "converged") << detector << ": " << r.metrics.reason_detail;
    EXPECT_LT(r.metrics.values.at("cycles_to_converge"), 90) << detector;
    EXPECT_LT(r.metrics.values.at("final_position_error_mm"), 3) << detector;
    EXPECT_LT(r.metrics.values.at("final_rotation_error_deg"), 0.3) << detector;
  }
}

// the stereo variant with depth triangulated from the current pair
TEST(FeatureIbvsTest, TheStereoVariantWithStereoDepthConverges) {
  // measured: 58 cycles, 3.4 mm at the end
  const Json config = {{"scenario", "poster"},
                       {"controller", {{"name", "feature_ibvs"}, {"cameras", "stereo"}, {"depth", "stereo"}}},
                       {"scenario_params", {{"camera", "stereo"}}},
                       {"episode", {{"timeout_s", 20}}}};
  const EpisodeRecord r = RunEpisode(EpisodeConfigFromJson(config), &testing::SharedRenderer());
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_LT(r.metrics.values.at("cycles_to_converge"), 90);
  EXPECT_LT(r.metrics.values.at("final_position_error_mm"), 5);
}

// not one plane: RANSAC on the fundamental matrix (a homography is refused there); the
// distractor poster and the objects at other depths around the target
TEST(FeatureIbvsTest, OnTheClutterTheFundamentalMatrixConverges) {
  // measured: 60 cycles, 1.4 mm and 0.11° at the end (orb)
  const Json config = {{"scenario", "clutter"},
                       {"controller", {{"name", "feature_ibvs"}, {"model", "fundamental"}}},
                       {"episode", {{"timeout_s", 20}}}};
  const EpisodeRecord r = RunEpisode(EpisodeConfigFromJson(config), &testing::SharedRenderer());
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_LT(r.metrics.values.at("final_position_error_mm"), 3);
  EXPECT_LT(r.metrics.values.at("final_rotation_error_deg"), 0.3);
}

TEST(FeatureIbvsTest, TooFewInliersIsAReasonOfItsOwn) {
  const EpisodeRecord r = RunEpisode(EpisodeConfigFromJson(PosterRun({{"name", "feature_ibvs"}, {"min_inliers", 10000}})),
                                     &testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "too_few_inliers");
  EXPECT_NE(r.metrics.reason_detail.find("fewer than min_inliers 10000"), std::string::npos) << r.metrics.reason_detail;
}

TEST(FeatureIbvsTest, TheWrongSignDoesNotConverge) {
  const EpisodeRecord r =
      RunEpisode(EpisodeConfigFromJson(PosterRun({{"name", "test_feature_ibvs_wrong_sign"}})), &testing::SharedRenderer());
  EXPECT_NE(r.metrics.reason, "converged");
}

}  // namespace
}  // namespace servobench
