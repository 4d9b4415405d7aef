#include "geometry/projection.h"

#include <cmath>
#include <stdexcept>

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

Eigen::Vector3d TriangulateWithMatrices(const Matrix34d& M1, const Matrix34d& M2,
                                        const Eigen::Vector2d& p1, const Eigen::Vector2d& p2) {
  Eigen::Matrix4d A;
  A.row(0) = p1.x() * M1.row(2) - M1.row(0);
  A.row(1) = p1.y() * M1.row(2) - M1.row(1);
  A.row(2) = p2.x() * M2.row(2) - M2.row(0);
  A.row(3) = p2.y() * M2.row(2) - M2.row(1);
  // rows scaled to unit norm so that neither camera dominates by its matrix's scale
  for (int i = 0; i < 4; ++i) A.row(i).normalize();
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X[3]) < 1e-12) throw std::domain_error("triangulation: the point is at infinity");
  return X.head<3>() / X[3];
}

Eigen::Vector3d CameraCentre(const Matrix34d& M) {
  const Eigen::JacobiSVD<Matrix34d> svd(M, Eigen::ComputeFullV);
  const Eigen::Vector4d C = svd.matrixV().col(3);
  if (std::abs(C[3]) < 1e-12 * C.head<3>().norm()) throw std::domain_error("a camera centre at infinity");
  return C.head<3>() / C[3];
}

}  // namespace servobench
