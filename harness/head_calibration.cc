#include "harness/head_calibration.h"

#include <mujoco/mujoco.h>

#include <algorithm>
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
  if (centre_given && !(centre_W.norm() < 3)) throw ConfigError("head calibration centre_W must lie within 3 m");
}

std::array<Eigen::Vector3d, 2> HandTipMarkerPoints(const World& world) {
  const mjModel* m = world.model();
  std::array<Eigen::Vector3d, 2> points;
  const char* names[2] = {"finger_left_tip", "finger_right_tip"};
  for (int i = 0; i < 2; ++i) {
    const int g = mj_name2id(m, mjOBJ_GEOM, names[i]);
    if (g < 0) throw std::invalid_argument(std::string("the model has no geom ") + names[i]);
    points[i] = Eigen::Map<const Eigen::Vector3d>(world.data()->geom_xpos + 3 * g);
  }
  return points;
}

Eigen::Vector3d HandTipPoint(const World& world) {
  const std::array<Eigen::Vector3d, 2> markers = HandTipMarkerPoints(world);
  return (markers[0] + markers[1]) / 2;
}

bool HeadView::MayCut(const cv::Rect& box, int guard_px, const cv::Size& image) const {
  if (whole) return false;
  const bool left = window.x > 0 && box.x - guard_px <= 0;
  const bool top = window.y > 0 && box.y - guard_px <= 0;
  const bool right = window.x + window.width < image.width && box.br().x + guard_px >= window.width;
  const bool bottom = window.y + window.height < image.height && box.br().y + guard_px >= window.height;
  return left || top || right || bottom;
}

cv::Rect WindowAround(const Matrix34d& M, const std::vector<Eigen::Vector3d>& points_W, double margin_px,
                      const cv::Size& image) {
  if (M.isZero() || points_W.empty()) return {};
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
  for (const Eigen::Vector3d& P : points_W) {
    if (!(M.row(2).dot(P.homogeneous()) > 0)) return {};   // behind the camera
    const Eigen::Vector2d p = ProjectWithMatrix(M, P);
    if (!p.allFinite()) return {};
    u0 = std::min(u0, p.x()), u1 = std::max(u1, p.x());
    v0 = std::min(v0, p.y()), v1 = std::max(v1, p.y());
  }
  // far off the image the corners would overflow an int; such a window is empty anyway
  const double limit = 4.0 * (image.width + image.height);
  if (std::max({std::abs(u0), std::abs(u1), std::abs(v0), std::abs(v1)}) + std::abs(margin_px) > limit) return {};
  const cv::Point top_left(static_cast<int>(std::floor(u0 - margin_px)), static_cast<int>(std::floor(v0 - margin_px)));
  const cv::Point bottom_right(static_cast<int>(std::ceil(u1 + margin_px)) + 1,
                               static_cast<int>(std::ceil(v1 + margin_px)) + 1);
  const cv::Rect window = cv::Rect(top_left, bottom_right) & cv::Rect(cv::Point(0, 0), image);
  if (window.empty() || window.area() >= image.area() / 2) return {};
  return window;
}

HandTip MeasureHandTip(const HeadRender& render, int c, const World& world, const Matrix34d& M,
                       const cv::Size& image, const HandTipOptions& options, ViewCounts& counts) {
  const std::array<Eigen::Vector3d, 2> markers = HandTipMarkerPoints(world);
  // the markers are a few pixels across; the margin takes the calibration's error and the
  // hand's tracking error
  constexpr double kMarginPx = 48;
  const cv::Rect window = WindowAround(M, {markers[0], markers[1]}, kMarginPx, image);
  return MeasureInWindow(render, c, window, image, counts, [&](const HeadView& view, bool* trusted) {
    const HandTip tip = Translated(DetectHandTip(view.bgr, options), view.origin());
    // on a window, touching the border means touching the window's edge: maybe cut
    *trusted = tip.found && !tip.touches_border;
    return tip;
  });
}

Matrix34d TrueProjectionMatrix(const CameraModel& camera) {
  const Eigen::Isometry3d X_CW = camera.X_WC.inverse();
  Matrix34d Rt;
  Rt << X_CW.linear(), X_CW.translation();
  return camera.intrinsics.K() * Rt;
}

HeadCalibration CalibrateHead(World& world, Arm& arm, const HeadRender& render, const cv::Size& image,
                              const Eigen::Matrix3d& R_WE, const HeadCalibrationConfig& config,
                              const HeadCalibration* prior, ViewCounts& counts) {
  config.Validate();
  if (!config.centre_W.allFinite() || !config.half_extent_m.allFinite()) {
    throw std::invalid_argument("CalibrateHead needs the grid's centre and half extent");
  }
  const char* names[2] = {"head_left", "head_right"};
  std::vector<Eigen::Vector3d> P[2];
  std::vector<Eigen::Vector2d> p[2];
  HeadCalibration result;
  // where each camera is believed to look: the prior's M, or a provisional one from this
  // calibration's own sightings once there are 12 of them, not all in one plane
  constexpr size_t kProvisionalPairs = 12;
  Matrix34d believed[2] = {Matrix34d::Zero(), Matrix34d::Zero()};
  if (prior) for (int c = 0; c < 2; ++c) believed[c] = prior->cameras[c].M;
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
          const HandTip tip = MeasureHandTip(render, c, world, believed[c], image, config.hand_tip, counts);
          if (!tip.found || tip.touches_border) continue;
          P[c].push_back(tip_W);
          p[c].push_back(tip.tip);
          if (!prior && P[c].size() >= kProvisionalPairs) {
            // the grid goes plane by plane: the first sightings may all lie in one, where
            // the DLT has no unique answer; then keep looking at the whole image
            try {
              believed[c] = EstimateProjectionMatrix(P[c], p[c]).M;
            } catch (const std::domain_error&) {
            }
          }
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
