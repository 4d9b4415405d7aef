#include "harness/camera.h"

#include <mujoco/mujoco.h>

#include "harness/errors.h"
#include "harness/world.h"

namespace servobench {

CameraModel ReadCamera(const World& world, const std::string& camera, int width, int height) {
  const int id = world.CameraId(camera);
  const mjData* d = world.data();
  CameraModel c;
  c.name = camera;
  c.intrinsics = PinholeIntrinsics::FromFovy(CameraFovyDeg(world, id), width, height);
  const Eigen::Matrix3d R_WCmj =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->cam_xmat + 9 * id);
  c.X_WC.linear() = R_WCmj * Eigen::Vector3d(1, -1, -1).asDiagonal();
  c.X_WC.translation() = Eigen::Map<const Eigen::Vector3d>(d->cam_xpos + 3 * id);
  return c;
}

double CameraFovyDeg(const World& world, int camera_id) {
  return world.model()->cam_fovy[camera_id];
}

void SetCameraFovyDeg(World& world, int camera_id, double fovy_deg) {
  if (!(fovy_deg > 1 && fovy_deg < 170)) {
    throw UsageError("field of view " + std::to_string(fovy_deg) +
                     " deg is out of range (1, 170)");
  }
  world.mutable_model()->cam_fovy[camera_id] = fovy_deg;
}

}  // namespace servobench
