#pragma once
// Kinematic control of a serial arm through its joint velocity servos: tool pose,
// Jacobian, and an end-effector twist turned into joint velocities by damped least
// squares, with joint speed limits, a guard that never lets a joint cross its range, and
// joint-limit avoidance in the null space of a redundant (7-DOF) arm.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/spatial.h"

namespace servobench {

class World;

struct ArmConfig {
  std::vector<std::string> joints = {"S1", "S2", "S3", "E1", "E2", "W1", "W2"};
  std::vector<std::string> actuators = {"S1", "S2", "S3", "E1", "E2", "W1", "W2"};
  std::string tool_site = "tcp";   // the end-effector frame E
  // damping grows from 0 to max_damping as the smallest singular value of J drops below
  // singular_threshold: exact pseudo-inverse away from singularities, bounded speeds near
  double max_damping = 0.05;
  double singular_threshold = 0.05;
  // null-space gradient step on H(q) = Σ ((q − q_mid) / range)² (1/s)
  double limit_avoidance_gain = 0.5;
  // the guard keeps every joint this far inside its range (rad or m)
  double limit_margin = 0.02;

  // the joints and actuators are the model's (the PA-10's seven), not a choice: only the
  // tool frame and the resolved-rate settings are described
  template <typename V>
  void Describe(V& v) {
    v("tool_site", tool_site, "the MJCF site of the end-effector frame E (eye_in_hand_E, tcp)");
    v("max_damping", max_damping, "damped least squares' largest damping, near a singularity; [0, 1]");
    v("singular_threshold", singular_threshold,
      "smallest singular value of J below which damping starts; (0, 1]");
    v("limit_avoidance_gain", limit_avoidance_gain, "null-space step away from the joint limits, 1/s; [0, 10]");
    v("limit_margin", limit_margin, "the guard keeps every joint this far inside its range, rad or m; [0, 0.5]");
  }
  void Validate() const;  // throws ConfigError naming the bad field
};

/// What JointVelocitiesForTwist did to honour the limits.
struct ArmCommand {
  Eigen::VectorXd qdot;            // commanded joint velocities
  double speed_scale = 1;          // ≤ 1: uniform scaling to respect speed limits
  bool limit_guard_active = false; // some joint was stopped at its range margin
  double min_singular_value = 0;   // of the 6×n tool Jacobian
};

class Arm {
 public:
  Arm(World& world, const ArmConfig& config = {});

  int dof() const { return static_cast<int>(joint_ids_.size()); }
  const ArmConfig& config() const { return config_; }

  Eigen::VectorXd JointPositions() const;
  Eigen::VectorXd JointVelocities() const;
  const Eigen::VectorXd& lower_limits() const { return lower_; }
  const Eigen::VectorXd& upper_limits() const { return upper_; }
  const Eigen::VectorXd& speed_limits() const { return speed_; }

  /// X_WE: the tool site's pose in the world.
  Eigen::Isometry3d ToolPose() const;
  /// The 6×n Jacobian mapping joint velocities to the tool twist (v, ω) expressed in
  /// the tool frame E (v is the velocity of E's origin).
  Eigen::MatrixXd ToolJacobian() const;

  /// Joint velocities that move the tool at twist V_E (expressed in E) over the next
  /// hold_s seconds, within speed limits and joint ranges.
  ArmCommand JointVelocitiesForTwist(const Vector6d& V_E, double hold_s) const;
  /// Writes joint velocities to the velocity servos.
  void CommandJointVelocities(const Eigen::VectorXd& qdot);
  /// JointVelocitiesForTwist, then CommandJointVelocities.
  ArmCommand CommandTwist(const Vector6d& V_E, double hold_s);
  /// Commands zero velocity.
  void Stop();

  /// Joint positions that put the tool at X_WE_target: Gauss-Newton steps on the body-
  /// frame pose error with the tool Jacobian, from q_seed. Leaves the world at the result
  /// (velocities zero). False when it does not reach 1e-9 within the joint ranges.
  bool SolveInverseKinematics(const Eigen::Isometry3d& X_WE_target, const Eigen::VectorXd& q_seed,
                              Eigen::VectorXd* q);

 private:
  World& world_;
  ArmConfig config_;
  int site_id_ = -1;
  std::vector<int> joint_ids_, qpos_adr_, dof_adr_, actuator_ids_;
  Eigen::VectorXd lower_, upper_, speed_;
};

}  // namespace servobench
