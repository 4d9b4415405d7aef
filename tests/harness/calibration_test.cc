// True calibration from the model; believed calibration from seeded noise.

#include "harness/calibration.h"

#include <gtest/gtest.h>

#include "config/config_error.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

StereoCalibration Truth() {
  std::unique_ptr<World> world = World::Load(ModelPath(FindScene("pliers")));
  world->ResetToKeyframe("home");
  return TrueCalibration(*world, FindRig(FindScene("pliers"), "eye_in_hand"), "eye_in_hand_E", 320, 240);
}

TEST(CalibrationTest, TrueRigIsTheModelledOne) {
  const StereoCalibration t = Truth();
  EXPECT_NEAR(t.baseline(), 0.10, 1e-12);
  EXPECT_MATRIX_NEAR(t.camera[kLeft].X_EC.translation(), Eigen::Vector3d(-0.05, 0, 0), 1e-12);
  EXPECT_MATRIX_NEAR(t.camera[kRight].X_EC.linear(), Eigen::Matrix3d::Identity(), 1e-12);
}

TEST(CalibrationTest, ExactIsTruthAndNoiseIsSeededAndOfTheRightSize) {
  const StereoCalibration t = Truth();
  const StereoCalibration exact = PerturbCalibration(t, CalibrationPreset("exact"), 7);
  EXPECT_EQ(exact.camera[kLeft].intrinsics.fu, t.camera[kLeft].intrinsics.fu);
  EXPECT_MATRIX_NEAR(exact.camera[kRight].X_EC.matrix(), t.camera[kRight].X_EC.matrix(), 0);

  CalibrationNoise noise;
  noise.focal_rel = 0.05;
  const StereoCalibration a = PerturbCalibration(t, noise, 3), b = PerturbCalibration(t, noise, 3);
  const StereoCalibration c = PerturbCalibration(t, noise, 4);
  EXPECT_EQ(a.camera[kLeft].intrinsics.fu, b.camera[kLeft].intrinsics.fu);
  EXPECT_NE(a.camera[kLeft].intrinsics.fu, c.camera[kLeft].intrinsics.fu);
  // over many seeds the relative focal error has the requested spread
  double sum2 = 0;
  const int n = 2000;
  for (int s = 0; s < n; ++s) {
    const double r = PerturbCalibration(t, noise, s).camera[kLeft].intrinsics.fu / t.camera[kLeft].intrinsics.fu - 1;
    sum2 += r * r;
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.05, 0.003);
}

TEST(CalibrationTest, RigErrorMovesBothCamerasAlikeAndKeepsTheStereoGeometry) {
  const StereoCalibration t = Truth();
  CalibrationNoise noise;
  noise.rig_rotation_deg = 2;
  noise.rig_translation_mm = 5;
  const StereoCalibration p = PerturbCalibration(t, noise, 9);
  const Eigen::Isometry3d X_LR_true = t.camera[kLeft].X_EC.inverse() * t.camera[kRight].X_EC;
  const Eigen::Isometry3d X_LR = p.camera[kLeft].X_EC.inverse() * p.camera[kRight].X_EC;
  EXPECT_MATRIX_NEAR(X_LR.matrix(), X_LR_true.matrix(), 1e-12);
  EXPECT_GT((p.camera[kLeft].X_EC.translation() - t.camera[kLeft].X_EC.translation()).norm(), 1e-4);
}

TEST(CalibrationTest, ParsesPresetsAndFieldsAndRejectsTheRest) {
  const CalibrationNoise n = ParseCalibrationNoise("coarse,rig_rotation_deg=0.5");
  EXPECT_EQ(n.focal_rel, CalibrationPreset("coarse").focal_rel);
  EXPECT_EQ(n.rig_rotation_deg, 0.5);
  EXPECT_EQ(ParseCalibrationNoise("principal_px=3").principal_px, 3);
  EXPECT_THROW(ParseCalibrationNoise("sloppy"), ConfigError);
  EXPECT_THROW(ParseCalibrationNoise("focal=0.1"), ConfigError);
  EXPECT_THROW(ParseCalibrationNoise("focal_rel=abc"), ConfigError);
  EXPECT_THROW(ParseCalibrationNoise("focal_rel=-1"), ConfigError);
  EXPECT_THROW(ParseCalibrationNoise("focal_rel=0.1,coarse"), ConfigError);
}

}  // namespace
}  // namespace servobench
