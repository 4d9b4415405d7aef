#pragma once
// A stereo rig's calibration as the laws and perception believe it: each camera's
// intrinsics and its pose in the end effector E.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/pinhole.h"

namespace servobench {

enum Camera { kLeft = 0, kRight = 1 };

struct CameraCalibration {
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d X_EC = Eigen::Isometry3d::Identity();   // camera C in end-effector E
};

struct StereoCalibration {
  CameraCalibration camera[2];   // kLeft, kRight
  /// The distance between the optical centres.
  double baseline() const {
    return (camera[kLeft].X_EC.translation() - camera[kRight].X_EC.translation()).norm();
  }
};

}  // namespace servobench
