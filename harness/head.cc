#include "harness/head.h"

#include <mujoco/mujoco.h>

#include <cmath>

#include "harness/errors.h"
#include "harness/world.h"

namespace servobench {
namespace {
constexpr const char* kJoints[4] = {"head_pan", "head_tilt", "head_verge_left",
                                    "head_verge_right"};
constexpr const char* kCameras[2] = {"head_left", "head_right"};
}  // namespace

StereoHead::StereoHead(World& world) : world_(world) {
  for (int i = 0; i < 4; ++i) {
    joint_ids_[i] = world_.JointId(kJoints[i]);
    actuator_ids_[i] = world_.ActuatorId(kJoints[i]);
  }
  for (int i = 0; i < 2; ++i) {
    camera_ids_[i] = world_.CameraId(kCameras[i]);
    base_fovy_deg_[i] = CameraFovyDeg(world_, camera_ids_[i]);
  }
}

void StereoHead::SetJoint(int index, double value) {
  const mjModel* m = world_.model();
  const int j = joint_ids_[index];
  const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
  if (!(value >= lo && value <= hi)) {
    throw UsageError(std::string(kJoints[index]) + " " + std::to_string(value) +
                     " rad is out of range [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  }
  mjData* d = world_.mutable_data();
  d->qpos[m->jnt_qposadr[j]] = value;
  d->qvel[m->jnt_dofadr[j]] = 0;
  d->ctrl[actuator_ids_[index]] = value;
}

void StereoHead::SetPan(double rad) {
  SetJoint(0, rad);
  world_.Forward();
}
void StereoHead::SetTilt(double rad) {
  SetJoint(1, rad);
  world_.Forward();
}
void StereoHead::SetVergence(double left_rad, double right_rad) {
  SetJoint(2, left_rad);
  SetJoint(3, right_rad);
  world_.Forward();
}

void StereoHead::SetZoom(double zoom) {
  if (!(zoom >= kMinZoom && zoom <= kMaxZoom)) {
    throw UsageError("head zoom " + std::to_string(zoom) + " is out of range [" +
                     std::to_string(kMinZoom) + ", " + std::to_string(kMaxZoom) + "]");
  }
  for (int i = 0; i < 2; ++i) {
    const double half = 0.5 * base_fovy_deg_[i] * M_PI / 180.0;
    SetCameraFovyDeg(world_, camera_ids_[i], 2 * std::atan(std::tan(half) / zoom) * 180 / M_PI);
  }
  zoom_ = zoom;
}

void StereoHead::Set(const HeadState& s) {
  SetZoom(s.zoom);
  SetJoint(0, s.pan_rad);
  SetJoint(1, s.tilt_rad);
  SetJoint(2, s.verge_left_rad);
  SetJoint(3, s.verge_right_rad);
  world_.Forward();
}

HeadState StereoHead::state() const {
  HeadState s;
  s.pan_rad = world_.JointPosition(joint_ids_[0]);
  s.tilt_rad = world_.JointPosition(joint_ids_[1]);
  s.verge_left_rad = world_.JointPosition(joint_ids_[2]);
  s.verge_right_rad = world_.JointPosition(joint_ids_[3]);
  s.zoom = zoom_;
  return s;
}

CameraModel StereoHead::LeftCamera(int width, int height) const {
  return ReadCamera(world_, kCameras[0], width, height);
}
CameraModel StereoHead::RightCamera(int width, int height) const {
  return ReadCamera(world_, kCameras[1], width, height);
}

}  // namespace servobench
