// The law T = −Λ L⁺ (s − s*) / Δt, closed around an ideal kinematic loop: features from
// exact projections, the end effector moved by exactly the commanded twist each cycle.

#include <cmath>
#include <random>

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
  const std::unique_ptr<Controller> controller = MakeController(GetParam(), {{"gains", std::vector<double>(6, 0.1)}});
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
    X_WE = X_WE * SE3Exp(step.twist_E * controller->control_period_s());
  }
  EXPECT_LT(previous, 1e-6);
  EXPECT_LT((X_WE.translation()).norm(), 1e-6);                  // back at the goal
  EXPECT_LT(RotationLog(X_WE.linear()).norm(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Blob, LawTest, ::testing::Values("blob2d", "blob3d"));

TEST(LawTest, InteractionChoicesAllConverge) {
  const StereoCalibration cal = Rig();
  for (const char* at : {"current", "desired", "mean"}) {
    const std::unique_ptr<Controller> controller = MakeController("blob2d", {{"interaction", at}});
    const StereoBlobObservation desired = Observe(kTarget, Eigen::Isometry3d::Identity(), cal);
    Eigen::Isometry3d X_WE = SE3Exp((Vector6d() << 0.02, -0.01, -0.03, 0.05, 0.05, 0.3).finished());
    for (int k = 0; k < 400; ++k) {
      X_WE = X_WE * SE3Exp(controller->Compute(Observe(kTarget, X_WE, cal), desired, cal).twist_E *
                           controller->control_period_s());
    }
    EXPECT_LT(SE3Log(X_WE).norm(), 1e-5) << at;
  }
}

TEST(LawTest, RejectsBadConfigurationsAndNames) {
  try {
    MakeController("blob2d", {{"gains", {0.1, 0.1, 0.1, -0.1, 0.1, 0.1}}});
    FAIL() << "a negative gain was taken";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("$.gains[3]: -0.1 is out of range (0, 2)"), std::string::npos) << e.what();
  }
  try {
    MakeController("blob9d");
    FAIL() << "an unknown law was made";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("blob2d, blob3d"), std::string::npos) << e.what();
  }
  // blob3d has no angle unit: its description refuses the key
  try {
    MakeController("blob3d", {{"angle_unit", "rad"}});
    FAIL() << "blob3d took blob2d's parameter";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("$.angle_unit: unknown key"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeController("blob2d", {{"angle_unit", "grad"}}), ConfigError);
  EXPECT_THROW(ParseInteractionAt("median"), ConfigError);
}

// L⁺ inverts exactly the singular values the reported rank counts: for an L whose
// smallest singular value is 1e-8 of the largest (below the cut-off), the twist has no
// component along that direction instead of one 1e8 times too large
TEST(LawTest, PseudoInverseUsesTheReportedRankCutOff) {
  Eigen::MatrixXd U = Eigen::MatrixXd::Identity(12, 6), V = Eigen::MatrixXd::Identity(6, 6);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixXd A(12, 6), B(6, 6);
  for (int i = 0; i < A.size(); ++i) A(i) = n(rng);
  for (int i = 0; i < B.size(); ++i) B(i) = n(rng);
  U = A.householderQr().householderQ() * Eigen::MatrixXd::Identity(12, 6);
  V = B.householderQr().householderQ();
  Eigen::VectorXd sigma(6);
  sigma << 10, 5, 3, 2, 1, 1e-7;   // σmin / σmax = 1e-8
  const Eigen::MatrixXd L = U * sigma.asDiagonal() * V.transpose();
  int rank;
  double condition;
  RankAndCondition(L, &rank, &condition);
  EXPECT_EQ(rank, 5);
  const Eigen::MatrixXd L_pinv = TruncatedPseudoInverse(L);
  // an error along the weak direction's image gets no motion; the others are inverted
  const Eigen::VectorXd weak = U.col(5), strong = U.col(0);
  EXPECT_LT((L_pinv * weak).norm(), 1e-6);
  EXPECT_NEAR((L_pinv * strong - V.col(0) / 10).norm(), 0, 1e-9);
  // the identities of a pseudo-inverse of the rank-5 part
  const Eigen::MatrixXd L5 = L - U.col(5) * sigma[5] * V.col(5).transpose();
  EXPECT_LT((L5 * L_pinv * L5 - L5).norm(), 1e-9);
  EXPECT_LT((L_pinv * L5 * L_pinv - L_pinv).norm(), 1e-9);
}

}  // namespace
}  // namespace servobench
