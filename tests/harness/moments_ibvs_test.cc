// moments_ibvs (controllers/moments_ibvs.h) on rendered images of the dots:
// - its L, points and regions, against central differences of its features of rendered
//   and detected dots, the mono free camera moved by a small twist along each axis;
// - a large region's centroid: its ω_x and ω_y columns are the region model's (Chaumette
//   2004: 1 + y_g² + 4 n02 for v), measurably steeper than the point model's (1 + y_g²);
// - closed loops from the free camera's default start, converged with the numbers asserted;
// - a wrong-sign control (the same law, its twist negated) that does not converge.

#include <cmath>

#include <gtest/gtest.h>

#include "controllers/moments_ibvs.h"
#include "controllers/point_ibvs.h"
#include "controllers/registry.h"
#include "geometry/spatial.h"
#include "harness/blob_observation.h"
#include "harness/calibration.h"
#include "harness/episode.h"
#include "harness/renderer.h"
#include "harness/scenarios/dots_task.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/dots.h"
#include "tests/harness/shared_renderer.h"
#include "tests/harness/wrong_sign_law.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Controllers().Register(
    LawEntryFor<testing::WrongSign<MomentsIbvsController>>(
        "test_moments_ibvs_wrong_sign", "moments_ibvs with its twist negated (tests/harness/moments_ibvs_test.cc)"));

// the mono free camera 0.5 m in front of the irregular dots, looking straight at them
struct DotsView {
  static constexpr int kWidth = 640, kHeight = 480;
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("free_camera")));
  dots_task::TargetLayout layout;
  Eigen::Isometry3d X_WT, X_WE_goal;
  int body = 0, camera = 0;
  StereoCalibration calibration;

  DotsView(double side_m, double radius_m) {
    world->ResetToKeyframe("home");
    layout.layout = "irregular";
    layout.side_m = side_m;
    layout.radius_m = radius_m;
    X_WT = dots_task::PlaceTarget(*world, layout);
    X_WE_goal = X_WT * Eigen::Translation3d(0, 0, -0.5);
    body = world->BodyId("free_camera");
    camera = world->CameraId("free_camera_mono");
    calibration = TrueCalibration(*world, RigInfo{"mono", "free_camera_mono", "free_camera_mono"}, "eye_in_hand_E",
                                  kWidth, kHeight);
  }
  // the dots detected in the rendered image from X_WE, the first `count`
  StereoBlobObservation Observe(const Eigen::Isometry3d& X_WE, int count) {
    world->SetMocapPose(body, X_WE * Eigen::Translation3d(0, 0, -0.06));
    const cv::Mat image = testing::SharedRenderer({kWidth, kHeight}).Render(*world, camera).bgr;
    const DotDetection dots = DetectDots(image, count, layout.detection);
    EXPECT_TRUE(dots.all_found()) << dots.Missing();
    StereoBlobObservation o;
    o.cameras = 1;
    for (int i = 0; i < count; ++i) {
      StereoBlob b;
      b.image[kLeft] = ImageFeatureOf(dots.dots[i]);
      o.blobs.push_back(b);
    }
    o.depth_prior_m = 0.5;
    return o;
  }
};

double RelativeError(const Eigen::MatrixXd& measured, const Eigen::MatrixXd& model) {
  return (measured - model).norm() / model.norm();
}

// 0.25 m of dots 0.5 m away (the default 0.1 m hardly moves the invariants above the
// detection's noise: the ω columns of P_x, P_y scale with the pattern's angular size)
TEST(MomentsIbvsRenderedTest, InteractionMatchesFiniteDifferencesOfRenderedDots) {
  DotsView view(0.25, 0.03);
  Eigen::MatrixXd block_of[2];   // each kind's P_x, P_y rows, ω_x, ω_y columns, measured
  Eigen::MatrixXd model_of[2];
  for (int kind = 0; kind < 2; ++kind) {
    MomentsIbvsController::Params params;
    params.moments = kind == 0 ? "points" : "regions";
    const MomentsIbvsController law(params, 1.0 / 30);
    const StereoBlobObservation at_rest = view.Observe(view.X_WE_goal, 4);
    const std::vector<MomentsReference> reference = law.References(at_rest, view.calibration);
    const Eigen::MatrixXd L = law.InteractionAt(at_rest, view.calibration, reference);
    // a few pixels of image motion each: 5 mm across, 1 cm along the axis, 1.1° about x
    // and y, 1.7° about the axis
    const double steps[6] = {5e-3, 5e-3, 1e-2, 2e-2, 2e-2, 3e-2};
    Eigen::MatrixXd numeric(6, 6);
    for (int axis = 0; axis < 6; ++axis) {
      Vector6d delta = Vector6d::Zero();
      delta[axis] = steps[axis];
      const Eigen::VectorXd plus = law.FeaturesAt(view.Observe(view.X_WE_goal * SE3Exp(delta), 4), view.calibration, reference);
      const Eigen::VectorXd minus = law.FeaturesAt(view.Observe(view.X_WE_goal * SE3Exp(-delta), 4), view.calibration, reference);
      numeric.col(axis) = law.Error(plus, minus) / (2 * steps[axis]);
    }
    SCOPED_TRACE(params.moments + "\nL\n" + ::testing::PrintToString(L) + "\nmeasured\n" + ::testing::PrintToString(numeric));
    // x_n, y_n, a_n and α against the motions that drive them: x_n ↔ (v_x, ω_y), y_n ↔
    // (v_y, ω_x), a_n ↔ v_z, α ↔ ω_z; measured within 1% (0.4–0.8%)
    const int rows[4] = {0, 1, 2, 5};
    const int cols[4][2] = {{0, 4}, {1, 3}, {2, 2}, {5, 5}};
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 2; ++k) {
        const double model = L(rows[r], cols[r][k]), measured = numeric(rows[r], cols[r][k]);
        EXPECT_NEAR(measured / model, 1, 0.02) << "row " << rows[r] << ", column " << cols[r][k];
      }
    }
    // the invariants against the two rotations they are for: measured 7% (points) and 3%
    // (regions) off, the detection's noise on a pattern 230 px across
    block_of[kind] = numeric.block<2, 2>(3, 3);
    model_of[kind] = L.block<2, 2>(3, 3);
    EXPECT_LT(RelativeError(block_of[kind], model_of[kind]), 0.15);
  }
  // the two kinds are different features with different L, each its own: neither model
  // fits the other's measurements (measured 1.49 and 0.71 off)
  EXPECT_GT(RelativeError(block_of[1], model_of[0]), 0.5);
  EXPECT_GT(RelativeError(block_of[0], model_of[1]), 0.5);
}

// one disc of radius 0.1 m, 0.5 m away, 0.1 m off the optical axis along y (the other
// dots hidden): n02 = r²/(4 Z²) = 0.01, so the region model's v column for ω_x is
// 1 + y_g² + 0.04 against the point model's 1 + y_g², 4% apart; the rendered centroid
// follows the region model
TEST(MomentsIbvsRenderedTest, ALargeRegionsCentroidMovesAsItsMomentsSayNotAsItsCentre) {
  DotsView view(0.5, 0.0625);
  // dot 0 at (0.04, 0.1) of T with radius 0.1 (T's y is the body's −y; its face 0.5 mm up)
  view.world->SetGeomPlacement(view.world->GeomId("dot_0"), Eigen::Vector3d(0.04, -0.1, 0.0005),
                               Eigen::Vector3d(0.1, 0.0005, 0));
  for (int i = 1; i < 6; ++i) {
    view.world->SetGeomPlacement(view.world->GeomId("dot_" + std::to_string(i)), Eigen::Vector3d(0, 0, -1),
                                 Eigen::Vector3d(0.01, 0.0005, 0));
  }
  view.world->Forward();
  const double Z = 0.5 - 0.001;   // the disc's face
  const PinholeIntrinsics& k = view.calibration.camera[kLeft].intrinsics;
  const StereoBlobObservation at_rest = view.Observe(view.X_WE_goal, 1);
  // the centroid's L from the region's moments: ẋ_g = (ṁ10 − x_g ṁ00) / m00
  const ImageMoments m = DotMoments(at_rest, kLeft, k, true);
  const Eigen::Matrix<double, 10, 6> L_m = RegionMomentInteraction(m, 0, 0, 1 / Z);
  const double xg = m.m[1][0] / m.m[0][0], yg = m.m[0][1] / m.m[0][0];
  Eigen::Matrix<double, 2, 6> region;
  region.row(0) = k.fu * (L_m.row(1) - xg * L_m.row(0)) / m.m[0][0];
  region.row(1) = k.fv * (L_m.row(2) - yg * L_m.row(0)) / m.m[0][0];
  const BlobImageFeature& f = at_rest.blobs[0].image[kLeft];
  const Eigen::Matrix<double, 2, 6> point = PointInteraction(Eigen::Vector2d(f.u, f.v), Z, k);
  // the rotations' columns: dv/dω_x and du/dω_y, measured by central differences
  const double h = 0.01;
  const Eigen::Isometry3d X = view.X_WE_goal;
  auto centroid = [&](const Vector6d& xi) {
    const BlobImageFeature g = view.Observe(X * SE3Exp(xi), 1).blobs[0].image[kLeft];
    return Eigen::Vector2d(g.u, g.v);
  };
  const double dv_dwx = (centroid(Vector6d::Unit(3) * h) - centroid(-Vector6d::Unit(3) * h)).y() / (2 * h);
  const double du_dwy = (centroid(Vector6d::Unit(4) * h) - centroid(-Vector6d::Unit(4) * h)).x() / (2 * h);
  EXPECT_NEAR(dv_dwx / region(1, 3), 1, 0.01);
  EXPECT_NEAR(du_dwy / region(0, 4), 1, 0.01);
  // measured: 1.003 and 1.001 of the region model; 1.042 and 1.040 of the point model,
  // whose columns lack 4 n02 (v) and 4 n20 (u), with y_g = 0.20 and n02 = 0.00996
  EXPECT_GT(dv_dwx / point(1, 3), 1.03);
  EXPECT_GT(du_dwy / point(0, 4), 1.03);
}

// the free camera's default start (0.22 m and 52° from the goal: ViSP's four-point
// tutorial, scaled), the 0.25 m irregular dots; held 300 cycles, so that the pose, not
// the dots' 0.5 px test, says where the law settles
Json FromTheDefaultStart(const std::string& law, const std::string& moments) {
  return {{"scenario", "free_camera"},
          {"controller", {{"name", law}, {"moments", moments}}},
          {"episode", {{"timeout_s", 30}, {"converged_cycles", 300}}},
          {"scenario_params", {{"target", {{"layout", "irregular"}, {"side_m", 0.25}, {"radius_m", 0.03}}}}}};
}

TEST(MomentsIbvsRenderedTest, ConvergesFromTheFreeCamerasDefaultStart) {
  // measured (320×240): points 1.10 mm, 0.122°; regions 2.07 mm, 0.23° (where the
  // regions' moments of 9 px discs stop resolving the pose), in 350–360 cycles with the hold
  const double position_mm[2] = {1.5, 2.5}, rotation_deg[2] = {0.15, 0.3};
  int kind = 0;
  for (const char* moments : {"points", "regions"}) {
    const EpisodeRecord r =
        RunEpisode(EpisodeConfigFromJson(FromTheDefaultStart("moments_ibvs", moments)), &testing::SharedRenderer());
    ASSERT_EQ(r.metrics.reason, "converged") << moments << ": " << r.metrics.reason_detail;
    EXPECT_LT(r.metrics.values.at("final_position_error_mm"), position_mm[kind]) << moments;
    EXPECT_LT(r.metrics.values.at("final_rotation_error_deg"), rotation_deg[kind]) << moments;
    EXPECT_EQ(r.metrics.values.at("pose_success_loose"), 1) << moments;
    ++kind;
  }
}

TEST(MomentsIbvsRenderedTest, TheWrongSignDoesNotConverge) {
  const EpisodeRecord r = RunEpisode(EpisodeConfigFromJson(FromTheDefaultStart("test_moments_ibvs_wrong_sign", "points")),
                                     &testing::SharedRenderer());
  testing::ExpectDrivenAway(r);
}

}  // namespace
}  // namespace servobench
