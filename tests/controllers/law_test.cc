// The law T = −Λ L⁺ (s − s*) / Δt, closed around an ideal kinematic loop: features from
// exact projections, the end effector moved by exactly the commanded twist each cycle.

#include <cmath>

#include <gtest/gtest.h>

#include "controllers/blob2d.h"
#include "controllers/registry.h"
#include "tests/controllers/ideal_stereo.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::Observe;
using testing::Segment;

StereoCalibration Rig() {
  StereoCalibration cal;
  for (int c = 0; c < 2; ++c) {
    cal.camera[c].intrinsics = PinholeIntrinsics::FromFovy(45, 320, 240);
    cal.camera[c].X_EC.translation() = Eigen::Vector3d(c == kLeft ? -0.05 : 0.05, 0, 0);
  }
  return cal;
}


// two handles of a pliers-like target 0.3 m in front of the goal pose
const std::vector<Segment> kTarget = {
    {{-0.02, 0.03, 0.3}, Eigen::Vector3d(-0.26, 0.97, 0).normalized()},
    {{0.02, 0.03, 0.3}, Eigen::Vector3d(0.26, 0.97, 0).normalized()}};

class LawTest : public ::testing::TestWithParam<const char*> {};

TEST_P(LawTest, ConvergesFrom45DegreesAndFirstStepsShrinkTheErrorByTheGain) {
  const StereoCalibration cal = Rig();
  ControllerConfig config;
  config.name = GetParam();
  config.gains = Vector6d::Constant(0.1);
  const std::unique_ptr<Controller> controller = Controllers().Create(config);
  const StereoBlobObservation desired = Observe(kTarget, Eigen::Isometry3d::Identity(), cal);
  // start: 45° about an axis near the optical axis, through the target, and 5 cm back
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
  X_WE.translate(Eigen::Vector3d(0, 0.03, 0.3));
  X_WE.rotate(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d(0.2, -0.1, 1).normalized()));
  X_WE.translate(Eigen::Vector3d(0, -0.03, -0.35));
  double previous = INFINITY;
  for (int k = 0; k < 300; ++k) {
    const ControlStep step = controller->Compute(Observe(kTarget, X_WE, cal), desired, cal);
    const double error = step.error.norm();
    if (k > 0 && k < 5) {
      // near-exponential decrease: e_{k+1} ≈ (1 − λ) e_k in the first cycles
      EXPECT_NEAR(error / previous, 0.9, 0.03) << "cycle " << k;
    }
    previous = error;
    X_WE = X_WE * SE3Exp(step.twist_E * config.control_period_s);
  }
  EXPECT_LT(previous, 1e-6);
  EXPECT_LT((X_WE.translation()).norm(), 1e-6);                  // back at the goal
  EXPECT_LT(RotationLog(X_WE.linear()).norm(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Blob, LawTest, ::testing::Values("blob2d", "blob3d"));

TEST(LawTest, InteractionChoicesAllConverge) {
  const StereoCalibration cal = Rig();
  for (const char* at : {"current", "desired", "mean"}) {
    ControllerConfig config;
    config.name = "blob2d";
    config.interaction = ParseInteractionAt(at);
    const std::unique_ptr<Controller> controller = Controllers().Create(config);
    const StereoBlobObservation desired = Observe(kTarget, Eigen::Isometry3d::Identity(), cal);
    Eigen::Isometry3d X_WE = SE3Exp((Vector6d() << 0.02, -0.01, -0.03, 0.05, 0.05, 0.3).finished());
    for (int k = 0; k < 400; ++k) {
      X_WE = X_WE * SE3Exp(controller->Compute(Observe(kTarget, X_WE, cal), desired, cal).twist_E *
                           config.control_period_s);
    }
    EXPECT_LT(SE3Log(X_WE).norm(), 1e-5) << at;
  }
}

TEST(LawTest, RejectsBadConfigurationsAndNames) {
  ControllerConfig config;
  config.name = "blob2d";
  config.gains[3] = -0.1;
  EXPECT_THROW(Controllers().Create(config), std::invalid_argument);
  config.gains[3] = 0.1;
  config.name = "blob9d";
  try {
    Controllers().Create(config);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("blob2d, blob3d"), std::string::npos);
  }
  EXPECT_THROW(ParseInteractionAt("median"), std::invalid_argument);
}

}  // namespace
}  // namespace servobench
