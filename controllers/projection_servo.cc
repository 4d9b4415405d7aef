#include "controllers/projection_servo.h"

#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace servobench {

Eigen::Vector2d ProjectWithMatrix(const Matrix34d& M, const Eigen::Vector3d& P) {
  const Eigen::Vector3d q = M * P.homogeneous();
  if (!(q.z() > 0)) throw std::domain_error("projection: the point is not in front of the camera");
  return q.head<2>() / q.z();
}

Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Matrix34d& M, const Eigen::Vector3d& P) {
  const Eigen::Vector4d Ph = P.homogeneous();
  const double xi = M.row(2).dot(Ph);
  Eigen::Matrix<double, 2, 3> J;
  for (int i = 0; i < 2; ++i) {
    const double mi = M.row(i).dot(Ph);
    for (int j = 0; j < 3; ++j) J(i, j) = (M(i, j) * xi - M(2, j) * mi) / (xi * xi);
  }
  return J;
}

Eigen::Matrix<double, 4, 3> StereoProjectionJacobian(const Matrix34d& M1, const Matrix34d& M2,
                                                     const Eigen::Vector3d& P) {
  Eigen::Matrix<double, 4, 3> J;
  J << ProjectionJacobian(M1, P), ProjectionJacobian(M2, P);
  return J;
}

Eigen::VectorXd ProjectionServoStep(const Eigen::MatrixXd& J, const Eigen::VectorXd& Q_star,
                                    const Eigen::VectorXd& Q, double s, double eta) {
  if (J.rows() != Q.size() || Q.size() != Q_star.size() || J.rows() < J.cols()) {
    throw std::invalid_argument("projection servo: J is " + std::to_string(J.rows()) + "x" +
                                std::to_string(J.cols()) + ", Q has " + std::to_string(Q.size()) +
                                ", Q* " + std::to_string(Q_star.size()));
  }
  const Eigen::VectorXd error = Q_star - Q;
  if (error.norm() <= eta) return Eigen::VectorXd::Zero(J.cols());
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  const Eigen::VectorXd sigma = svd.singularValues();
  if (sigma[sigma.size() - 1] <= 1e-12 * sigma[0]) {
    throw std::domain_error("projection servo: the stacked Jacobian is rank deficient");
  }
  return s * (J.transpose() * J).ldlt().solve(J.transpose() * error);
}

}  // namespace servobench
