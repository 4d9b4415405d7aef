#include "geometry/spatial.h"

#include <random>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace servobench {
namespace {

Eigen::Isometry3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng));
  return X;
}

TEST(SpatialTest, SkewIsTheCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
  EXPECT_MATRIX_NEAR(Skew(a) * b, a.cross(b), 1e-15);
}

TEST(SpatialTest, ExpAndLogAreInverse) {
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Isometry3d X = RandomPose(rng);
    EXPECT_MATRIX_NEAR(SE3Exp(SE3Log(X)).matrix(), X.matrix(), 1e-9);
  }
}

// a twist re-expressed by TwistTransform must predict how a rigidly attached frame moves:
// compare against finite differences of the poses themselves
TEST(SpatialTest, TwistTransformMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Isometry3d X_WE = RandomPose(rng);
    const Eigen::Isometry3d X_EC = RandomPose(rng);
    Vector6d V_E;
    V_E << 0.3, -0.2, 0.5, 0.4, 0.1, -0.6;
    const double h = 1e-6;
    const Eigen::Isometry3d X_WC0 = X_WE * X_EC;
    const Eigen::Isometry3d X_WC1 = X_WE * SE3Exp(V_E * h) * X_EC;
    const Vector6d V_C_numeric = BodyTwistBetween(X_WC0, X_WC1, h);
    const Vector6d V_C = TwistTransform(X_EC.inverse()) * V_E;
    EXPECT_MATRIX_NEAR(V_C, V_C_numeric, 1e-5);
  }
}

TEST(SpatialTest, RotationLogOfKnownRotation) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -2).normalized();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, axis).toRotationMatrix();
  EXPECT_MATRIX_NEAR(RotationLog(R), axis * 0.7, 1e-12);
}

}  // namespace
}  // namespace servobench
