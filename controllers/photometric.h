#pragma once
// photometric: direct photometric visual servoing (Collewet & Marchand 2011,
// "Photometry-based visual servoing", IEEE T-RO 27(4), 828–834). The features are the
// luminances of the image's pixels themselves, s = I (every pixel of the image but a
// border, at a stride), and the error e = I − I* against the image at the goal: no
// features are extracted, no matching is done.
//
// Under the temporal luminance constancy of a Lambertian scene, each pixel's luminance
// moves as
//   L_I = −(∇I_x L_x + ∇I_y L_y)                                     (the paper's L_I)
// with ∇I_x, ∇I_y the image gradient in normalised coordinates (fu ∂I/∂u, fv ∂I/∂v) and
// L_x, L_y the two rows of the point's interaction matrix at the pixel's normalised
// (x, y) and depth Z (point_ibvs.h). Z is the scalar prior, the target's depth at the
// goal (depth "prior", as the paper takes Z = Z* for every pixel), or the rendered depth
// map (depth "dense": privileged, the record says so). Each camera's rows are moved to
// the end-effector twist by its screw transform; "stereo" stacks both cameras.
//
// The law is the paper's Levenberg–Marquardt-like one,
//   T = −Λ (H + μ diag(H))⁻¹ L_Iᵀ (I − I*) / Δt,   H = L_Iᵀ L_I,
// with L_I at the desired image by default (the paper's choice, and ViSP's tutorial:
// computed once per episode), Λ per control cycle as every law here.
//
// Grey levels: OpenCV's BGR→grey, I = 0.299 R + 0.587 G + 0.114 B, in [0, 255], after a
// Gaussian smoothing of σ smoothing_px (0: none, as the paper). The gradient is ViSP's
// derivative filter (vpImageFilter::derivativeFilterX/Y, used by vpFeatureLuminance):
//   ∂I/∂u ≈ (2047 (I₊₁ − I₋₁) + 913 (I₊₂ − I₋₂) + 112 (I₊₃ − I₋₃)) / 8418,
// a 7-tap derivative of unit gain on a ramp. The border (border_px, at least the filter's
// 3 px) is left out, as ViSP's bord.

#include <optional>
#include <string>

#include <Eigen/Core>

#include "controllers/controller.h"
#include "controllers/observables.h"

namespace servobench {

/// The grey image of a BGR image (CV_8UC3) as CV_64F in [0, 255], smoothed by a Gaussian
/// of σ smoothing_px (0: not smoothed).
cv::Mat GreyLevels(const cv::Mat& bgr, double smoothing_px);
/// ViSP's 7-tap derivative of a CV_64F image along u (dx) or v (dy), in grey levels per pixel.
cv::Mat LuminanceGradient(const cv::Mat& grey, bool along_u);

class PhotometricController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string cameras = "mono";   // "mono": the left camera; "stereo": both, stacked
    std::string depth = "prior";    // Z of L_I: the goal's scalar prior, or the rendered depth map
    double mu = 0.01;               // μ of the Levenberg–Marquardt-like law
    int border_px = 10;             // pixels left out at each side
    int stride_px = 1;              // every stride-th pixel in u and v
    double smoothing_px = 0;        // σ of the Gaussian smoothing before the gradient

    Params() { interaction = "desired"; }
    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("cameras", cameras, "the left camera alone, or both stacked; mono | stereo");
      v("depth", depth, "the depth Z of L_I: the goal's scalar prior, or the rendered depth (privileged); prior | dense");
      v("mu", mu, "μ of the Levenberg–Marquardt-like law (H + μ diag H)⁻¹; [0, 100]");
      v("border_px", border_px, "pixels left out at each side of the image; [3, 1000], less than half the image");
      v("stride_px", stride_px, "every stride-th pixel in u and v is a feature; [1, 64]");
      v("smoothing_px", smoothing_px, "σ of a Gaussian smoothing before the gradient, px (0: none); [0, 20]");
    }
  };
  PhotometricController(const Params& params, double control_period_s);
  static ObservationNeeds Needs(const Params& params);
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);

  /// s: the grey level of each pixel used, left camera then (stereo) right.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// L_I (one row per pixel used) for the end-effector twist, at o's images and depths.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// (H + μ diag(H))⁻¹ Lᵀ, H = Lᵀ L.
  Eigen::MatrixXd Inverse(const Eigen::MatrixXd& L) const override;
  /// The base law, with the desired image's features and L computed once per episode; with
  /// L at the desired image (the default) its inverse, rank and condition too, and the
  /// step's `interaction` left empty (L has a row per pixel: not copied every cycle).
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  Params params_;
  int cameras_;
  // the desired image's s* and L_I, computed on the first cycle: the desired observation
  // does not change within an episode, and one law serves one episode
  mutable cv::Mat desired_image_;
  mutable Eigen::VectorXd desired_features_;
  mutable Eigen::MatrixXd desired_interaction_;
  mutable Eigen::MatrixXd desired_inverse_;   // (H + μ diag H)⁻¹ Lᵀ at the desired image
  mutable int desired_rank_ = 0;
  mutable double desired_condition_ = 0;
};

}  // namespace servobench
