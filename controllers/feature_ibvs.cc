#include "controllers/feature_ibvs.h"

#include <algorithm>
#include <stdexcept>

#include "controllers/point_ibvs.h"
#include "controllers/registry.h"
#include "perception/stereo.h"

namespace servobench {

void FeatureIbvsController::Params::Validate() const {
  TwistLawParams::Validate();
  Require(model != "fundamental" || min_inliers >= 8, "min_inliers: the fundamental matrix needs at least 8");
  Require(depth != "stereo" || cameras == "stereo", "depth: stereo needs cameras stereo");
}

FeatureIbvsController::FeatureIbvsController(const Params& params, double control_period_s)
    : Controller(params, control_period_s),
      params_(params),
      detector_(ParseKeypointDetector(params.detector)),
      model_(ParseGeometricModel(params.model)),
      cameras_(ParseCameras(params.cameras)) {
  ValidateConfig(params);
}

ObservationNeeds FeatureIbvsController::Needs(const Params&) { return {true, DepthNeed::kScalar}; }

std::optional<std::string> FeatureIbvsController::Refuses(const Params& p, const Observables& o) {
  if (p.cameras == "stereo" && o.cameras < 2) return "cameras=stereo needs two cameras; the scenario has one";
  if (p.model == "homography" && !o.planar_target) {
    return "model=homography needs a planar target; the scenario's is not (model=fundamental)";
  }
  return std::nullopt;
}

namespace {

void RequireImage(const StereoBlobObservation& o, int c) {
  if (static_cast<int>(o.images.size()) <= c || o.images[c].empty()) {
    throw std::domain_error("feature_ibvs: the observation has no image of camera " + std::to_string(c));
  }
}

}  // namespace

const Keypoints& FeatureIbvsController::DesiredKeypoints(const StereoBlobObservation& desired, int c) const {
  RequireImage(desired, c);
  if (desired_image_[c].data != desired.images[c].data) {
    desired_image_[c] = desired.images[c];
    desired_keypoints_[c] = DetectKeypoints(desired.images[c], detector_, params_.max_features);
  }
  return desired_keypoints_[c];
}

std::vector<KeypointMatch> FeatureIbvsController::Matched(const Keypoints& seen, const Keypoints& wanted, int c) const {
  const std::vector<KeypointMatch> matches = MatchKeypoints(seen, wanted, params_.ratio);
  std::vector<KeypointMatch> inliers = GeometricInliers(seen, wanted, matches, model_, params_.ransac_px);
  if (static_cast<int>(inliers.size()) < params_.min_inliers) {
    throw LawFailure("too_few_inliers", "feature_ibvs (" + params_.detector + "): " + std::to_string(inliers.size()) +
                                            " inliers of " + std::to_string(matches.size()) + " matches in camera " +
                                            std::to_string(c) + ", fewer than min_inliers " +
                                            std::to_string(params_.min_inliers));
  }
  return inliers;
}

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> FeatureIbvsController::Inliers(
    const StereoBlobObservation& current, const StereoBlobObservation& desired, int c) const {
  RequireImage(current, c);
  const Keypoints& wanted = DesiredKeypoints(desired, c);
  const Keypoints seen = DetectKeypoints(current.images[c], detector_, params_.max_features);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  for (const KeypointMatch& m : Matched(seen, wanted, c)) pairs.emplace_back(seen.uv[m.a], wanted.uv[m.b]);
  return pairs;
}

Eigen::VectorXd FeatureIbvsController::Features(const StereoBlobObservation& o) const {
  std::vector<double> s;
  for (int c = 0; c < cameras_; ++c) {
    RequireImage(o, c);
    for (const Eigen::Vector2d& uv : DetectKeypoints(o.images[c], detector_, params_.max_features).uv) {
      s.push_back(uv.x());
      s.push_back(uv.y());
    }
  }
  return Eigen::Map<const Eigen::VectorXd>(s.data(), static_cast<Eigen::Index>(s.size()));
}

namespace {

// the rows of point IBVS for points uv of camera `camera` at depths Z, in the E twist
Eigen::MatrixXd PointRows(const std::vector<Eigen::Vector2d>& uv, const std::vector<double>& Z,
                          const CameraCalibration& camera) {
  const Matrix6d M = TwistTransform(camera.X_EC.inverse());
  Eigen::MatrixXd L(2 * uv.size(), 6);
  for (size_t i = 0; i < uv.size(); ++i) {
    L.block<2, 6>(2 * static_cast<Eigen::Index>(i), 0) = PointInteraction(uv[i], Z[i], camera.intrinsics) * M;
  }
  return L;
}

// blocks of rows, one under the other
Eigen::MatrixXd StackRows(const std::vector<Eigen::MatrixXd>& blocks) {
  Eigen::Index rows = 0;
  for (const Eigen::MatrixXd& b : blocks) rows += b.rows();
  Eigen::MatrixXd L(rows, 6);
  rows = 0;
  for (const Eigen::MatrixXd& b : blocks) {
    L.middleRows(rows, b.rows()) = b;
    rows += b.rows();
  }
  return L;
}

}  // namespace

Eigen::MatrixXd FeatureIbvsController::InteractionMatrix(const StereoBlobObservation& o,
                                                         const StereoCalibration& calibration) const {
  if (!(o.depth_prior_m > 0)) throw std::domain_error("feature_ibvs: no depth prior");
  std::vector<Eigen::MatrixXd> blocks;
  for (int c = 0; c < cameras_; ++c) {
    RequireImage(o, c);
    const std::vector<Eigen::Vector2d> uv = DetectKeypoints(o.images[c], detector_, params_.max_features).uv;
    blocks.push_back(PointRows(uv, std::vector<double>(uv.size(), o.depth_prior_m), calibration.camera[c]));
  }
  return StackRows(blocks);
}

Eigen::VectorXd FeatureIbvsController::Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const {
  RequireSameFeatureCount(s, s_star, "feature_ibvs");
  return s - s_star;
}

std::vector<double> FeatureIbvsController::StereoDepths(const Keypoints& left, const Keypoints& right,
                                                        const std::vector<KeypointMatch>& inliers,
                                                        const StereoCalibration& calibration, double fallback) const {
  const CameraCalibration& l = calibration.camera[kLeft];
  const CameraCalibration& r = calibration.camera[kRight];
  const Eigen::Isometry3d X_LR = l.X_EC.inverse() * r.X_EC;
  // the epipolar line of a left pixel in the right image, in normalised coordinates:
  // x_Rᵀ E x_L = 0 with E = [t_RL]× R_RL, the believed calibration's
  const Eigen::Matrix3d R_RL = X_LR.linear().transpose();
  const Eigen::Vector3d t_RL = -R_RL * X_LR.translation();
  Eigen::Matrix3d t_cross;
  t_cross << 0, -t_RL.z(), t_RL.y(), t_RL.z(), 0, -t_RL.x(), -t_RL.y(), t_RL.x(), 0;
  const Eigen::Matrix3d E = t_cross * R_RL;
  std::vector<double> depth_of_left(left.uv.size(), 0);   // 0: no partner
  for (const KeypointMatch& m : MatchKeypoints(left, right, params_.ratio)) {
    const Eigen::Vector3d line = E * l.intrinsics.Normalize(left.uv[m.a]).homogeneous();
    const double distance_px =
        r.intrinsics.fu * std::abs(line.dot(r.intrinsics.Normalize(right.uv[m.b]).homogeneous())) / line.head<2>().norm();
    if (distance_px > 2) continue;
    const Eigen::Vector3d p_L = TriangulateMidpoint(l.intrinsics, r.intrinsics, X_LR, left.uv[m.a], right.uv[m.b]);
    if (p_L.z() > 0) depth_of_left[m.a] = p_L.z();
  }
  std::vector<double> found;
  for (double z : depth_of_left) {
    if (z > 0) found.push_back(z);
  }
  if (!found.empty()) {
    std::nth_element(found.begin(), found.begin() + found.size() / 2, found.end());
    fallback = found[found.size() / 2];
  }
  std::vector<double> Z;
  for (const KeypointMatch& m : inliers) Z.push_back(depth_of_left[m.a] > 0 ? depth_of_left[m.a] : fallback);
  return Z;
}

ControlStep FeatureIbvsController::Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                                           const StereoCalibration& calibration) const {
  const double prior = desired.depth_prior_m;
  if (!(prior > 0)) throw std::domain_error("feature_ibvs: no depth prior");
  // each camera's keypoints detected once a cycle: matched to the desired ones and, for
  // stereo depth, the left to the right
  Keypoints seen[2];
  std::vector<KeypointMatch> inliers[2];
  for (int c = 0; c < cameras_; ++c) {
    RequireImage(current, c);
    seen[c] = DetectKeypoints(current.images[c], detector_, params_.max_features);
    inliers[c] = Matched(seen[c], DesiredKeypoints(desired, c), c);
  }
  std::vector<double> s, s_star;
  std::vector<Eigen::MatrixXd> at_current, at_desired;
  for (int c = 0; c < cameras_; ++c) {
    const Keypoints& wanted = DesiredKeypoints(desired, c);
    std::vector<Eigen::Vector2d> now, goal;
    for (const KeypointMatch& m : inliers[c]) {
      now.push_back(seen[c].uv[m.a]);
      goal.push_back(wanted.uv[m.b]);
      s.insert(s.end(), {now.back().x(), now.back().y()});
      s_star.insert(s_star.end(), {goal.back().x(), goal.back().y()});
    }
    const std::vector<double> Z = params_.depth == "stereo" && c == kLeft
                                      ? StereoDepths(seen[kLeft], seen[kRight], inliers[kLeft], calibration, prior)
                                      : std::vector<double>(now.size(), prior);
    at_current.push_back(PointRows(now, Z, calibration.camera[c]));
    at_desired.push_back(PointRows(goal, std::vector<double>(goal.size(), prior), calibration.camera[c]));
  }
  ControlStep step;
  step.features = Eigen::Map<const Eigen::VectorXd>(s.data(), static_cast<Eigen::Index>(s.size()));
  step.error = step.features - Eigen::Map<const Eigen::VectorXd>(s_star.data(), static_cast<Eigen::Index>(s_star.size()));
  step.interaction = ChosenInteraction(StackRows(at_current), StackRows(at_desired));
  SolveTwist(&step);
  return step;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<FeatureIbvsController>(
    "feature_ibvs", "keypoints (ORB, AKAZE, SIFT) matched to the desired image, ratio test, RANSAC, point IBVS "
                    "(Chaumette & Hutchinson 2006, eq. 11)"));
}  // namespace

}  // namespace servobench
