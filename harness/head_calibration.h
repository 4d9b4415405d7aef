#pragma once
// Calibration of the external head against the arm (Pauli et al., §3): the arm carries
// its hand tip through a grid of positions in the manipulator frame, the head's cameras
// detect the tip in their images, and each camera's 3×4 projection matrix comes from the
// pairs by the normalised DLT. The manipulator frame is the world frame (the arm's base
// stands at the world origin).

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/projection.h"
#include "perception/hand_tip.h"

namespace servobench {

class Arm;
class Renderer;
class World;
struct CameraModel;

struct HeadCalibrationConfig {
  // the grid of TCP positions: centre ± half extent. Not given (NaN): the task's working
  // volume (in front of the head for the optical axis, above the board for insertion)
  Eigen::Vector3d centre_W = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d half_extent_m = Eigen::Vector3d::Constant(NAN);
  int points_per_axis = 3;                          // 3 → 27 positions
  HandTipOptions hand_tip;

  template <typename V>
  void Describe(V& v) {
    v("centre_W", centre_W);
    v("half_extent_m", half_extent_m);
    v("points_per_axis", points_per_axis);
  }
  void Validate() const;   // throws ConfigError naming the field
};

struct CameraProjection {
  Matrix34d M = Matrix34d::Zero();
  int pairs = 0;                      // sightings used
  double rms_reprojection_px = 0;     // of the training pairs through M
  double max_reprojection_px = 0;
};

struct HeadCalibration {
  CameraProjection cameras[2];        // left, right
  int positions = 0;                  // visited
};

/// The hand-tip point: midway between the centres of the two finger-tip markers (what
/// DetectHandTip reports), in the world frame, from the arm's kinematics.
Eigen::Vector3d HandTipPoint(const World& world);

/// The projection matrix (world → pixels) of a true camera model: K [R | t].
Matrix34d TrueProjectionMatrix(const CameraModel& camera);

/// Visits the grid (centre and half extent must be given) with the hand at orientation R_WE (kinematically: the arm is placed by
/// inverse kinematics, the scene rendered at rest), detects the tip in both head
/// cameras' images and estimates both M. Leaves the arm at the last grid position.
/// Throws std::runtime_error naming the camera when fewer than 8 sightings remain.
HeadCalibration CalibrateHead(World& world, Arm& arm, Renderer& renderer,
                              const Eigen::Matrix3d& R_WE, const HeadCalibrationConfig& config);

}  // namespace servobench
