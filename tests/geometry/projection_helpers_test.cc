// The geometry helpers the scenarios share, against independent truth: Rodrigues'
// formula written out, round trips, and a camera built from its centre.

#include <cmath>

#include <gtest/gtest.h>

#include "geometry/projection.h"
#include "geometry/spatial.h"

namespace servobench {
namespace {

TEST(GeometryHelpersTest, So3ExpIsRodriguesAndInvertsRotationLog) {
  const Eigen::Vector3d r(0.3, -0.5, 1.1);
  const double theta = r.norm();
  const Eigen::Matrix3d K = Skew(r / theta);
  const Eigen::Matrix3d rodrigues = Eigen::Matrix3d::Identity() + std::sin(theta) * K + (1 - std::cos(theta)) * K * K;
  EXPECT_LT((SO3Exp(r) - rodrigues).norm(), 1e-12);
  EXPECT_LT((RotationLog(SO3Exp(r)) - r).norm(), 1e-12);
  EXPECT_EQ((SO3Exp(Eigen::Vector3d::Zero()) - Eigen::Matrix3d::Identity()).norm(), 0);
  // SE(3)'s rotation part is SO(3)'s exponential
  Vector6d xi;
  xi << 0.1, 0.2, 0.3, r;
  EXPECT_LT((SE3Exp(xi).linear() - SO3Exp(r)).norm(), 1e-15);
}

TEST(GeometryHelpersTest, AnglesBetweenLinesAndWrappedLineAngles) {
  EXPECT_NEAR(AngleBetweenLinesDeg({1, 0, 0}, {1, 1, 0}), 45, 1e-12);
  EXPECT_NEAR(AngleBetweenLinesDeg({1, 0, 0}, {-1, 1, 0}), 45, 1e-12);   // undirected
  EXPECT_NEAR(AngleBetweenLinesDeg({0, 0, 2}, {0, 0, -3}), 0, 1e-12);
  EXPECT_NEAR(AngleBetweenLinesDeg({0, 1, 0}, {0, 0, 1}), 90, 1e-12);
  EXPECT_NEAR(WrapLineAngleDeg(170), -10, 1e-12);
  EXPECT_NEAR(WrapLineAngleDeg(-100), 80, 1e-12);
  EXPECT_NEAR(WrapLineAngleDeg(45), 45, 1e-12);
}

TEST(GeometryHelpersTest, TheCameraCentreOfMIsWhereTheCameraWasPut) {
  Eigen::Matrix3d K;
  K << 800, 0, 320, 0, 780, 240, 0, 0, 1;
  const Eigen::Matrix3d R = SO3Exp(Eigen::Vector3d(0.2, -0.4, 0.1));
  const Eigen::Vector3d C(0.5, -0.2, 1.3);
  Matrix34d M;
  M << K * R, -K * R * C;   // M = K [R | −R C]
  M *= 3.7;                 // M is defined up to scale
  EXPECT_LT((CameraCentre(M) - C).norm(), 1e-9);
  Matrix34d at_infinity = M;
  at_infinity.col(3).setZero();
  at_infinity.row(2).setZero();
  at_infinity.row(2) << 0, 0, 0, 1;
  EXPECT_THROW(CameraCentre(at_infinity), std::domain_error);
}

}  // namespace
}  // namespace servobench
