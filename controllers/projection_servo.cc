#include "controllers/projection_servo.h"

#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "controllers/matrix_rank.h"

namespace servobench {

Eigen::VectorXd ProjectionServoStep(const Eigen::MatrixXd& J, const Eigen::VectorXd& Q_star,
                                    const Eigen::VectorXd& Q, double s, double eta) {
  if (J.rows() != Q.size() || Q.size() != Q_star.size() || J.rows() < J.cols()) {
    throw std::invalid_argument("projection servo: J is " + std::to_string(J.rows()) + "x" +
                                std::to_string(J.cols()) + ", Q has " + std::to_string(Q.size()) +
                                ", Q* " + std::to_string(Q_star.size()));
  }
  const Eigen::VectorXd error = Q_star - Q;
  if (error.norm() <= eta) return Eigen::VectorXd::Zero(J.cols());
  int rank = 0;
  double condition = 0;
  RankAndCondition(J, &rank, &condition);
  if (rank < J.cols()) {
    throw std::domain_error("projection servo: the stacked Jacobian is rank deficient");
  }
  return s * (J.transpose() * J).ldlt().solve(J.transpose() * error);
}

}  // namespace servobench
