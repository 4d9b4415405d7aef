// The DLT recovers known projection matrices, with and without image noise.

#include "perception/dlt.h"

#include <random>

#include <gtest/gtest.h>

#include "geometry/pinhole.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

Matrix34d KnownCamera() {
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1, -0.3).normalized()).toRotationMatrix();
  Eigen::Matrix<double, 3, 4> Rt;
  Rt << R, Eigen::Vector3d(0.1, -0.05, 1.2);
  PinholeIntrinsics k = PinholeIntrinsics::FromFovy(40, 640, 480);
  k.fu *= 1.02;   // not square, off centre: nothing the DLT may assume
  k.u0 += 7;
  return k.K() * Rt;
}

std::vector<Eigen::Vector3d> Workspace(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  std::vector<Eigen::Vector3d> P;
  for (int i = 0; i < n; ++i) P.emplace_back(u(rng), u(rng), u(rng));
  return P;
}

Matrix34d Normalized(Matrix34d M) {
  M /= M.row(2).head<3>().norm();
  return M;
}

TEST(DltTest, RecoversAKnownMatrixExactlyWithoutNoise) {
  std::mt19937 rng(1);
  const Matrix34d M = KnownCamera();
  const std::vector<Eigen::Vector3d> P = Workspace(rng, 12);
  std::vector<Eigen::Vector2d> p;
  for (const auto& X : P) p.push_back(ProjectWithMatrix(M, X));
  const ProjectionEstimate e = EstimateProjectionMatrix(P, p);
  EXPECT_MATRIX_NEAR(e.M, Normalized(M), 1e-8 * Normalized(M).cwiseAbs().maxCoeff());
  EXPECT_LT(e.rms_reprojection_px, 1e-8);
}

TEST(DltTest, WithHalfAPixelOfNoiseItPredictsNewPointsToAboutAPixel) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.5);
  const Matrix34d M = KnownCamera();
  const std::vector<Eigen::Vector3d> P = Workspace(rng, 40);
  std::vector<Eigen::Vector2d> p;
  for (const auto& X : P) p.push_back(ProjectWithMatrix(M, X) + Eigen::Vector2d(noise(rng), noise(rng)));
  const ProjectionEstimate e = EstimateProjectionMatrix(P, p);
  EXPECT_GT(e.rms_reprojection_px, 0.3);    // the noise is there …
  EXPECT_LT(e.rms_reprojection_px, 0.8);    // … and nothing worse
  for (const auto& X : Workspace(rng, 20)) {
    EXPECT_LT((ProjectWithMatrix(e.M, X) - ProjectWithMatrix(M, X)).norm(), 1.0);
  }
}

TEST(DltTest, RefusesTooFewOrCoplanarPoints) {
  const Matrix34d M = KnownCamera();
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 5; ++i) {
    P.emplace_back(0.1 * i, 0.05 * i * i, 0.02);
    p.push_back(ProjectWithMatrix(M, P.back()));
  }
  EXPECT_THROW(EstimateProjectionMatrix(P, p), std::invalid_argument);
  for (int i = 0; i < 10; ++i) {   // a plane z = 0
    P.emplace_back(0.03 * i - 0.1, 0.1 * std::sin(i), 0);
    p.push_back(ProjectWithMatrix(M, P.back()));
  }
  P.erase(P.begin(), P.begin() + 5);
  p.erase(p.begin(), p.begin() + 5);
  EXPECT_THROW(EstimateProjectionMatrix(P, p), std::domain_error);
}

}  // namespace
}  // namespace servobench
