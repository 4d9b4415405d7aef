#pragma once
// Projection-matrix servoing (Pauli, Schmidt and Sommer): the stacked Jacobian of the
// projection matrices (geometry/projection.h, eqs. 5, 6, 8) drives the law
// C = s J† (Q* − Q) while ‖Q* − Q‖ > η (eqs. 7–9). The TCP laws (tcp_servo.h) and the head
// scenarios (harness/scenarios/) are built on these.

#include <Eigen/Core>

#include "geometry/projection.h"

namespace servobench {

/// One step of the law (eq. 7): C = s J† (Q* − Q) if ‖Q* − Q‖ > η, else 0, with the
/// pseudo-inverse J† = (JᵀJ)⁻¹ Jᵀ (eq. 9) of a tall J of full column rank. Throws
/// std::domain_error when J has lower rank, std::invalid_argument for mismatched sizes.
Eigen::VectorXd ProjectionServoStep(const Eigen::MatrixXd& J, const Eigen::VectorXd& Q_star,
                                    const Eigen::VectorXd& Q, double s, double eta);

}  // namespace servobench
