#pragma once
// blob2d: image-based stereo servoing on oriented blobs (Cervera et al., §3.1). Per
// camera and blob the features (u, v, θ); the point rows are the pixel-scaled point
// interaction matrix of that camera, the θ row needs the blob's 3D line, which stereo
// gives as the intersection of this camera's interpretation plane with the *other*
// camera's (a camera's own plane passes through its centre and fixes no depth). Each
// camera block is moved to the end-effector frame by its screw transform (eqs. 13–14).
// Written for any rig geometry; on a parallel rig it reduces to the paper's eq. 11
// (with the erratum on its first two rows corrected).

#include <Eigen/Core>

#include "controllers/controller.h"
#include "controllers/observables.h"

namespace servobench {

/// The 3×6 interaction matrix of (u, v, θ) for the camera's own twist (v, ω) in its frame.
/// p_C: the blob's 3D point (stereo) in this camera's frame, whose depth feeds the point
/// rows; m_C: the other camera's interpretation-plane normal, in this camera's frame. As
/// in the paper (eqs. 7–12), the θ row takes the blob's 3D axis as the line where this
/// camera's own plane (from f) meets the other camera's plane laid through p_C.
Eigen::Matrix<double, 3, 6> OrientedBlobInteraction(const BlobImageFeature& f,
                                                    const PinholeIntrinsics& k,
                                                    const Eigen::Vector3d& p_C,
                                                    const Eigen::Vector3d& m_C);

/// (u, v, θ) of every blob in the left camera, then of every blob in the right (eq. 21).
Eigen::VectorXd StackImageFeatures(const StereoBlobObservation& o);
/// s − s* of stacked image features, θ differences wrapped to (−π/2, π/2].
Eigen::VectorXd ImageFeatureError(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star);

class Blob2dController : public Controller {
 public:
  struct Params : TwistLawParams {
    // the unit of the line-angle features: "deg" or "rad". It sets how the law's least
    // squares weighs an angle error against pixel errors. The paper's vision boards gave
    // orientations in degrees (±1°), and only degrees reproduce its 2D results: with
    // radians the rotation seen through the line angles alone counts ~57x less.
    std::string angle_unit = "deg";

    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("angle_unit", angle_unit, "unit of the line-angle features, which weighs them against pixels; deg | rad");
    }
    static std::vector<FlagAlias> Flags() {
      std::vector<FlagAlias> flags = TwistLawParams::Flags();
      flags.push_back(PathFlag("--angle-unit", "controller.angle_unit", "unit of the line-angle features: deg (default) | rad"));
      return flags;
    }
  };
  Blob2dController(const Params& params, double control_period_s);
  /// Why it cannot work on what a scenario observes (observables.h), or nullopt.
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);
  /// s = (u, v, θ) of every blob in the left camera, then of every blob in the right
  /// (eq. 21), θ in the configured angle unit.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;

 private:
  double angle_scale_;   // θ feature units per radian
};

}  // namespace servobench
