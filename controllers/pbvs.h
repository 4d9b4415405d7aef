#pragma once
// pbvs: position-based visual servoing (Chaumette & Hutchinson 2006, "Visual servo
// control part I: basic approaches", IEEE RAM 13(4), § "Position-Based Visual Servo",
// the second choice of features, for which the camera centre moves on a straight line):
//   s = (c*t_c, θu), s* = 0, e = s,   L_e = [c*R_c, 0; 0, L_θu],
//   v_c = −λ c*R_cᵀ c*t_c,   ω_c = −λ θu
// where c*X_c = (c*R_c, c*t_c) is the current camera frame C in the desired one C*, and
// θu the rotation vector of c*R_c. The twist is −Λ L_e⁻¹ e / Δt with L_e⁻¹ computed
// exactly: L_θu θu = θu, so L_e⁻¹ e is the formula above, with no approximation.
// L_θu, for our convention (ω the camera's angular velocity in C, c*R_c ← c*R_c exp([ω]×dt)):
//   L_θu = I + θ/2 [u]× + (1 − sinc θ / sinc²(θ/2)) [u]×²   (the inverse right Jacobian
// of SO(3)). C&H print −θ/2 [u]×, which is this matrix for the inverse rotation (ω
// expressed in C*); the finite-difference test fixes the sign. The law is the same:
// either matrix maps θu to itself.
// The pose, by `cameras`:
//   "mono"   C is the left camera: X_CT and X_C*T of the target from its dots and model
//            (o.model_T) by perspective-n-point (perception/pose.h), c*X_c = X_C*T X_CT⁻¹;
//            the camera twist is moved to E by TwistTransform(X_EC), so the *left camera's*
//            centre goes straight.
//   "stereo" C is the rig frame E itself: the desired and current stereo points p_E are
//            fitted by absolute orientation (FitRigidMotion: Umeyama 1991 / Horn 1987),
//            giving e*X_e directly, no model needed; E's origin goes straight.
// `interaction`: "current" is L_e above; "desired" is L_e at e = 0 (identity blocks,
// then v_c = −λ c*t_c); "mean" their average.

#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "controllers/controller.h"
#include "controllers/observables.h"

namespace servobench {

/// L_θu (3×3): d(θu)/dt = L_θu ω for θu the rotation vector of R and R ← R exp([ω]× dt)
/// (ω in R's moving frame). Exact for θ in [0, π].
Eigen::Matrix3d RotationVectorInteraction(const Eigen::Vector3d& theta_u);

/// L_e (6×6) of s = (t, θu) of X_DC, the current frame C in the desired D, for C's own
/// twist: [R_DC, 0; 0, L_θu].
Matrix6d PoseInteraction(const Eigen::Isometry3d& X_DC);

class PbvsController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string cameras = "mono";   // "mono": left camera and model; "stereo": both, no model

    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("cameras", cameras, "the pose from the left camera and the model, or from both cameras' stereo points; mono | stereo");
    }
  };
  PbvsController(const Params& params, double control_period_s);
  /// Why it cannot work on what a scenario observes (observables.h), or nullopt.
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);

  /// What one observation gives the pose from (the law's s needs two, see Compute): mono,
  /// the dots' (u, v) in the left image; stereo, their stereo points p_E, stacked.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// L_e at zero error (o taken as its own goal), for the end-effector twist.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  /// s − s* of Features (a difference of measurements, not the law's error).
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// The pose X_DC of the current frame C (mono: left camera; stereo: E) in its desired
  /// place D. Throws std::domain_error where no pose can be had (a mono observation to
  /// stereo, no model, fewer than 4 dots mono or 3 stereo, degenerate points).
  Eigen::Isometry3d RelativePose(const StereoBlobObservation& current,
                                 const StereoBlobObservation& desired,
                                 const StereoCalibration& calibration) const;
  /// features = error = (c*t_c, θu), interaction = L_e for the end-effector twist.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  /// The screw transform from the end-effector twist to C's: TwistTransform(X_CE), mono.
  Matrix6d EndEffectorToFrame(const StereoCalibration& calibration) const;
  int cameras_;   // 1 or 2
};

}  // namespace servobench
