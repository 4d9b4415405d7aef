#include "harness/head_calibration.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <stdexcept>

#include "config/config_error.h"
#include "harness/arm.h"
#include "harness/camera.h"
#include "harness/renderer.h"
#include "harness/world.h"
#include "perception/dlt.h"

namespace servobench {

void HeadCalibrationConfig::Validate() const {
  const bool centre_given = !centre_W.array().isNaN().all();
  const bool extent_given = !half_extent_m.array().isNaN().all();
  if (centre_given && !(centre_W.allFinite() && centre_W.norm() < 3)) {
    throw ConfigError("head calibration centre_W must be three finite numbers within 3 m");
  }
  if (extent_given && !(half_extent_m.allFinite() && half_extent_m.minCoeff() > 0.01 &&
                        half_extent_m.maxCoeff() <= 0.5)) {
    throw ConfigError("head calibration half_extent_m must be in (0.01, 0.5] m per axis");
  }
  if (points_per_axis < 2 || points_per_axis > 8) {
    throw ConfigError("head calibration points_per_axis " +
                                std::to_string(points_per_axis) + " is out of range [2, 8]");
  }
}

Eigen::Vector3d HandTipPoint(const World& world) {
  const mjModel* m = world.model();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const char* name : {"finger_left_tip", "finger_right_tip"}) {
    const int g = mj_name2id(m, mjOBJ_GEOM, name);
    if (g < 0) throw std::invalid_argument(std::string("the model has no geom ") + name);
    sum += Eigen::Map<const Eigen::Vector3d>(world.data()->geom_xpos + 3 * g);
  }
  return sum / 2;
}

Matrix34d TrueProjectionMatrix(const CameraModel& camera) {
  const Eigen::Isometry3d X_CW = camera.X_WC.inverse();
  Matrix34d Rt;
  Rt << X_CW.linear(), X_CW.translation();
  return camera.intrinsics.K() * Rt;
}

HeadCalibration CalibrateHead(World& world, Arm& arm, Renderer& renderer,
                              const Eigen::Matrix3d& R_WE, const HeadCalibrationConfig& config) {
  config.Validate();
  if (!config.centre_W.allFinite() || !config.half_extent_m.allFinite()) {
    throw std::invalid_argument("CalibrateHead needs the grid's centre and half extent");
  }
  const char* names[2] = {"head_left", "head_right"};
  std::vector<Eigen::Vector3d> P[2];
  std::vector<Eigen::Vector2d> p[2];
  HeadCalibration result;
  Eigen::VectorXd q = arm.JointPositions(), q_next;
  const int n = config.points_per_axis;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        // a serpentine order keeps consecutive positions close, so the IK seeds stay good
        const int jj = i % 2 ? n - 1 - j : j;
        const int kk = (i * n + j) % 2 ? n - 1 - k : k;
        const Eigen::Vector3d f(i, jj, kk);
        const Eigen::Vector3d p_W = config.centre_W + config.half_extent_m.cwiseProduct(
                                                          2 * f / (n - 1) - Eigen::Vector3d::Ones());
        Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
        X_WE.linear() = R_WE;
        X_WE.translation() = p_W;
        if (!arm.SolveInverseKinematics(X_WE, q, &q_next)) continue;
        q = q_next;
        ++result.positions;
        const Eigen::Vector3d tip_W = HandTipPoint(world);
        for (int c = 0; c < 2; ++c) {
          const HandTip tip = DetectHandTip(renderer.Render(world, world.CameraId(names[c])).bgr,
                                            config.hand_tip);
          if (!tip.found || tip.touches_border) continue;
          P[c].push_back(tip_W);
          p[c].push_back(tip.tip);
        }
      }
    }
  }
  for (int c = 0; c < 2; ++c) {
    if (P[c].size() < 8) {
      throw std::runtime_error(std::string(names[c]) + " saw the hand tip at " +
                               std::to_string(P[c].size()) + " of " +
                               std::to_string(result.positions) +
                               " calibration positions, 8 needed");
    }
    const ProjectionEstimate e = EstimateProjectionMatrix(P[c], p[c]);
    CameraProjection& out = result.cameras[c];
    out.M = e.M;
    out.pairs = static_cast<int>(P[c].size());
    out.rms_reprojection_px = e.rms_reprojection_px;
    out.max_reprojection_px = e.max_reprojection_px;
  }
  return result;
}

}  // namespace servobench
