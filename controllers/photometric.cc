#include "controllers/photometric.h"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "controllers/point_ibvs.h"
#include "controllers/registry.h"

namespace servobench {

cv::Mat GreyLevels(const cv::Mat& bgr, double smoothing_px) {
  if (bgr.type() != CV_8UC3) throw std::invalid_argument("GreyLevels: a CV_8UC3 image expected");
  cv::Mat grey8, grey;
  cv::cvtColor(bgr, grey8, cv::COLOR_BGR2GRAY);
  grey8.convertTo(grey, CV_64F);
  if (smoothing_px > 0) cv::GaussianBlur(grey, grey, cv::Size(), smoothing_px, smoothing_px, cv::BORDER_REFLECT);
  return grey;
}

cv::Mat LuminanceGradient(const cv::Mat& grey, bool along_u) {
  // correlation with the taps at offsets −3..3: (2047 Δ1 + 913 Δ2 + 112 Δ3) / 8418
  cv::Mat kernel = (cv::Mat_<double>(1, 7) << -112, -913, -2047, 0, 2047, 913, 112) / 8418.0;
  if (!along_u) kernel = kernel.t();
  cv::Mat gradient;
  cv::filter2D(grey, gradient, CV_64F, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  return gradient;
}

PhotometricController::PhotometricController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), params_(params), cameras_(ParseCameras(params.cameras)) {
  ValidateConfig(params);
}

ObservationNeeds PhotometricController::Needs(const Params& p) {
  return {true, p.depth == "dense" ? DepthNeed::kDense : DepthNeed::kScalar};
}

std::optional<std::string> PhotometricController::Refuses(const Params& p, const Observables& o) {
  if (p.cameras == "stereo" && o.cameras < 2) return "cameras=stereo needs two cameras; the scenario has one";
  return std::nullopt;
}

namespace {

// the images' pixels a law uses, checked against the law's border
void RequireImages(const StereoBlobObservation& o, int cameras, int border_px) {
  if (static_cast<int>(o.images.size()) < cameras) {
    throw std::domain_error("photometric: the observation has " + std::to_string(o.images.size()) +
                            " images for " + std::to_string(cameras) + " cameras");
  }
  for (int c = 0; c < cameras; ++c) {
    if (o.images[c].cols <= 2 * border_px || o.images[c].rows <= 2 * border_px) {
      throw std::domain_error("photometric: the image is no larger than twice the border");
    }
  }
}

}  // namespace

Eigen::VectorXd PhotometricController::Features(const StereoBlobObservation& o) const {
  RequireImages(o, cameras_, params_.border_px);
  std::vector<double> s;
  for (int c = 0; c < cameras_; ++c) {
    const cv::Mat grey = GreyLevels(o.images[c], params_.smoothing_px);
    for (int v = params_.border_px; v < grey.rows - params_.border_px; v += params_.stride_px) {
      for (int u = params_.border_px; u < grey.cols - params_.border_px; u += params_.stride_px) {
        s.push_back(grey.at<double>(v, u));
      }
    }
  }
  return Eigen::Map<const Eigen::VectorXd>(s.data(), static_cast<Eigen::Index>(s.size()));
}

Eigen::MatrixXd PhotometricController::InteractionMatrix(const StereoBlobObservation& o,
                                                         const StereoCalibration& calibration) const {
  RequireImages(o, cameras_, params_.border_px);
  const bool dense = params_.depth == "dense";
  if (dense && static_cast<int>(o.depth_m.size()) < cameras_) {
    throw std::domain_error("photometric: depth dense without the cameras' depth maps");
  }
  if (!dense && !(o.depth_prior_m > 0)) throw std::domain_error("photometric: no depth prior");
  std::vector<Eigen::Matrix<double, 1, 6>> rows;
  for (int c = 0; c < cameras_; ++c) {
    const CameraCalibration& camera = calibration.camera[c];
    const PinholeIntrinsics& k = camera.intrinsics;
    const Matrix6d M = TwistTransform(camera.X_EC.inverse());   // end-effector twist → camera twist
    const cv::Mat grey = GreyLevels(o.images[c], params_.smoothing_px);
    const cv::Mat Iu = LuminanceGradient(grey, true), Iv = LuminanceGradient(grey, false);
    for (int v = params_.border_px; v < grey.rows - params_.border_px; v += params_.stride_px) {
      for (int u = params_.border_px; u < grey.cols - params_.border_px; u += params_.stride_px) {
        const double Z = dense ? o.depth_m[c].at<float>(v, u) : o.depth_prior_m;
        if (!(Z > 0)) throw std::domain_error("photometric: a pixel with depth <= 0");
        // PointInteraction is fu, fv times L_x, L_y: so (∂I/∂u) (fu L_x) = ∇I_x L_x
        const Eigen::Matrix<double, 2, 6> L_xy = PointInteraction(Eigen::Vector2d(u, v), Z, k);
        rows.push_back(-(Iu.at<double>(v, u) * L_xy.row(0) + Iv.at<double>(v, u) * L_xy.row(1)) * M);
      }
    }
  }
  Eigen::MatrixXd L(rows.size(), 6);
  for (size_t i = 0; i < rows.size(); ++i) L.row(static_cast<Eigen::Index>(i)) = rows[i];
  return L;
}

Eigen::VectorXd PhotometricController::Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const {
  RequireSameFeatureCount(s, s_star, "photometric");
  return s - s_star;
}

Eigen::MatrixXd PhotometricController::Inverse(const Eigen::MatrixXd& L) const {
  const Eigen::MatrixXd H = L.transpose() * L;
  const Eigen::MatrixXd damped = H + params_.mu * Eigen::MatrixXd(H.diagonal().asDiagonal());
  return damped.ldlt().solve(L.transpose());
}

ControlStep PhotometricController::Compute(const StereoBlobObservation& current,
                                           const StereoBlobObservation& desired,
                                           const StereoCalibration& calibration) const {
  RequireImages(desired, cameras_, params_.border_px);
  // held, so that no other image can take the address the cache is keyed on
  if (desired_image_.data != desired.images[0].data) {
    desired_image_ = desired.images[0];
    desired_features_ = Features(desired);
    desired_interaction_.resize(0, 6);
  }
  if (desired_interaction_.rows() == 0) {
    desired_interaction_ = InteractionMatrix(desired, calibration);
    desired_inverse_.resize(0, 0);
  }
  ControlStep step;
  step.features = Features(current);
  step.error = Error(step.features, desired_features_);
  if (params_.interaction == "desired") {
    // L, its inverse, rank and condition are the episode's: computed once
    if (desired_inverse_.size() == 0) {
      desired_inverse_ = Inverse(desired_interaction_);
      RankAndCondition(desired_interaction_, &desired_rank_, &desired_condition_);
    }
    step.rank = desired_rank_;
    step.condition = desired_condition_;
    step.twist_E = -(Gains(step.error).asDiagonal() * (desired_inverse_ * step.error)) / control_period_s();
    return step;
  }
  step.interaction = ChosenInteraction(
      [&](const StereoBlobObservation& o) -> Eigen::MatrixXd {
        return &o == &desired ? desired_interaction_ : InteractionMatrix(o, calibration);
      },
      current, desired);
  SolveTwist(&step);
  return step;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<PhotometricController>(
    "photometric", "Collewet & Marchand 2011: photometric servoing, L_I = −(∇I_x L_x + ∇I_y L_y), LM-like law"));
}  // namespace

}  // namespace servobench
