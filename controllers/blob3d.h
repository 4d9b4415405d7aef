#pragma once
// blob3d: position-based stereo servoing on oriented blobs (Cervera et al., §3.2). Per
// blob the 3D point p and the unit direction d of its axis, in the end-effector frame,
// with L = [−I, [p]×; 0, [d]×] (eq. 18), stacked over blobs (eq. 19).

#include <optional>
#include <string>

#include "controllers/controller.h"
#include "controllers/observables.h"

namespace servobench {

class Blob3dController : public Controller {
 public:
  using Params = TwistLawParams;
  using Controller::Controller;
  /// A stereo law on oriented blobs (its d is a blob's axis): nullopt only for those.
  static std::optional<std::string> Refuses(const Params&, const Observables& o) {
    if (o.cameras < 2) return std::string("blob3d is a stereo law; the scenario has one camera");
    if (!o.oriented_blobs) return std::string("blob3d needs oriented blobs (their axes d); the scenario's points have none");
    return std::nullopt;
  }
  /// s = (p₁, d₁, p₂, d₂, …) (eq. 22).
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// Flips each current d to the side of its desired d (an axis has no direction).
  void Align(StereoBlobObservation* current, const StereoBlobObservation& desired) const override;
};

}  // namespace servobench
