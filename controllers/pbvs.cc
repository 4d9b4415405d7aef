#include "controllers/pbvs.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "controllers/point_ibvs.h"
#include "controllers/registry.h"
#include "perception/pose.h"

namespace servobench {

Eigen::Matrix3d RotationVectorInteraction(const Eigen::Vector3d& theta_u) {
  const double theta = theta_u.norm();
  const Eigen::Matrix3d W = Skew(theta_u);
  // (1 − sinc θ / sinc²(θ/2)) / θ² = (1 − (θ/2) cot(θ/2)) / θ², whose series near 0 avoids
  // the cancellation
  const double c = theta < 1e-4 ? 1.0 / 12 + theta * theta / 720
                                : (1 - 0.5 * theta / std::tan(0.5 * theta)) / (theta * theta);
  return Eigen::Matrix3d::Identity() + 0.5 * W + c * W * W;
}

Matrix6d PoseInteraction(const Eigen::Isometry3d& X_DC) {
  Matrix6d L = Matrix6d::Zero();
  L.topLeftCorner<3, 3>() = X_DC.linear();
  L.bottomRightCorner<3, 3>() = RotationVectorInteraction(RotationLog(X_DC.linear()));
  return L;
}

namespace {

std::vector<Eigen::Vector3d> StereoPoints(const StereoBlobObservation& o) {
  RequireStereoObservation(o, "pbvs");
  std::vector<Eigen::Vector3d> p_E;
  for (const StereoBlob& blob : o.blobs) p_E.push_back(blob.p_E);
  return p_E;
}

// the target's pose in the left camera from the dots and the observation's model
Eigen::Isometry3d TargetInLeftCamera(const StereoBlobObservation& o,
                                     const StereoCalibration& calibration) {
  if (o.model_T.empty()) {
    throw std::domain_error(
        "pbvs: the observation gives no target model (model_T), which mono pose needs");
  }
  if (o.model_T.size() != o.blobs.size() || o.blobs.size() < 4) {
    throw std::domain_error("pbvs: mono pose needs at least 4 dots and a model point for each (" +
                            std::to_string(o.blobs.size()) + " dots, " +
                            std::to_string(o.model_T.size()) + " model points)");
  }
  std::vector<Eigen::Vector2d> uv;
  for (const StereoBlob& blob : o.blobs) uv.emplace_back(blob.image[kLeft].u, blob.image[kLeft].v);
  return EstimatePoseFromPoints(uv, o.model_T, calibration.camera[kLeft].intrinsics);
}

}  // namespace

std::optional<std::string> PbvsController::Refuses(const Params& p, const Observables& o) {
  if (p.cameras == "stereo") {
    if (o.cameras < 2) return "cameras=stereo needs two cameras; the scenario has one";
    // an absolute-orientation fit: three points not on a line fix the pose
    if (o.points < 3) return "a stereo pose needs 3 or more points; the scenario gives " + std::to_string(o.points);
    return std::nullopt;
  }
  if (!o.target_points) return "a mono pose (PnP) needs the target's model; the scenario has none";
  // PnP of a planar target: IPPE takes four points or more
  if (o.points < 4) return "a mono pose (PnP) needs 4 or more points; the scenario gives " + std::to_string(o.points);
  return std::nullopt;
}

PbvsController::PbvsController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), cameras_(ParseCameras(params.cameras)) {
  ValidateConfig(params);
}

Eigen::VectorXd PbvsController::Features(const StereoBlobObservation& o) const {
  if (cameras_ == 1) return StackPoints(o, kLeft);
  const std::vector<Eigen::Vector3d> p_E = StereoPoints(o);
  Eigen::VectorXd s(3 * p_E.size());
  for (size_t i = 0; i < p_E.size(); ++i) s.segment<3>(3 * i) = p_E[i];
  return s;
}

Matrix6d PbvsController::EndEffectorToFrame(const StereoCalibration& calibration) const {
  return cameras_ == 1 ? TwistTransform(calibration.camera[kLeft].X_EC.inverse())
                       : Matrix6d::Identity();
}

Eigen::MatrixXd PbvsController::InteractionMatrix(const StereoBlobObservation&,
                                                  const StereoCalibration& calibration) const {
  return PoseInteraction(Eigen::Isometry3d::Identity()) * EndEffectorToFrame(calibration);
}

Eigen::VectorXd PbvsController::Error(const Eigen::VectorXd& s,
                                      const Eigen::VectorXd& s_star) const {
  RequireSameFeatureCount(s, s_star, "pbvs");
  return s - s_star;
}

Eigen::Isometry3d PbvsController::RelativePose(const StereoBlobObservation& current,
                                               const StereoBlobObservation& desired,
                                               const StereoCalibration& calibration) const {
  if (current.blobs.size() != desired.blobs.size()) {
    throw std::domain_error("pbvs: " + std::to_string(current.blobs.size()) + " points against " +
                            std::to_string(desired.blobs.size()) + " desired");
  }
  if (cameras_ == 2) return FitRigidMotion(StereoPoints(current), StereoPoints(desired));   // X_E*E
  // X_C*C = X_C*T X_TC
  return TargetInLeftCamera(desired, calibration) *
         TargetInLeftCamera(current, calibration).inverse();
}

ControlStep PbvsController::Compute(const StereoBlobObservation& current,
                                    const StereoBlobObservation& desired,
                                    const StereoCalibration& calibration) const {
  const Eigen::Isometry3d X_DC = RelativePose(current, desired, calibration);
  ControlStep step;
  step.features.resize(6);
  step.features << X_DC.translation(), RotationLog(X_DC.linear());
  step.error = step.features;   // s* = 0
  const Matrix6d M = EndEffectorToFrame(calibration);
  step.interaction = ChosenInteraction(PoseInteraction(X_DC) * M,
                                       PoseInteraction(Eigen::Isometry3d::Identity()) * M);
  SolveTwist(&step);
  return step;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<PbvsController>(
    "pbvs", "Chaumette & Hutchinson 2006 PBVS, s = (c*t_c, θu): v = −λ R^T t, ω = −λ θu"));
}  // namespace

}  // namespace servobench
