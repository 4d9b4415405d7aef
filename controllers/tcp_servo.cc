#include "controllers/tcp_servo.h"

#include <cmath>
#include <stdexcept>

#include "config/json_archive.h"
#include "config/config_error.h"
#include "controllers/matrix_rank.h"
#include "controllers/projection_servo.h"
#include "controllers/registry.h"

namespace servobench {

TcpServoLaw::TcpServoLaw(const TcpServoConfig& config) : config_(config) { ValidateConfig(config_); }

TcpServoStep TcpServoLaw::Step(const Eigen::VectorXd& Q, const Eigen::VectorXd& Q_star,
                               const Eigen::VectorXd& Sv, const Eigen::MatrixXd& J_model,
                               const std::vector<bool>& rotational) {
  if (J_model.cols() != Sv.size() || J_model.rows() != Q.size()) {
    throw std::invalid_argument("TCP servo: J is " + std::to_string(J_model.rows()) + "x" +
                                std::to_string(J_model.cols()) + " for " + std::to_string(Q.size()) +
                                " measurements and " + std::to_string(Sv.size()) + " controls");
  }
  TcpServoStep step;
  step.J = Jacobian(Q, Sv, J_model);
  step.error = Q - Q_star;   // s − s*, as every law's
  RankAndCondition(step.J, &step.rank, &step.condition);
  // J† (Q* − Q), eq. 9; η applies to the part of the error a motion can remove, J J† e:
  // with more measurements than controls the rest (the two tangent points are not quite
  // one scene point, say) stays whatever the hand does and must not keep the servo going
  const Eigen::VectorXd full = ProjectionServoStep(step.J, Q_star, Q, 1.0, 0.0);
  step.residual = (step.error + step.J * full).norm();
  step.within_eta = (step.J * full).norm() <= config_.eta_px;
  step.C = step.within_eta ? Eigen::VectorXd::Zero(full.size()) : Eigen::VectorXd(config_.servo_factor * full);
  for (int i = 0; i < step.C.size(); ++i) {
    const bool rot = i < static_cast<int>(rotational.size()) && rotational[i];
    const double limit = rot ? config_.max_step_rad : config_.max_step_m;
    step.C[i] = std::max(-limit, std::min(limit, step.C[i]));
  }
  return step;
}

Eigen::MatrixXd InitialJacobianLaw::Jacobian(const Eigen::VectorXd&, const Eigen::VectorXd&,
                                             const Eigen::MatrixXd& J_model) {
  if (J0_.size() == 0) J0_ = J_model;
  return J0_;
}

Eigen::MatrixXd BroydenLaw::Jacobian(const Eigen::VectorXd& Q, const Eigen::VectorXd& Sv,
                                     const Eigen::MatrixXd& J_model) {
  if (J_.size() == 0) {
    J_ = J_model;
  } else {
    const Eigen::VectorXd dS = Sv - last_Sv_, dQ = Q - last_Q_;
    // skip updates from motions too small to tell from measurement noise
    if (dS.norm() > 1e-4) J_ += (dQ - J_ * dS) * dS.transpose() / dS.squaredNorm();
  }
  last_Q_ = Q;
  last_Sv_ = Sv;
  return J_;
}

namespace {
[[maybe_unused]] const bool kProjectionJacobian = TcpServoLaws().Register(LawEntryFor<ProjectionJacobianLaw>(
    "projection_jacobian", "Pauli et al.: J from the projection matrices at the current TCP, eqs. 6–9"));
[[maybe_unused]] const bool kInitialJacobian = TcpServoLaws().Register(LawEntryFor<InitialJacobianLaw>(
    "initial_jacobian", "baseline: the first cycle's J, kept constant"));
[[maybe_unused]] const bool kBroyden = TcpServoLaws().Register(LawEntryFor<BroydenLaw>(
    "broyden", "baseline: uncalibrated, Broyden rank-one updates of the first J"));
}  // namespace

}  // namespace servobench
