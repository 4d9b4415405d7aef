#pragma once
// blob3d: position-based stereo servoing on oriented blobs (Cervera et al., §3.2). Per
// blob the 3D point p and the unit direction d of its axis, in the end-effector frame,
// with L = [−I, [p]×; 0, [d]×] (eq. 18), stacked over blobs (eq. 19).

#include "controllers/controller.h"

namespace servobench {

class Blob3dController : public Controller {
 public:
  using Params = TwistLawParams;
  using Controller::Controller;
  /// s = (p₁, d₁, p₂, d₂, …) (eq. 22).
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// Flips each current d to the side of its desired d (an axis has no direction).
  void Align(StereoBlobObservation* current, const StereoBlobObservation& desired) const override;
};

}  // namespace servobench
