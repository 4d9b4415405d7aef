// The stereo head: joints move the cameras as a pan-tilt-vergence head should, and zoom
// changes the focal length by its factor.

#include <cmath>

#include <gtest/gtest.h>

#include "harness/errors.h"
#include "harness/head.h"
#include "harness/world.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

std::unique_ptr<World> HeadWorld() {
  std::unique_ptr<World> world =
      World::Load(testing::ModelsDir() + "/scenes/peg_in_hole/scene.xml");
  world->ResetToKeyframe("home");
  return world;
}

Eigen::Vector3d OpticalAxis(const CameraModel& c) { return c.X_WC.linear().col(2); }

TEST(HeadTest, PanTurnsBothOpticalAxesAboutTheVertical) {
  std::unique_ptr<World> world = HeadWorld();
  StereoHead head(*world);
  head.Set({});
  const Eigen::Vector3d a0 = OpticalAxis(head.LeftCamera(320, 240));
  head.SetPan(0.3);
  const Eigen::Vector3d a1 = OpticalAxis(head.LeftCamera(320, 240));
  EXPECT_NEAR(a1.z(), a0.z(), 1e-9);  // pan keeps elevation
  const double turned = std::atan2(a0.x() * a1.y() - a0.y() * a1.x(), a0.head<2>().dot(a1.head<2>()));
  EXPECT_NEAR(turned, 0.3, 1e-9);
}

TEST(HeadTest, TiltLooksDown) {
  std::unique_ptr<World> world = HeadWorld();
  StereoHead head(*world);
  head.Set({});
  EXPECT_NEAR(OpticalAxis(head.LeftCamera(320, 240)).z(), 0, 1e-9);
  head.SetTilt(0.5);
  EXPECT_NEAR(OpticalAxis(head.LeftCamera(320, 240)).z(), -std::sin(0.5), 1e-9);
}

// symmetric vergence: the optical axes meet in the head's mid-plane at the distance
// (b/2) / tan(vergence) in front of the baseline
TEST(HeadTest, SymmetricVergenceFixatesOnTheMidPlane) {
  std::unique_ptr<World> world = HeadWorld();
  StereoHead head(*world);
  head.Set({});
  const double verge = 0.1;
  head.SetVergence(verge);
  const CameraModel l = head.LeftCamera(320, 240), r = head.RightCamera(320, 240);
  // closest points of the two optical axes
  const Eigen::Vector3d pl = l.X_WC.translation(), pr = r.X_WC.translation();
  const Eigen::Vector3d dl = OpticalAxis(l), dr = OpticalAxis(r);
  const Eigen::Vector3d w = pl - pr;
  const double a = dl.dot(dl), b = dl.dot(dr), c = dr.dot(dr), d = dl.dot(w), e = dr.dot(w);
  const double sl = (b * e - c * d) / (a * c - b * b), sr = (a * e - b * d) / (a * c - b * b);
  const Eigen::Vector3d ql = pl + sl * dl, qr = pr + sr * dr;
  EXPECT_LT((ql - qr).norm(), 1e-9);   // the axes intersect
  EXPECT_NEAR(sl, sr, 1e-9);          // at the same range from each camera
  EXPECT_GT(sl, 0);
  // vergence rotates each eye about a joint 0.026 m behind its optical centre
  const double half_baseline = 0.08 - 0.026 * std::sin(verge);
  EXPECT_NEAR(sl * std::sin(verge), half_baseline, 1e-6);
}

TEST(HeadTest, ZoomScalesTheFocalLength) {
  std::unique_ptr<World> world = HeadWorld();
  StereoHead head(*world);
  const double f1 = head.LeftCamera(320, 240).intrinsics.fv;
  head.SetZoom(2.5);
  EXPECT_NEAR(head.LeftCamera(320, 240).intrinsics.fv, 2.5 * f1, 1e-9);
  EXPECT_NEAR(head.RightCamera(320, 240).intrinsics.fv, 2.5 * f1, 1e-9);
  EXPECT_NEAR(head.state().zoom, 2.5, 1e-12);
}

TEST(HeadTest, RejectsOutOfRangeSettings) {
  std::unique_ptr<World> world = HeadWorld();
  StereoHead head(*world);
  EXPECT_THROW(head.SetTilt(2.0), UsageError);
  EXPECT_THROW(head.SetZoom(10), UsageError);
}

}  // namespace
}  // namespace servobench
