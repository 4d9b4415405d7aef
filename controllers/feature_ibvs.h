#pragma once
// feature_ibvs: point IBVS on keypoints matched between the current and the desired
// image, the baseline of feature-based servoing (e.g. ViSP's keypoint tutorials; the
// matching as in Lowe 2004, IJCV 60(2), §7.1, and RANSAC, Fischler & Bolles 1981). Each
// cycle, in each camera used:
//   1. keypoints detected and described in the current image (detector orb, akaze or
//      sift: perception/keypoints.h); the desired image's once per episode;
//   2. matched to the desired ones by nearest descriptor, kept where the nearest is below
//      `ratio` times the second nearest (Lowe's ratio test);
//   3. RANSAC on a homography (model "homography": a planar target) or the fundamental
//      matrix ("fundamental": any rigid scene), threshold ransac_px; its inliers kept;
//   4. fewer inliers than min_inliers ends the episode with reason too_few_inliers;
//   5. s = the inliers' current (u, v), s* = their desired (u, v), and the law of
//      point_ibvs.h: T = −Λ L⁺ (s − s*) / Δt with each point's
//        L = diag(fu, fv) [−1/Z, 0, x/Z, xy, −(1 + x²), y; 0, −1/Z, y/Z, 1 + y², −xy, −x]
//      (Chaumette & Hutchinson 2006, eq. 11) moved to the end-effector twist.
// Depth Z: "prior", the target's depth at the goal for every point (the usual choice where
// none is measured); "stereo" (cameras stereo): each current left inlier matched to the
// current right image (ratio test, then the epipolar band of the believed calibration,
// ±2 px about the line, at positive depth) and triangulated (TriangulateMidpoint); the
// points that find no partner take the median of those that do, the prior when none do.
// "stereo" cameras stack both cameras' inlier points (left, then right).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "controllers/controller.h"
#include "controllers/observables.h"
#include "perception/keypoints.h"

namespace servobench {

class FeatureIbvsController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string detector = "orb";       // orb | akaze | sift
    std::string model = "homography";   // RANSAC's model: homography | fundamental
    double ratio = 0.75;                // Lowe's ratio test
    double ransac_px = 3;               // RANSAC's inlier threshold
    int max_features = 1000;            // keypoints per image
    int min_inliers = 12;               // fewer: too_few_inliers
    std::string cameras = "mono";       // mono | stereo
    std::string depth = "prior";        // prior | stereo

    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("detector", detector, "keypoint detector and descriptor; orb | akaze | sift");
      v("model", model, "RANSAC's model: a homography (planar target) or the fundamental matrix; "
                        "homography | fundamental, homography on a planar target only");
      v("ratio", ratio, "Lowe's ratio test: nearest below this times the second nearest; (0, 1]");
      v("ransac_px", ransac_px, "RANSAC's inlier threshold, px; (0, 50]");
      v("max_features", max_features, "keypoints detected per image; [10, 100000]");
      v("min_inliers", min_inliers, "fewer inliers end the episode with too_few_inliers; [4, 10000], "
                                    "at least 8 with the fundamental matrix");
      v("cameras", cameras, "the left camera alone, or both stacked; mono | stereo");
      v("depth", depth, "the points' depths Z in L: the goal's scalar prior, or triangulated from the stereo pair; "
                        "prior | stereo, stereo with cameras stereo");
    }
    void Validate() const;
  };
  FeatureIbvsController(const Params& params, double control_period_s);
  static ObservationNeeds Needs(const Params& params);
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);

  /// Every keypoint's (u, v) detected in o's left image (then, stereo, its right one).
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// L at every keypoint of Features(o), at the depth prior.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// Matching, RANSAC and point IBVS on the inliers (the header's steps).
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

  /// The inliers of camera c's current image against the desired one, as (current,
  /// desired) pixel pairs; too_few_inliers (LawFailure) below min_inliers.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> Inliers(const StereoBlobObservation& current,
                                                                   const StereoBlobObservation& desired,
                                                                   int c) const;

 private:
  const Keypoints& DesiredKeypoints(const StereoBlobObservation& desired, int c) const;
  // the RANSAC inliers of camera c's keypoints `seen` against the desired ones;
  // too_few_inliers below min_inliers
  std::vector<KeypointMatch> Matched(const Keypoints& seen, const Keypoints& wanted, int c) const;
  // the depth in the left camera of each left keypoint of `inliers` (their index a in
  // `left`), by stereo against the current right keypoints (the header's rule)
  std::vector<double> StereoDepths(const Keypoints& left, const Keypoints& right,
                                   const std::vector<KeypointMatch>& inliers, const StereoCalibration& calibration,
                                   double fallback) const;

  Params params_;
  KeypointDetector detector_;
  GeometricModel model_;
  int cameras_;
  // the desired images' keypoints, once per episode (the images held: the cache's key)
  mutable cv::Mat desired_image_[2];
  mutable Keypoints desired_keypoints_[2];
};

}  // namespace servobench
