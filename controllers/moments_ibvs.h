#pragma once
// moments_ibvs: visual servoing on image moments (Tahri & Chaumette 2005, "Point-based and
// region-based image moments for visual servoing of planar objects", IEEE T-RO 21(6),
// 1116–1127; the interaction of a moment from Chaumette 2004, "Image moments: a general
// and useful set of features for visual servoing", IEEE T-RO 20(4), §III).
//
// The object is the scenario's dots, taken together, in normalised coordinates (x, y):
//   "points"  each dot's centroid a point: m_ij = Σ_k x_k^i y_k^j (the paper's discrete
//             moments; a = μ20 + μ02);
//   "regions" the dots' regions as perception measured them on the rendered image, their
//             union: m_ij = ∬ x^i y^j dx dy, from each blob's area, centroid and central
//             moments (a = m00). A large blob's centroid does not move as its centre's
//             point does (Chaumette 2004: the centroid's ω_x column is 1 + y_g² + 4 n02,
//             not 1 + y_g²); region moments model that where point moments cannot.
// Six features per camera, with μ_pq the centred moments:
//   x_n = a_n x_g, y_n = a_n y_g, a_n = Z* √(a*/a)     (x_g, y_g = m10/m00, m01/m00)
//   P_x = ((μ20 − μ02)² + 4 μ11²) / (μ20 + μ02)²
//   P_y = m00 ((μ03 − 3 μ21)² + (μ30 − 3 μ12)²) / (μ20 + μ02)³
//   α   = ½ atan2(2 μ11, μ20 − μ02)
// x_n, y_n, a_n mostly respond to translation, α to the rotation about the optical axis,
// P_x, P_y (invariant to translation, scale and that rotation: ViSP's vpMomentCInvariant
// Px, Py, the paper's invariants for non-symmetric objects) to the two remaining rotations.
// For points m00 is their count (ViSP takes μ20 + μ02, which leaves P_y varying with
// scale). A regular polygon of dots has isotropic second moments: α and P_x are undefined
// at a fronto-parallel view, and such a scenario is refused (observables.h); the dots'
// layout "irregular" is the one for this law.
//
// L of every m_ij with i + j ≤ 3 for the camera's twist (points: the chain rule over each
// point's interaction matrix; regions: Chaumette 2004's, with the plane 1/Z = Ax + By + C,
// which takes moments to order 4), then of the features by the chain rule through their
// derivatives in the m_ij (automatic differentiation), moved to the end-effector twist by
// the camera's screw transform; "stereo" stacks both cameras. The depth:
//   "prior" the plane parallel to the image at the scalar prior Z* (A = B = 0, C = 1/Z*:
//           the paper's choice), every point at Z*;
//   "truth" the target's true points (privileged): each point's depth, or the plane
//           through them.
// α, an axis's angle, is ambiguous by π: a half turn about the optical axis leaves the
// second moments as they were. As ViSP's vpMomentAlpha does for non-symmetric objects,
// the current third-order centred moments, turned by α* − α into the desired view's
// orientation, are compared with the desired view's: where they disagree (their inner
// product is negative) α is the other end of the axis, α ± π. So α lies in (−π, π] and
// its error is wrapped to (−π, π].

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "controllers/controller.h"
#include "controllers/observables.h"

namespace servobench {

/// Raw moments m[i][j], i + j ≤ 4, of one camera's dots in normalised coordinates.
struct ImageMoments {
  double m[5][5] = {};
};

/// The dots' moments in camera c of o: of their centroids as points, or of the union of
/// their measured regions. Throws std::domain_error where a region was not measured.
ImageMoments DotMoments(const StereoBlobObservation& o, int c, const PinholeIntrinsics& k, bool regions);

/// L (rows m_ij, i + j ≤ 3 in the order 00, 10, 01, 20, 11, 02, 30, 21, 12, 03; columns
/// the camera's twist) of the region moments m for the plane 1/Z = A x + B y + C
/// (Chaumette 2004, §III).
Eigen::Matrix<double, 10, 6> RegionMomentInteraction(const ImageMoments& m, double A, double B, double C);

/// What the features of a view are measured against: the desired view's normalising area
/// a* (regions: m00; points: μ20 + μ02), its α* and its third-order centred moments
/// (μ30, μ21, μ12, μ03), which tell the ends of its axis apart.
struct MomentsReference {
  double area = 0;
  double alpha = 0;
  double mu3[4] = {};
};

/// The reference moments m give as a desired view (α in (−π/2, π/2]).
MomentsReference ReferenceOf(const ImageMoments& m, bool discrete);

/// The six features (x_n, y_n, a_n, P_x, P_y, α) of moments m, with a_n against the
/// reference's area at depth Z_star and α's end chosen by the reference's third-order
/// moments (null: α in (−π/2, π/2]); and their derivatives in the ten m_ij (the order
/// above) where d is not null.
Eigen::Matrix<double, 6, 1> TahriFeatures(const ImageMoments& m, bool discrete, double Z_star,
                                          const MomentsReference& reference, bool choose_axis_end = true,
                                          Eigen::Matrix<double, 6, 10>* d = nullptr);

class MomentsIbvsController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string cameras = "mono";     // "mono": the left camera; "stereo": both, stacked
    std::string moments = "points";   // the dots as points or as their rendered regions
    std::string depth = "prior";      // the depth in L: the scalar prior's plane, or the true points

    // L at the desired view by default: the features are chosen for a fronto-parallel goal,
    // where L is nearly block-triangular (condition 10 on the free camera's dots); at a
    // tilted view L of the points' moments can be all but singular (condition 2·10⁵ at the
    // free camera's default start, measured)
    Params() { interaction = "desired"; }
    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("cameras", cameras, "the left camera alone, or both stacked; mono | stereo");
      v("moments", moments, "the dots' centroids as points, or their rendered regions (not with ideal perception); points | regions");
      v("depth", depth, "the depth in L: the plane parallel to the image at the prior, or the true points (privileged); prior | truth");
    }
  };
  MomentsIbvsController(const Params& params, double control_period_s);
  static ObservationNeeds Needs(const Params& params);
  static std::optional<std::string> Refuses(const Params& params, const Observables& o);

  /// Each camera's reference at o (as the desired view).
  std::vector<MomentsReference> References(const StereoBlobObservation& o, const StereoCalibration& calibration) const;
  /// s at o, against each camera's reference (References of the desired observation).
  Eigen::VectorXd FeaturesAt(const StereoBlobObservation& o, const StereoCalibration& calibration,
                             const std::vector<MomentsReference>& reference) const;
  /// L at o for the end-effector twist, against the references.
  Eigen::MatrixXd InteractionAt(const StereoBlobObservation& o, const StereoCalibration& calibration,
                                const std::vector<MomentsReference>& reference) const;

  /// The features are in normalised coordinates, which take the calibration: throws
  /// std::logic_error (FeaturesAt is the law's; Compute evaluates it).
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// L at o, against o's own references (as at the desired view).
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                    const StereoCalibration& calibration) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// The base law with s, s* and L from FeaturesAt and InteractionAt against the desired
  /// observation's references.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  Params params_;
  int cameras_;
};

}  // namespace servobench
