#pragma once
// The external stereo head (models/rigs/stereo_head.xml): pan, tilt, a vergence joint per
// camera and zoom. Setting a joint places it there at once and holds it with its position
// servo; zoom scales tan(fovy/2) of both cameras: fovy = 2 atan(tan(fovy₁/2) / zoom).

#include <Eigen/Core>

#include "harness/camera.h"

namespace servobench {

class World;

struct HeadState {
  double pan_rad = 0;
  double tilt_rad = 0;            // positive looks down
  double verge_left_rad = 0;      // positive turns the camera inward
  double verge_right_rad = 0;
  double zoom = 1;                // 1 = the model's field of view

  template <typename V>
  void Describe(V& v) {
    v("pan_rad", pan_rad, "the head's pan, rad (its joint's range); [-2.6, 2.6]");
    v("tilt_rad", tilt_rad, "the head's tilt, rad, positive looks down (its joint's range); [-1, 1.2]");
    v("verge_left_rad", verge_left_rad, "the left camera's vergence, rad, positive turns it inward; [-0.2, 0.6]");
    v("verge_right_rad", verge_right_rad, "the right camera's vergence, rad, positive turns it inward; [-0.2, 0.6]");
    v("zoom", zoom, "scales tan(fovy/2) down by this, 1: the model's field of view; [0.5, 4]");
  }
};

class StereoHead {
 public:
  explicit StereoHead(World& world);

  /// Moves every joint and the zoom; throws UsageError for a value out of range.
  void Set(const HeadState& state);
  void SetPan(double rad);
  void SetTilt(double rad);
  void SetVergence(double rad) { SetVergence(rad, rad); }  // symmetric
  void SetVergence(double left_rad, double right_rad);
  void SetZoom(double zoom);
  HeadState state() const;

  /// Camera models (intrinsics at the current zoom, poses at the current joints).
  CameraModel LeftCamera(int width, int height) const;
  CameraModel RightCamera(int width, int height) const;

  static constexpr double kMinZoom = 0.5, kMaxZoom = 4.0;

 private:
  void SetJoint(int index, double value);

  World& world_;
  int joint_ids_[4];      // pan, tilt, verge_left, verge_right
  int actuator_ids_[4];
  int camera_ids_[2];
  double base_fovy_deg_[2];
  double zoom_ = 1;
};

}  // namespace servobench
