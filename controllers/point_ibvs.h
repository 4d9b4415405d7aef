#pragma once
// point_ibvs: classic image-based visual servoing on points (Espiau, Chaumette & Rives
// 1992, "A new approach to visual servoing in robotics", IEEE T-RA 8(3); Chaumette &
// Hutchinson 2006, "Visual servo control part I: basic approaches", IEEE RAM 13(4),
// eqs. 4–5 (e = s − s*, v_c = −λ L̂⁺ e) and eq. 11 (the point's interaction matrix)).
// s: each dot's centroid (u, v) in pixels; per point, for the camera twist (v, ω) in C,
//   L = diag(fu, fv) [−1/Z, 0, x/Z, xy, −(1 + x²), y; 0, −1/Z, y/Z, 1 + y², −xy, −x]
// with (x, y) its normalised coordinates and Z its depth in C. Each camera block is moved
// to the end-effector frame by its screw transform, L_E = L_C TwistTransform(X_CE), as
// blob2d does; stereo stacks both cameras' blocks (left points, then right points).
// The depth Z, the part of L the image does not give, is a parameter:
//   "goal"   each point's depth at the desired pose, from the desired observation (its
//            true points where the scenario gives them, else its stereo points). The
//            default: L̂ at the current features with constant goal depths, the usual
//            choice where no depth is measured (Corke's IBVS with a fixed Z; with
//            interaction "desired" it is C&H 2006's L̂ = L_e*, ViSP's DESIRED).
//   "stereo" the current stereo points p_E (a stereo observation only)
//   "truth"  the scenario's true points (true_p_E): the ideal, measured depth
// With "goal", InteractionMatrix(o) alone takes o's own depths; Compute takes the goal's.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "controllers/controller.h"
#include "controllers/observables.h"

namespace servobench {

enum class PointDepth { kGoal, kStereo, kTruth };
/// "goal", "stereo" or "truth"; throws ConfigError otherwise.
PointDepth ParsePointDepth(const std::string& name);

/// "mono" → 1, "stereo" → 2 (the cameras a point or pose law uses); throws ConfigError.
int ParseCameras(const std::string& name);
/// Throws std::domain_error for a mono observation (o.cameras == 1) to a stereo variant.
void RequireStereoObservation(const StereoBlobObservation& o, const char* law);

/// The 2×6 interaction matrix of a point's pixel (u, v) for the camera's own twist (v, ω)
/// in its frame (C&H 2006, eq. 11, scaled to pixels); Z: the point's depth in the camera.
Eigen::Matrix<double, 2, 6> PointInteraction(const Eigen::Vector2d& uv, double Z,
                                             const PinholeIntrinsics& k);

/// The points, in E, whose depths a point law takes from observation o: its true points
/// (kTruth), its stereo points (kStereo), or for kGoal the best o has (true, else stereo).
/// Throws std::domain_error where o has none of the kind asked for.
std::vector<Eigen::Vector3d> DepthPoints(const StereoBlobObservation& o, PointDepth depth);

/// The centroids (u, v) of every blob in camera c, stacked.
Eigen::VectorXd StackPoints(const StereoBlobObservation& o, int c);

class PointIbvsController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string cameras = "mono";   // "mono": the left camera; "stereo": both, stacked
    std::string depth = "goal";     // Z of L: "goal", "stereo" or "truth" (above)

    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("cameras", cameras, "the left camera alone, or both stacked; mono | stereo");
      v("depth", depth, "the points' depths Z in L: the goal's, stereo estimates or true; goal | stereo | truth");
    }
  };
  PointIbvsController(const Params& params, double control_period_s);
  /// Why it cannot work on what a scenario observes (observables.h), or nullopt.
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);

  /// s = (u, v) of every blob in the left camera, then (stereo) in the right.
  /// Throws std::domain_error for a mono observation to the stereo variant.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// L (2 × points × cameras, 6) for the end-effector twist, at o's own depths.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// The base law; with depth "goal" every L takes the desired observation's depths.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  Eigen::MatrixXd Interaction(const StereoBlobObservation& o, const StereoCalibration& calibration,
                              const std::vector<Eigen::Vector3d>& depth_points_E) const;
  int cameras_;   // 1 or 2
  PointDepth depth_;
};

/// Throws std::domain_error unless s and s_star have one size (one set of points).
void RequireSameFeatureCount(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star,
                             const char* law);

}  // namespace servobench
