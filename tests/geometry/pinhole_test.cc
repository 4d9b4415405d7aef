#include "geometry/pinhole.h"

#include <cmath>

#include <gtest/gtest.h>

namespace servobench {
namespace {

TEST(PinholeTest, FocalLengthFromVerticalFieldOfView) {
  const PinholeIntrinsics k = PinholeIntrinsics::FromFovy(90, 640, 480);
  EXPECT_NEAR(k.fv, 240.0, 1e-9);  // tan(45°) = 1
  EXPECT_EQ(k.fu, k.fv);
  EXPECT_DOUBLE_EQ(k.u0, 319.5);
  EXPECT_DOUBLE_EQ(k.v0, 239.5);
  EXPECT_NEAR(k.FovyDeg(), 90, 1e-9);
}

TEST(PinholeTest, ProjectBackprojectRoundTrip) {
  const PinholeIntrinsics k = PinholeIntrinsics::FromFovy(45, 320, 240);
  const Eigen::Vector3d p(0.05, -0.03, 0.4);
  const Eigen::Vector3d back = k.Backproject(k.Project(p), p.z());
  EXPECT_NEAR((back - p).norm(), 0, 1e-12);
}

TEST(PinholeTest, TopEdgeOfTheFieldOfViewIsTheTopEdgeOfTheImage) {
  const PinholeIntrinsics k = PinholeIntrinsics::FromFovy(60, 320, 240);
  const double z = 2;
  const Eigen::Vector3d top(0, -z * std::tan(30 * M_PI / 180), z);  // y down
  EXPECT_NEAR(k.Project(top).y(), k.v0 - 120, 1e-9);
}

TEST(PinholeTest, RejectsNonsense) {
  EXPECT_THROW(PinholeIntrinsics::FromFovy(0, 320, 240), std::invalid_argument);
  EXPECT_THROW(PinholeIntrinsics::FromFovy(45, 0, 240), std::invalid_argument);
}

}  // namespace
}  // namespace servobench
