// Stereo geometry against constructions with known answers.

#include "perception/stereo.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "geometry/spatial.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

TEST(StereoTest, TriangulationMatchesDisparityDepthOnAParallelRig) {
  const PinholeIntrinsics k = PinholeIntrinsics::FromFovy(45, 320, 240);
  Eigen::Isometry3d X_LR = Eigen::Isometry3d::Identity();
  X_LR.translation() = Eigen::Vector3d(0.1, 0, 0);
  const Eigen::Vector3d p_L(0.03, -0.02, 0.42);
  const Eigen::Vector2d uv_l = k.Project(p_L), uv_r = k.Project(X_LR.inverse() * p_L);
  EXPECT_NEAR(DepthFromDisparity(0.1, k.fu, uv_l.x(), uv_r.x()), 0.42, 1e-12);
  EXPECT_MATRIX_NEAR(TriangulateMidpoint(k, k, X_LR, uv_l, uv_r), p_L, 1e-12);
}

TEST(StereoTest, TriangulationRecoversPointsForVergedCameras) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-0.1, 0.1), z(0.6, 1.2);
  const PinholeIntrinsics ka = PinholeIntrinsics::FromFovy(40, 320, 240);
  const PinholeIntrinsics kb = PinholeIntrinsics::FromFovy(30, 640, 480);
  Eigen::Isometry3d X_AB = Eigen::Isometry3d::Identity();
  X_AB.translation() = Eigen::Vector3d(0.16, 0.01, -0.005);
  X_AB.linear() = Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p_A(u(rng), u(rng), z(rng));
    EXPECT_MATRIX_NEAR(TriangulateMidpoint(ka, kb, X_AB, ka.Project(p_A), kb.Project(X_AB.inverse() * p_A)),
                       p_A, 1e-9);
  }
}

// two cameras look at a 3D line: the interpretation planes contain it, and their
// intersection gives back its direction
TEST(StereoTest, InterpretationPlanesContainTheLineAndMeetAlongIt) {
  PinholeIntrinsics k = PinholeIntrinsics::FromFovy(45, 320, 240);
  k.fu *= 1.05;   // non-square pixels too
  Eigen::Isometry3d X_LR = Eigen::Isometry3d::Identity();
  X_LR.translation() = Eigen::Vector3d(0.12, 0, 0.01);
  X_LR.linear() = Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d p_L(0.02, 0.01, 0.5), d_L = Eigen::Vector3d(0.3, 0.9, 0.2).normalized();
  auto plane = [&](const Eigen::Isometry3d& X_CL) {
    const Eigen::Vector2d a = k.Project(X_CL * p_L), b = k.Project(X_CL * (p_L + 0.01 * d_L));
    const Eigen::Vector2d dir = b - a;
    return k.InterpretationPlaneNormal(a, std::atan2(-dir.x(), dir.y()));
  };
  const Eigen::Vector3d n_L = plane(Eigen::Isometry3d::Identity());
  const Eigen::Vector3d n_R = plane(X_LR.inverse());
  for (double t : {-0.1, 0.0, 0.2}) {
    EXPECT_NEAR(n_L.dot(p_L + t * d_L), 0, 1e-12);
    EXPECT_NEAR(n_R.dot(X_LR.inverse() * (p_L + t * d_L)), 0, 1e-12);
  }
  const Eigen::Vector3d d = LineDirectionFromPlanes(n_L, X_LR.linear() * n_R);
  EXPECT_NEAR(std::abs(d.dot(d_L)), 1, 1e-12);
  // the same line from the two planes as offset planes in L's frame
  const Eigen::Vector3d m = X_LR.linear() * n_R;
  const Line3 line = IntersectPlanes(n_L, 0, m, -m.dot(X_LR.translation()));
  EXPECT_NEAR(std::abs(line.direction.dot(d_L)), 1, 1e-12);
  EXPECT_NEAR((line.point - p_L).cross(d_L).norm(), 0, 1e-12);
}

TEST(StereoTest, ParallelPlanesAreRefused) {
  EXPECT_THROW(IntersectPlanes({0, 0, 1}, 0, {0, 0, 2}, 1), std::domain_error);
}

}  // namespace
}  // namespace servobench
