#pragma once
// Camera models read from the simulation: intrinsics from fovy and resolution,
// extrinsics converted once, here, from MuJoCo's camera frame (looking along −z, y up)
// to the OpenCV frame (x right, y down, z forward): R_cv = R_mj · diag(1, −1, −1).

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/pinhole.h"

namespace servobench {

class World;

struct CameraModel {
  std::string name;
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  // OpenCV camera frame C in W

  /// The world point p_WP in the camera frame.
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& p_WP) const { return X_WC.inverse() * p_WP; }
  /// Pixel coordinates of the world point p_WP.
  Eigen::Vector2d ProjectWorld(const Eigen::Vector3d& p_WP) const {
    return intrinsics.Project(ToCamera(p_WP));
  }
};

/// The true camera model of a named camera in the world's current state, for images of
/// width × height pixels. Needs kinematics up to date (World::Step/Forward do that).
CameraModel ReadCamera(const World& world, const std::string& camera, int width, int height);

/// The camera's current vertical field of view in degrees (changes with zoom).
double CameraFovyDeg(const World& world, int camera_id);
/// Sets a camera's vertical field of view; takes effect at the next render.
void SetCameraFovyDeg(World& world, int camera_id, double fovy_deg);

}  // namespace servobench
