#include "perception/dlt.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace servobench {
namespace {

// similarity moving the points' centroid to the origin and their mean distance to √dim
template <int D>
Eigen::Matrix<double, D + 1, D + 1> Normalization(const std::vector<Eigen::Matrix<double, D, 1>>& x) {
  Eigen::Matrix<double, D, 1> c = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& v : x) c += v;
  c /= static_cast<double>(x.size());
  double mean = 0;
  for (const auto& v : x) mean += (v - c).norm();
  mean /= static_cast<double>(x.size());
  const double scale = mean > 0 ? std::sqrt(double(D)) / mean : 1.0;
  Eigen::Matrix<double, D + 1, D + 1> T = Eigen::Matrix<double, D + 1, D + 1>::Identity();
  T.template topLeftCorner<D, D>() *= scale;
  T.template topRightCorner<D, 1>() = -scale * c;
  return T;
}

}  // namespace

ProjectionEstimate EstimateProjectionMatrix(const std::vector<Eigen::Vector3d>& P,
                                            const std::vector<Eigen::Vector2d>& p) {
  const size_t n = P.size();
  if (n != p.size()) {
    throw std::invalid_argument("DLT: " + std::to_string(n) + " 3D points but " +
                                std::to_string(p.size()) + " image points");
  }
  if (n < 6) throw std::invalid_argument("DLT: needs at least 6 pairs, got " + std::to_string(n));
  const Eigen::Matrix4d T3 = Normalization<3>(P);
  const Eigen::Matrix3d T2 = Normalization<2>(p);
  Eigen::MatrixXd A(2 * n, 12);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector4d X = T3 * P[i].homogeneous();
    const Eigen::Vector3d x = T2 * p[i].homogeneous();
    A.row(2 * i) << X.transpose(), Eigen::RowVector4d::Zero(), -x.x() * X.transpose();
    A.row(2 * i + 1) << Eigen::RowVector4d::Zero(), X.transpose(), -x.y() * X.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd sigma = svd.singularValues();
  // a plane (or a line) of points leaves more than one solution
  if (sigma[10] < 1e-9 * sigma[0]) {
    throw std::domain_error("DLT: degenerate correspondences (all points on one plane?)");
  }
  const Eigen::VectorXd m = svd.matrixV().col(11);
  Matrix34d Mn;
  Mn << m.segment<4>(0).transpose(), m.segment<4>(4).transpose(), m.segment<4>(8).transpose();
  Matrix34d M = T2.inverse() * Mn * T3;
  M /= M.row(2).head<3>().norm();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& v : P) centroid += v;
  centroid /= static_cast<double>(n);
  if (M.row(2).dot(centroid.homogeneous()) < 0) M = -M;

  ProjectionEstimate e;
  e.M = M;
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = M * P[i].homogeneous();
    const double r = (q.head<2>() / q.z() - p[i]).norm();
    sum += r * r;
    e.max_reprojection_px = std::max(e.max_reprojection_px, r);
  }
  e.rms_reprojection_px = std::sqrt(sum / n);
  return e;
}

}  // namespace servobench
