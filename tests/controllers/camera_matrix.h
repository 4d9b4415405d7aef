#pragma once
// A synthetic camera's projection matrix for the projection-servo tests.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/pinhole.h"
#include "controllers/projection_servo.h"

namespace servobench::testing {

/// M = K [R | t] of a 640x480 camera at eye looking at target, image x horizontal.
inline Matrix34d CameraMatrix(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                              double fovy_deg = 40) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_WC;
  R_WC << x, y, z;
  Eigen::Matrix<double, 3, 4> Rt;
  Rt << R_WC.transpose(), -R_WC.transpose() * eye;
  return PinholeIntrinsics::FromFovy(fovy_deg, 640, 480).K() * Rt;
}

}  // namespace servobench::testing
