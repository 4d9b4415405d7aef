// weighted_blob2d: Cervera et al.'s 2D law (blob2d) with the line-angle rows of s − s*
// and L weighted by w: T = −Λ (W L)⁺ W (s − s*) / Δt, W = diag(1, 1, w, ...). w = 1 is
// blob2d itself; w = 0 servoes on the blob centroids alone (point IBVS on 4 points in two
// cameras), w in between trades the angles' leverage on rotation against pixel error.
// An out-of-tree law in one file: its Params, its class, one line to register it.

#include "controllers/blob2d.h"
#include "harness/plugin.h"

namespace {

class WeightedBlob2d : public servobench::Blob2dController {
 public:
  struct Params : servobench::Blob2dController::Params {
    double angle_weight = 1;   // w on every θ row
    template <typename V>
    void Describe(V& v) {
      servobench::Blob2dController::Params::Describe(v);
      v("angle_weight", angle_weight);
    }
    void Validate() const {
      servobench::Blob2dController::Params::Validate();
      servobench::Require(angle_weight >= 0 && angle_weight <= 10,
                          "angle_weight " + std::to_string(angle_weight) + " is out of range [0, 10]");
    }
  };

  WeightedBlob2d(const Params& p, double control_period_s)
      : Blob2dController(p, control_period_s), weight_(p.angle_weight) {}

  // s is (u, v, θ) per blob and camera: every third row is an angle
  Eigen::MatrixXd InteractionMatrix(const servobench::StereoBlobObservation& o,
                                    const servobench::StereoCalibration& calibration) const override {
    Eigen::MatrixXd L = Blob2dController::InteractionMatrix(o, calibration);
    for (Eigen::Index i = 2; i < L.rows(); i += 3) L.row(i) *= weight_;
    return L;
  }
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override {
    Eigen::VectorXd e = Blob2dController::Error(s, s_star);
    for (Eigen::Index i = 2; i < e.size(); i += 3) e[i] *= weight_;
    return e;
  }

 private:
  double weight_;
};

}  // namespace

SERVOBENCH_PLUGIN(registries) {
  registries.controllers.Register(servobench::LawEntryFor<WeightedBlob2d>(
      "weighted_blob2d", "blob2d with its line-angle rows weighted by angle_weight (example plug-in)"));
}
