#include "controllers/matrix_rank.h"

#include <algorithm>
#include <limits>

#include <Eigen/SVD>

namespace servobench {

double RankTolerance(const Eigen::VectorXd& sigma, const Eigen::MatrixXd& A) {
  return sigma.size() ? sigma[0] * 1e-9 * std::max(A.rows(), A.cols()) : 0.0;
}

void RankAndCondition(const Eigen::MatrixXd& A, int* rank, double* condition) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
  const Eigen::VectorXd sigma = svd.singularValues();
  const double tolerance = RankTolerance(sigma, A);
  *rank = 0;
  for (int i = 0; i < sigma.size(); ++i) *rank += sigma[i] > tolerance;
  *condition = *rank == A.cols() && A.cols() > 0 ? sigma[0] / sigma[A.cols() - 1]
                                                 : std::numeric_limits<double>::infinity();
}

Eigen::MatrixXd TruncatedPseudoInverse(const Eigen::MatrixXd& A) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  const double tolerance = RankTolerance(sigma, A);
  Eigen::VectorXd inverse = Eigen::VectorXd::Zero(sigma.size());
  for (int i = 0; i < sigma.size(); ++i) {
    if (sigma[i] > tolerance) inverse[i] = 1 / sigma[i];
  }
  return svd.matrixV() * inverse.asDiagonal() * svd.matrixU().transpose();
}

}  // namespace servobench
