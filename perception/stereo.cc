#include "perception/stereo.h"

#include <cmath>
#include <stdexcept>

namespace servobench {

double DepthFromDisparity(double baseline_m, double fu, double u_left, double u_right) {
  return baseline_m * fu / (u_left - u_right);
}

Eigen::Vector3d TriangulateMidpoint(const PinholeIntrinsics& ka, const PinholeIntrinsics& kb,
                                    const Eigen::Isometry3d& X_AB, const Eigen::Vector2d& uv_a,
                                    const Eigen::Vector2d& uv_b) {
  const Eigen::Vector3d oa = Eigen::Vector3d::Zero();
  const Eigen::Vector3d da = ka.Backproject(uv_a, 1.0);
  const Eigen::Vector3d ob = X_AB.translation();
  const Eigen::Vector3d db = X_AB.linear() * kb.Backproject(uv_b, 1.0);
  // minimise |oa + s da − (ob + t db)|²
  const Eigen::Vector3d w = oa - ob;
  const double a = da.dot(da), b = da.dot(db), c = db.dot(db), d = da.dot(w), e = db.dot(w);
  const double denom = a * c - b * b;
  if (std::abs(denom) < 1e-15) throw std::domain_error("triangulation: parallel rays");
  const double s = (b * e - c * d) / denom, t = (a * e - b * d) / denom;
  return 0.5 * ((oa + s * da) + (ob + t * db));
}

Eigen::Vector3d LineDirectionFromPlanes(const Eigen::Vector3d& n_a, const Eigen::Vector3d& n_b) {
  return n_a.cross(n_b).normalized();
}

Line3 IntersectPlanes(const Eigen::Vector3d& n1, double d1, const Eigen::Vector3d& n2,
                      double d2) {
  const Eigen::Vector3d u = n1.cross(n2);
  const double uu = u.squaredNorm();
  if (uu < 1e-14 * n1.squaredNorm() * n2.squaredNorm()) {
    throw std::domain_error("plane intersection: the planes are parallel");
  }
  // the point on both planes nearest the origin
  const Eigen::Vector3d point = ((-d1) * n2.cross(u) + (-d2) * u.cross(n1)) / uu;
  return {point, u / std::sqrt(uu)};
}

}  // namespace servobench
