// The blob interaction matrices against independent truth: finite differences of the
// projected features under small end-effector twists, for random scenes and rigs (verged
// and with Fu ≠ Fv), the paper's special case on a parallel rig, and the ranks.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "controllers/blob2d.h"
#include "controllers/blob3d.h"
#include "controllers/registry.h"
#include "tests/controllers/ideal_stereo.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::Observe;
using testing::Segment;

StereoCalibration ParallelRig(double baseline, double fu, double fv) {
  StereoCalibration cal;
  for (int c = 0; c < 2; ++c) {
    PinholeIntrinsics& k = cal.camera[c].intrinsics;
    k.width = 320;
    k.height = 240;
    k.fu = fu;
    k.fv = fv;
    k.u0 = 159.5;
    k.v0 = 119.5;
    cal.camera[c].X_EC.translation() = Eigen::Vector3d((c == kLeft ? -0.5 : 0.5) * baseline, 0, 0);
  }
  return cal;
}

// verged cameras, each turned inward about its y axis, like the stereo head
StereoCalibration VergedRig(double baseline, double verge_rad, double fu, double fv) {
  StereoCalibration cal = ParallelRig(baseline, fu, fv);
  cal.camera[kLeft].X_EC.linear() = Eigen::AngleAxisd(verge_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  cal.camera[kRight].X_EC.linear() = Eigen::AngleAxisd(-verge_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return cal;
}

std::vector<Segment> RandomSegments(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> lateral(-0.08, 0.08), depth(0.3, 0.6), unit(-1, 1);
  std::vector<Segment> out;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d(unit(rng), unit(rng), 0.4 * unit(rng));
    out.push_back({Eigen::Vector3d(lateral(rng), lateral(rng), depth(rng)), d.normalized()});
  }
  return out;
}

Eigen::MatrixXd FiniteDifferenceJacobian(const Controller& controller,
                                         const std::vector<Segment>& segments,
                                         const Eigen::Isometry3d& X_WE, const StereoCalibration& cal) {
  const double h = 1e-6;
  Eigen::MatrixXd J(controller.Features(Observe(segments, X_WE, cal)).size(), 6);
  for (int k = 0; k < 6; ++k) {
    const Vector6d xi = Vector6d::Unit(k) * h;
    const Eigen::VectorXd plus = controller.Features(Observe(segments, X_WE * SE3Exp(xi), cal));
    const Eigen::VectorXd minus = controller.Features(Observe(segments, X_WE * SE3Exp(-xi), cal));
    J.col(k) = controller.Error(plus, minus) / (2 * h);
  }
  return J;
}

class InteractionTest : public ::testing::TestWithParam<const char*> {};

TEST_P(InteractionTest, EqualsFiniteDifferencesOnRandomScenesAndRigs) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> verge(0.0, 0.3), focal(250, 600);
  for (const char* unit : {"deg", "rad"}) {
  const std::unique_ptr<Controller> controller =
      MakeController(GetParam(), std::string(GetParam()) == "blob2d" ? Json{{"angle_unit", unit}} : Json::object());
  for (int trial = 0; trial < 25; ++trial) {
    const double fu = focal(rng);
    const StereoCalibration cal = trial % 2 == 0
                                      ? ParallelRig(0.1, fu, fu)
                                      : VergedRig(0.16, verge(rng), fu, fu * 1.07);
    const std::vector<Segment> segments = RandomSegments(rng, 2);
    const Eigen::Isometry3d X_WE = SE3Exp((Vector6d() << 0.01, -0.02, 0.03, 0.1, -0.05, 0.2).finished() * trial * 0.1);
    std::vector<Segment> in_world;
    for (const Segment& s : segments) in_world.push_back({X_WE * s.p_W, X_WE.linear() * s.d_W});
    const Eigen::MatrixXd L = controller->InteractionMatrix(Observe(in_world, X_WE, cal), cal);
    const Eigen::MatrixXd J = FiniteDifferenceJacobian(*controller, in_world, X_WE, cal);
    const double scale = std::max(1.0, J.cwiseAbs().maxCoeff());
    EXPECT_LE((L - J).cwiseAbs().maxCoeff(), 1e-5 * scale) << unit << " trial " << trial << "\nL\n"
                                                            << L << "\nfinite differences\n" << J;
  }
  }
}

TEST_P(InteractionTest, OneBlobLeavesRankFiveTwoBlobsGiveSix) {
  std::mt19937 rng(2);
  const std::unique_ptr<Controller> controller = MakeController(GetParam());
  const StereoCalibration cal = ParallelRig(0.1, 290, 290);
  const std::vector<Segment> two = RandomSegments(rng, 2);
  const std::vector<Segment> one = {two[0]};
  int rank;
  double condition;
  RankAndCondition(controller->InteractionMatrix(Observe(one, Eigen::Isometry3d::Identity(), cal), cal),
                   &rank, &condition);
  EXPECT_EQ(rank, 5);
  EXPECT_TRUE(std::isinf(condition));
  RankAndCondition(controller->InteractionMatrix(Observe(two, Eigen::Isometry3d::Identity(), cal), cal),
                   &rank, &condition);
  EXPECT_EQ(rank, 6);
  EXPECT_TRUE(std::isfinite(condition));
}

INSTANTIATE_TEST_SUITE_P(Blob, InteractionTest, ::testing::Values("blob2d", "blob3d"));

// the paper's special case, written out from eqs. 5–12 with the erratum corrected (rows
// 1–2 are the right camera's own point rows) and ρ in normalised units as eq. 4 defines
// it: on a parallel rig with Fu = Fv the general matrix must reproduce it
TEST(Blob2dTest, ParallelRigReducesToThePapersEquation11) {
  std::mt19937 rng(4);
  const double F = 310, b = 0.1;
  const StereoCalibration cal = ParallelRig(b, F, F);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<Segment> segments = RandomSegments(rng, 1);
    const StereoBlob blob = Observe(segments, Eigen::Isometry3d::Identity(), cal).blobs[0];
    const PinholeIntrinsics& k = cal.camera[kRight].intrinsics;
    const BlobImageFeature L_f = blob.image[kLeft], R_f = blob.image[kRight];
    const double uR = R_f.u - k.u0, vR = R_f.v - k.v0;   // centred pixels, as in eq. 11
    const double Z = b * F / (L_f.u - R_f.u);
    const double xL = (L_f.u - k.u0) / F, yL = (L_f.v - k.v0) / F;
    const double xR = uR / F, yR = vR / F;
    const double rhoL = xL * std::cos(L_f.theta) + yL * std::sin(L_f.theta);   // eq. 4
    const double rhoR = xR * std::cos(R_f.theta) + yR * std::sin(R_f.theta);
    const double aL = -std::cos(L_f.theta), bL = -std::sin(L_f.theta), cL = rhoL;  // 7–9
    const double dL = -(aL * xR * Z + bL * yR * Z + cL * Z);                        // 10
    const double lambda = (aL * std::sin(R_f.theta) - bL * std::cos(R_f.theta)) / dL;  // 12
    Eigen::Matrix<double, 3, 6> paper;
    paper << -F / Z, 0, uR / Z, uR * vR / F, -(F + uR * uR / F), vR,
             0, -F / Z, vR / Z, F + vR * vR / F, -uR * vR / F, -uR,
             lambda * std::cos(R_f.theta), lambda * std::sin(R_f.theta), -lambda * rhoR,
             -rhoR * std::cos(R_f.theta), -rhoR * std::sin(R_f.theta), -1;
    const Eigen::Isometry3d X_RE = cal.camera[kRight].X_EC.inverse();
    // the rig is parallel: L's plane normal reads the same in R's frame
    const Eigen::Matrix<double, 3, 6> ours =
        OrientedBlobInteraction(R_f, k, X_RE * blob.p_E, blob.n_C[kLeft]);
    EXPECT_MATRIX_NEAR(ours, paper, 1e-7 * std::max(1.0, paper.cwiseAbs().maxCoeff()));
  }
}

}  // namespace
}  // namespace servobench
