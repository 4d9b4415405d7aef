#include "geometry/pinhole.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace servobench {

PinholeIntrinsics PinholeIntrinsics::FromFovy(double fovy_deg, int width, int height) {
  if (!(fovy_deg > 0 && fovy_deg < 180) || width <= 0 || height <= 0) {
    throw std::invalid_argument("invalid pinhole: fovy " + std::to_string(fovy_deg) +
                                " deg, " + std::to_string(width) + "x" +
                                std::to_string(height) + " px");
  }
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fv = 0.5 * height / std::tan(0.5 * fovy_deg * M_PI / 180.0);
  k.fu = k.fv;
  k.u0 = 0.5 * (width - 1);
  k.v0 = 0.5 * (height - 1);
  return k;
}

double PinholeIntrinsics::FovyDeg() const {
  return 2.0 * std::atan(0.5 * height / fv) * 180.0 / M_PI;
}

Eigen::Vector2d PinholeIntrinsics::Project(const Eigen::Vector3d& p_CP) const {
  return {u0 + fu * p_CP.x() / p_CP.z(), v0 + fv * p_CP.y() / p_CP.z()};
}

Eigen::Vector2d PinholeIntrinsics::Normalize(const Eigen::Vector2d& uv) const {
  return {(uv.x() - u0) / fu, (uv.y() - v0) / fv};
}

Eigen::Vector3d PinholeIntrinsics::Backproject(const Eigen::Vector2d& uv, double z) const {
  const Eigen::Vector2d xy = Normalize(uv);
  return {xy.x() * z, xy.y() * z, z};
}

Eigen::Vector3d PinholeIntrinsics::InterpretationPlaneNormal(const Eigen::Vector2d& uv,
                                                             double theta) const {
  const Eigen::Vector2d xy = Normalize(uv);
  // the image line's direction, taken from pixels to normalised coordinates
  const Eigen::Vector3d direction(-std::sin(theta) / fu, std::cos(theta) / fv, 0);
  return Eigen::Vector3d(xy.x(), xy.y(), 1).cross(direction).normalized();
}

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << fu, 0, u0, 0, fv, v0, 0, 0, 1;
  return K;
}

}  // namespace servobench
