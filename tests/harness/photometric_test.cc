// photometric (controllers/photometric.h) on rendered images of the poster:
// - its L_I against central finite differences of rendered images: the mono camera above
//   the poster moved by a small twist along each of its six axes, I(+δ) − I(−δ) against
//   2 L_I δ over every pixel used (the renderer knows nothing of L_I);
// - closed loop from a documented start near the goal, converged with the numbers asserted;
// - a wrong-sign control (the same law, its twist negated) that does not converge.

#include <cmath>

#include <gtest/gtest.h>

#include "controllers/photometric.h"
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
    LawEntryFor<testing::WrongSign<PhotometricController>>(
        "test_photometric_wrong_sign", "photometric with its twist negated (tests/harness/photometric_test.cc)"));

// over the poster, 0.45 m above its face, looking straight down: the mono camera (at E)
// or the stereo rig (each camera off E: its screw transform is checked too)
void ExpectInteractionMatchesFiniteDifferences(const std::string& cameras) {
  const int width = 320, height = 240;
  Renderer& renderer = testing::SharedRenderer({width, height});
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("poster_free_camera")));
  world->ResetToKeyframe("home");
  const bool stereo = cameras == "stereo";
  const RigInfo rig = stereo ? RigInfo{"eye_in_hand", "eye_in_hand_left", "eye_in_hand_right"}
                             : RigInfo{"mono", "free_camera_mono", "free_camera_mono"};
  const int body = world->BodyId("free_camera");
  const int ids[2] = {world->CameraId(rig.left_camera), world->CameraId(rig.right_camera)};
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
  X_WE.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_WE.translation() = Eigen::Vector3d(0.59, -0.04, 0.4502);
  const double Z = 0.45;   // the poster's face is 0.2 mm above the floor
  auto observe_at = [&](const Eigen::Isometry3d& X) {
    world->SetMocapPose(body, X * Eigen::Translation3d(0, 0, -0.06));
    StereoBlobObservation o;
    o.cameras = stereo ? 2 : 1;
    for (int c = 0; c < o.cameras; ++c) o.images.push_back(renderer.Render(*world, ids[c]).bgr);
    o.depth_prior_m = Z;
    return o;
  };
  // σ = 2 px: the 7-tap derivative passes a ramp at unit gain but attenuates the
  // texture's finest content (without smoothing the images move ~20% more than L_I says,
  // gains 1.19–1.28 measured; docs/laws.md), which smoothing both the features and the
  // gradient removes
  PhotometricController::Params params;
  params.cameras = cameras;
  params.smoothing_px = 2;
  const PhotometricController law(params, 1.0 / 30);
  const StereoBlobObservation at_rest = observe_at(X_WE);
  const StereoCalibration calibration = TrueCalibration(*world, rig, "eye_in_hand_E", width, height);
  const Eigen::MatrixXd L = law.InteractionMatrix(at_rest, calibration);
  ASSERT_EQ(L.rows(), at_rest.cameras * (width - 20) * (height - 20));

  // about a pixel of image motion along each axis: 1.5 mm across, 3 mm along the axis,
  // 0.1° about x and y, 0.3° about the axis (whose image motion is the radius times it)
  const double steps[6] = {1.5e-3, 1.5e-3, 3e-3, 1.7e-3, 1.7e-3, 5e-3};
  for (int axis = 0; axis < 6; ++axis) {
    Vector6d delta = Vector6d::Zero();
    delta[axis] = steps[axis];
    const Eigen::VectorXd plus = law.Features(observe_at(X_WE * SE3Exp(delta)));
    const Eigen::VectorXd minus = law.Features(observe_at(X_WE * SE3Exp(-delta)));
    const Eigen::VectorXd measured = plus - minus, predicted = 2 * L * delta;
    const double cosine = measured.dot(predicted) / (measured.norm() * predicted.norm());
    const double gain = measured.dot(predicted) / predicted.squaredNorm();   // least-squares scale
    EXPECT_GT(cosine, 0.95) << cameras << ", axis " << axis;
    EXPECT_NEAR(gain, 1.0, 0.1) << cameras << ", axis " << axis;
  }
}

TEST(PhotometricTest, InteractionMatchesFiniteDifferencesOfRenderedImagesMono) {
  ExpectInteractionMatchesFiniteDifferences("mono");
}

TEST(PhotometricTest, InteractionMatchesFiniteDifferencesOfRenderedImagesStereo) {
  ExpectInteractionMatchesFiniteDifferences("stereo");
}

// the poster's free camera, mono, a start near the goal: 1.7 cm and 3.3° off (photometric
// servoing's domain is about the basin of the image's autocorrelation). The dots' goal
// test holds within 0.5 px long before the pose is there (a sideways offset and a turn
// about the other image axis move the central dots alike), so the loop is asked to hold
// it for 300 cycles: the law's own convergence is what is judged, by the pose
Json NearStart(const std::string& law) {
  return {{"scenario", "poster"},
          {"controller", {{"name", law}}},
          {"episode", {{"timeout_s", 30}, {"converged_cycles", 300}}},
          {"scenario_params", {{"start", {{"t_m", {0.01, -0.01, 0.51}}, {"thetau_deg", {1, -1, 3}}}}}}};
}

TEST(PhotometricTest, ConvergesFromANearStartOnThePoster) {
  testing::SharedRenderer();
  const EpisodeRecord r = RunEpisode(EpisodeConfigFromJson(NearStart("photometric")), &testing::SharedRenderer());
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  // measured: 0.09 mm and 0.010° after 377 cycles (12.8 s simulated)
  EXPECT_LT(r.metrics.values.at("final_position_error_mm"), 0.5);
  EXPECT_LT(r.metrics.values.at("final_rotation_error_deg"), 0.05);
  EXPECT_EQ(r.metrics.values.at("pose_success_strict"), 1);
}

TEST(PhotometricTest, TheWrongSignDoesNotConverge) {
  const EpisodeRecord r =
      RunEpisode(EpisodeConfigFromJson(NearStart("test_photometric_wrong_sign")), &testing::SharedRenderer());
  testing::ExpectDrivenAway(r);
}

}  // namespace
}  // namespace servobench
