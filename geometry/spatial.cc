#include "geometry/spatial.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>

namespace servobench {

double WrapLineAngle(double angle) {
  double a = std::fmod(angle, M_PI);
  if (a <= -M_PI / 2) a += M_PI;
  if (a > M_PI / 2) a -= M_PI;
  return a;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0, -a.z(), a.y(),
       a.z(), 0, -a.x(),
       -a.y(), a.x(), 0;
  return S;
}

Matrix6d TwistTransform(const Eigen::Isometry3d& X_AB) {
  const Eigen::Matrix3d R = X_AB.linear();
  Matrix6d M = Matrix6d::Zero();
  M.topLeftCorner<3, 3>() = R;
  M.topRightCorner<3, 3>() = Skew(X_AB.translation()) * R;
  M.bottomRightCorner<3, 3>() = R;
  return M;
}

Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

// V(ω) = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×², the left Jacobian of SO(3)
static Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = Skew(w);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Vector6d SE3Log(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d w = RotationLog(X.linear());
  Vector6d xi;
  xi.head<3>() = LeftJacobian(w).inverse() * X.translation();
  xi.tail<3>() = w;
  return xi;
}

Eigen::Matrix3d SO3Exp(const Eigen::Vector3d& r) {
  const double theta = r.norm();
  return theta > 0 ? Eigen::AngleAxisd(theta, r / theta).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

double AngleBetweenLinesDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return std::acos(c) * 180 / M_PI;
}

double WrapLineAngleDeg(double deg) { return std::remainder(deg, 180.0); }

Eigen::Isometry3d SE3Exp(const Vector6d& xi) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = SO3Exp(xi.tail<3>());
  X.translation() = LeftJacobian(xi.tail<3>()) * xi.head<3>();
  return X;
}

Vector6d BodyTwistBetween(const Eigen::Isometry3d& X_W0, const Eigen::Isometry3d& X_W1,
                          double dt) {
  return SE3Log(X_W0.inverse() * X_W1) / dt;
}

Eigen::Isometry3d FitRigidMotion(const std::vector<Eigen::Vector3d>& p_A,
                                 const std::vector<Eigen::Vector3d>& p_B) {
  if (p_A.size() != p_B.size()) {
    throw std::invalid_argument("rigid motion fit: " + std::to_string(p_A.size()) +
                                " points against " + std::to_string(p_B.size()));
  }
  const int n = static_cast<int>(p_A.size());
  if (n < 3) {
    throw std::domain_error("rigid motion fit: " + std::to_string(n) + " points, at least 3 needed");
  }
  Eigen::Matrix3Xd A(3, n), B(3, n);
  for (int i = 0; i < n; ++i) {
    A.col(i) = p_A[i];
    B.col(i) = p_B[i];
  }
  // points on one line leave the rotation about it free: the centred cloud's second
  // singular value is then (numerically) zero
  const Eigen::Matrix3Xd centred = A.colwise() - A.rowwise().mean();
  const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
  if (!(sigma[1] > 1e-9 * std::max(sigma[0], 1e-12))) {
    throw std::domain_error("rigid motion fit: the points are (nearly) on one line");
  }
  Eigen::Isometry3d X_BA;
  X_BA.matrix() = Eigen::umeyama(A, B, false);
  return X_BA;
}

}  // namespace servobench
