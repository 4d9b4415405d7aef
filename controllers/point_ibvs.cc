#include "controllers/point_ibvs.h"

#include <stdexcept>

#include "controllers/registry.h"

namespace servobench {

PointDepth ParsePointDepth(const std::string& name) {
  if (name == "goal") return PointDepth::kGoal;
  if (name == "stereo") return PointDepth::kStereo;
  if (name == "truth") return PointDepth::kTruth;
  throw ConfigError("unknown depth '" + name + "' (known: goal, stereo, true)");
}

int ParseCameras(const std::string& name) {
  if (name == "mono") return 1;
  if (name == "stereo") return 2;
  throw ConfigError("unknown cameras '" + name + "' (known: mono, stereo)");
}

void RequireStereoObservation(const StereoBlobObservation& o, const char* law) {
  if (o.cameras != 2) {
    throw std::domain_error(std::string(law) + ": a mono observation (" +
                            std::to_string(o.cameras) + " camera) to a law that needs stereo");
  }
}

void RequireSameFeatureCount(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star,
                             const char* law) {
  if (s.size() != s_star.size()) {
    throw std::domain_error(std::string(law) + ": " + std::to_string(s.size()) +
                            " features against " + std::to_string(s_star.size()) + " desired");
  }
}

Eigen::Matrix<double, 2, 6> PointInteraction(const Eigen::Vector2d& uv, double Z,
                                             const PinholeIntrinsics& k) {
  const Eigen::Vector2d xy = k.Normalize(uv);
  const double x = xy.x(), y = xy.y();
  Eigen::Matrix<double, 2, 6> L;
  L.row(0) << -1 / Z, 0, x / Z, x * y, -(1 + x * x), y;
  L.row(1) << 0, -1 / Z, y / Z, 1 + y * y, -x * y, -x;
  L.row(0) *= k.fu;
  L.row(1) *= k.fv;
  return L;
}

std::vector<Eigen::Vector3d> DepthPoints(const StereoBlobObservation& o, PointDepth depth) {
  const bool has_true = !o.true_p_E.empty();
  if (depth == PointDepth::kTruth || (depth == PointDepth::kGoal && has_true)) {
    if (o.true_p_E.size() != o.blobs.size()) {
      throw std::domain_error("depth 'true': the observation has " +
                              std::to_string(o.true_p_E.size()) + " true points for " +
                              std::to_string(o.blobs.size()) + " blobs");
    }
    return o.true_p_E;
  }
  if (o.cameras != 2) {
    throw std::domain_error(std::string("depth '") +
                            (depth == PointDepth::kGoal ? "goal" : "stereo") +
                            "': a mono observation has no stereo points" +
                            (depth == PointDepth::kGoal ? " and this one no true points" : ""));
  }
  std::vector<Eigen::Vector3d> p_E;
  for (const StereoBlob& blob : o.blobs) p_E.push_back(blob.p_E);
  return p_E;
}

Eigen::VectorXd StackPoints(const StereoBlobObservation& o, int c) {
  const int n = static_cast<int>(o.blobs.size());
  Eigen::VectorXd s(2 * n);
  for (int i = 0; i < n; ++i) s.segment<2>(2 * i) << o.blobs[i].image[c].u, o.blobs[i].image[c].v;
  return s;
}

std::optional<std::string> PointIbvsController::Refuses(const Params& p, const Observables& o) {
  // three points are the fewest whose 2n rows can give L rank 6
  if (o.points < 3) return "point IBVS needs 3 or more image points; the scenario gives " + std::to_string(o.points);
  if (p.cameras == "stereo" && o.cameras < 2) return "cameras=stereo needs two cameras; the scenario has one";
  if (p.depth == "stereo" && o.cameras < 2) return "depth=stereo needs two cameras; the scenario has one";
  if (p.depth == "truth" && !o.target_points) return "depth=truth needs the target's true points; the scenario has none";
  return std::nullopt;
}

PointIbvsController::PointIbvsController(const Params& params, double control_period_s)
    : Controller(params, control_period_s),
      cameras_(ParseCameras(params.cameras)),
      depth_(ParsePointDepth(params.depth)) {
  ValidateConfig(params);
}

Eigen::VectorXd PointIbvsController::Features(const StereoBlobObservation& o) const {
  if (cameras_ == 1) return StackPoints(o, kLeft);
  RequireStereoObservation(o, "point_ibvs");
  Eigen::VectorXd s(4 * o.blobs.size());
  s << StackPoints(o, kLeft), StackPoints(o, kRight);
  return s;
}

Eigen::MatrixXd PointIbvsController::Interaction(
    const StereoBlobObservation& o, const StereoCalibration& calibration,
    const std::vector<Eigen::Vector3d>& depth_points_E) const {
  const int n = static_cast<int>(o.blobs.size());
  if (static_cast<int>(depth_points_E.size()) != n) {
    throw std::domain_error("point_ibvs: " + std::to_string(depth_points_E.size()) +
                            " depths for " + std::to_string(n) + " points");
  }
  if (cameras_ == 2) RequireStereoObservation(o, "point_ibvs");
  Eigen::MatrixXd L(2 * n * cameras_, 6);
  for (int c = 0; c < cameras_; ++c) {
    const CameraCalibration& camera = calibration.camera[c];
    const Eigen::Isometry3d X_CE = camera.X_EC.inverse();
    const Matrix6d M = TwistTransform(X_CE);   // end-effector twist → camera twist
    for (int i = 0; i < n; ++i) {
      const BlobImageFeature& f = o.blobs[i].image[c];
      const double Z = (X_CE * depth_points_E[i]).z();
      if (!(Z > 0)) {
        throw std::domain_error("point_ibvs: point " + std::to_string(i) + " has depth <= 0");
      }
      L.block<2, 6>(2 * (c * n + i), 0) =
          PointInteraction(Eigen::Vector2d(f.u, f.v), Z, camera.intrinsics) * M;
    }
  }
  return L;
}

Eigen::MatrixXd PointIbvsController::InteractionMatrix(const StereoBlobObservation& o,
                                                       const StereoCalibration& calibration) const {
  return Interaction(o, calibration, DepthPoints(o, depth_));
}

Eigen::VectorXd PointIbvsController::Error(const Eigen::VectorXd& s,
                                           const Eigen::VectorXd& s_star) const {
  RequireSameFeatureCount(s, s_star, "point_ibvs");
  return s - s_star;
}

ControlStep PointIbvsController::Compute(const StereoBlobObservation& current,
                                         const StereoBlobObservation& desired,
                                         const StereoCalibration& calibration) const {
  if (depth_ != PointDepth::kGoal) return Controller::Compute(current, desired, calibration);
  const std::vector<Eigen::Vector3d> goal_points_E = DepthPoints(desired, PointDepth::kGoal);
  ControlStep step;
  step.features = Features(current);
  step.error = Error(step.features, Features(desired));
  step.interaction = ChosenInteraction(
      [&](const StereoBlobObservation& o) { return Interaction(o, calibration, goal_points_E); },
      current, desired);
  SolveTwist(&step);
  return step;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<PointIbvsController>(
    "point_ibvs", "Espiau et al. 1992, Chaumette & Hutchinson 2006: point IBVS, eqs. 5, 11"));
}  // namespace

}  // namespace servobench
