#include "harness/arm.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

#include "config/json_archive.h"
#include "harness/errors.h"
#include "harness/world.h"

namespace servobench {

void ArmConfig::Validate() const {
  if (joints.empty() || joints.size() != actuators.size()) {
    throw UsageError("arm: need one velocity actuator per joint (" +
                     std::to_string(joints.size()) + " joints, " +
                     std::to_string(actuators.size()) + " actuators)");
  }
}

Arm::Arm(World& world, const ArmConfig& config) : world_(world), config_(config) {
  ValidateConfig(config_);
  const mjModel* m = world_.model();
  site_id_ = world_.SiteId(config_.tool_site);
  const int n = static_cast<int>(config_.joints.size());
  lower_.resize(n);
  upper_.resize(n);
  speed_.resize(n);
  for (int i = 0; i < n; ++i) {
    const int j = world_.JointId(config_.joints[i]);
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) {
      throw UsageError("arm: joint '" + config_.joints[i] + "' is not a hinge or slide");
    }
    const int a = world_.ActuatorId(config_.actuators[i]);
    if (m->actuator_trnid[2 * a] != j) {
      throw UsageError("arm: actuator '" + config_.actuators[i] + "' does not drive joint '" +
                       config_.joints[i] + "'");
    }
    joint_ids_.push_back(j);
    qpos_adr_.push_back(m->jnt_qposadr[j]);
    dof_adr_.push_back(m->jnt_dofadr[j]);
    actuator_ids_.push_back(a);
    lower_[i] = m->jnt_limited[j] ? m->jnt_range[2 * j] : -INFINITY;
    upper_[i] = m->jnt_limited[j] ? m->jnt_range[2 * j + 1] : INFINITY;
    // the servo's control range is the joint speed limit
    speed_[i] = m->actuator_ctrllimited[a]
                    ? std::min(-m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1])
                    : INFINITY;
  }
}

Eigen::VectorXd Arm::JointPositions() const {
  Eigen::VectorXd q(dof());
  for (int i = 0; i < dof(); ++i) q[i] = world_.data()->qpos[qpos_adr_[i]];
  return q;
}

Eigen::VectorXd Arm::JointVelocities() const {
  Eigen::VectorXd qd(dof());
  for (int i = 0; i < dof(); ++i) qd[i] = world_.data()->qvel[dof_adr_[i]];
  return qd;
}

Eigen::Isometry3d Arm::ToolPose() const { return world_.SitePose(site_id_); }

Eigen::MatrixXd Arm::ToolJacobian() const {
  const mjModel* m = world_.model();
  const int nv = m->nv;
  std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv);
  mj_jacSite(m, world_.data(), jacp.data(), jacr.data(), site_id_);
  using RowMajor = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMajor> Jp(jacp.data(), 3, nv), Jr(jacr.data(), 3, nv);
  const Eigen::Matrix3d R_EW = ToolPose().linear().transpose();
  Eigen::MatrixXd J(6, dof());
  for (int i = 0; i < dof(); ++i) {
    J.block<3, 1>(0, i) = R_EW * Jp.col(dof_adr_[i]);
    J.block<3, 1>(3, i) = R_EW * Jr.col(dof_adr_[i]);
  }
  return J;
}

ArmCommand Arm::JointVelocitiesForTwist(const Vector6d& V_E, double hold_s) const {
  ArmCommand out;
  const int n = dof();
  const Eigen::MatrixXd J = ToolJacobian();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sigma = svd.singularValues();
  out.min_singular_value = sigma.size() >= 6 ? sigma[5] : 0.0;

  // damped pseudo-inverse J⁺ = V diag(σ / (σ² + λ²)) Uᵀ, λ² rising smoothly near singularity
  const double ratio = out.min_singular_value / config_.singular_threshold;
  const double lambda2 =
      ratio < 1 ? config_.max_damping * config_.max_damping * (1 - ratio * ratio) : 0.0;
  Eigen::VectorXd inv_sigma(sigma.size());
  for (int k = 0; k < sigma.size(); ++k) {
    inv_sigma[k] = sigma[k] / (sigma[k] * sigma[k] + lambda2);
  }
  const Eigen::MatrixXd J_pinv = svd.matrixV() * inv_sigma.asDiagonal() * svd.matrixU().transpose();
  Eigen::VectorXd qdot = J_pinv * V_E;

  // joint-limit avoidance in the null space: descend H(q) = Σ ((q − mid) / range)²
  const Eigen::VectorXd q = JointPositions();
  if (n > 6 && config_.limit_avoidance_gain > 0) {
    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(lower_[i]) && std::isfinite(upper_[i])) {
        const double range = upper_[i] - lower_[i];
        gradient[i] = 2 * (q[i] - 0.5 * (lower_[i] + upper_[i])) / (range * range);
      }
    }
    const Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n, n) - J_pinv * J;
    qdot -= config_.limit_avoidance_gain * N * gradient;
  }

  // joint speed limits: scale uniformly so the tool keeps the twist's direction
  double scale = 1;
  for (int i = 0; i < n; ++i) {
    if (std::abs(qdot[i]) > speed_[i]) scale = std::min(scale, speed_[i] / std::abs(qdot[i]));
  }
  qdot *= scale;
  out.speed_scale = scale;

  // the guard: no joint may reach past its range margin within the hold time
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(lower_[i]) || !std::isfinite(upper_[i])) continue;
    const double max_up = (upper_[i] - config_.limit_margin - q[i]) / hold_s;
    const double max_down = (lower_[i] + config_.limit_margin - q[i]) / hold_s;
    const double clamped = std::clamp(qdot[i], std::min(0.0, max_down), std::max(0.0, max_up));
    if (clamped != qdot[i]) out.limit_guard_active = true;
    qdot[i] = clamped;
  }
  out.qdot = qdot;
  return out;
}

void Arm::CommandJointVelocities(const Eigen::VectorXd& qdot) {
  if (qdot.size() != dof()) throw std::invalid_argument("arm: wrong joint velocity size");
  mjData* d = world_.mutable_data();
  for (int i = 0; i < dof(); ++i) {
    d->ctrl[actuator_ids_[i]] = std::clamp(qdot[i], -speed_[i], speed_[i]);
  }
}

ArmCommand Arm::CommandTwist(const Vector6d& V_E, double hold_s) {
  ArmCommand command = JointVelocitiesForTwist(V_E, hold_s);
  CommandJointVelocities(command.qdot);
  return command;
}

void Arm::Stop() { CommandJointVelocities(Eigen::VectorXd::Zero(dof())); }

bool Arm::SolveInverseKinematics(const Eigen::Isometry3d& X_WE_target,
                                 const Eigen::VectorXd& q_seed, Eigen::VectorXd* q) {
  Eigen::VectorXd qi = q_seed;
  world_.SetJointPositions(config_.joints, qi);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const Vector6d error = SE3Log(ToolPose().inverse() * X_WE_target);
    if (error.norm() < 1e-9) {
      *q = qi;
      return ((qi - lower_).array() > 0).all() && ((upper_ - qi).array() > 0).all();
    }
    const Eigen::MatrixXd J = ToolJacobian();
    // damped steps, clipped to 0.2 rad, keep the iteration safe far from the solution
    Eigen::VectorXd step = J.transpose() * (J * J.transpose() + 1e-8 * Matrix6d::Identity()).ldlt().solve(error);
    if (step.cwiseAbs().maxCoeff() > 0.2) step *= 0.2 / step.cwiseAbs().maxCoeff();
    qi += step;
    world_.SetJointPositions(config_.joints, qi);
  }
  *q = qi;
  return false;
}

}  // namespace servobench
