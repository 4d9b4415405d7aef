#pragma once
// partitioned: image-based servoing with the optical-axis motions taken out of the point
// law (Corke & Hutchinson 2001, "A new partitioned approach to image-based visual servo
// control", IEEE T-RA 17(4): v_z from the image area, ω_z from a segment's
// angle, and T_xy = L_xy⁺ (ṡ − L_z T_z)). It avoids point IBVS's retreat under large
// rotations about the optical axis. Left camera only; the camera twist T = (v, ω) in C is
// moved to E by TwistTransform(X_EC).
//   s: each dot's (u, v) in pixels, then ln σ, σ = √(area of the dots' convex hull, px²),
//      then θ = atan2(v_j − v_i, u_j − u_i) of the segment from dot i to dot j, the pair
//      farthest apart in the *desired* image (fixed for the episode, for robustness);
//   ω_z = γ_ωz wrap(θ − θ*) / Δt,      v_z = γ_z Z̄ ln(σ*/σ) / Δt,
//   (v_x, v_y, ω_x, ω_y) = −Λ_xy L_xy⁺ e_p / Δt − L_xy⁺ L_z (v_z, ω_z)
// with L_xy, L_z the point rows' columns (v_x, v_y, ω_x, ω_y) and (v_z, ω_z), e_p the
// points' error, Z̄ the mean depth of the dots, γ_z = gains[2], γ_ωz = gains[5] and
// Λ_xy = the other four gains (all per control cycle, scaled by the adaptive gain).
// Signs, from our image convention (u right, v down, z forward): a camera rotation ω_z
// moves a normalised point by (ẋ, ẏ) = (y, −x) ω_z, so a segment's angle changes at
// θ̇ = −ω_z (square pixels; exact in normalised coordinates): hence ω_z = +γ (θ − θ*),
// the opposite sign of the paper's ω_z = γ (θ* − θ), written for another image frame.
// Moving forward (v_z > 0) shrinks the depth and grows σ ∝ 1/Z: d ln σ/dt = v_z/Z, so
// v_z = γ Z̄ ln(σ*/σ) takes the fraction γ of ln(σ/σ*) away each cycle; the paper's gain
// γ_vz is our γ_z Z̄ / Δt (making it per cycle needs a depth: the `depth` parameter's).
// Depth for L_xy and Z̄: `depth` as for point_ibvs ("goal", "stereo", "truth").

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "controllers/controller.h"
#include "controllers/observables.h"
#include "controllers/point_ibvs.h"

namespace servobench {

class PartitionedController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string depth = "goal";   // Z of L_xy and Z̄: "goal", "stereo" or "truth" (point_ibvs.h)

    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("depth", depth, "the points' depths Z in L_xy and Z̄: the goal's, stereo estimates or true; goal | stereo | truth");
    }
  };
  PartitionedController(const Params& params, double control_period_s);
  /// Why it cannot work on what a scenario observes (observables.h), or nullopt.
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);

  /// s = (u₁, v₁, …, u_n, v_n, ln σ, θ) in the left image, θ of o's own farthest pair
  /// (Compute takes the desired image's pair for both). Needs 3 dots not on one line.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// L ((2n + 2) × 6) of those features for the end-effector twist, at o's own depths.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  /// s − s*, the θ difference wrapped to (−π, π] (a directed segment).
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// The partitioned law above; interaction, rank and condition report the full L.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  using Pair = std::pair<int, int>;
  Eigen::VectorXd FeaturesFor(const StereoBlobObservation& o, const Pair& pair) const;
  /// L for the left camera's own twist, from the points whose depths it takes.
  Eigen::MatrixXd CameraInteraction(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration,
                                    const std::vector<Eigen::Vector3d>& depth_points_E,
                                    const Pair& pair) const;
  /// The points in E whose depths L at o takes (the desired's with depth "goal").
  std::vector<Eigen::Vector3d> DepthsFor(const StereoBlobObservation& o,
                                         const StereoBlobObservation& desired) const;
  PointDepth depth_;
};

/// The two of the image points (u, v) stacked in s farthest apart (the first such pair).
std::pair<int, int> FarthestPair(const Eigen::VectorXd& points);
/// The vertices of the convex hull of image points stacked in s, counter-clockwise in
/// (u, v) (Andrew's monotone chain); collinear points are left out.
std::vector<int> ConvexHull(const Eigen::VectorXd& points);

}  // namespace servobench
