#pragma once
// Half ellipses and their tangent points (Pauli et al., §6). A circle seen by the head —
// the rim of a round hole, the bottom face of a cylindrical peg — images as an ellipse
// whose lower half stays visible throughout the approach. Its points come from the
// lower boundary of a region, placed on the gradient-magnitude maximum across it; a
// randomized Hough transform (Xu, Oja and Kultanen 1990, in its support-counting form)
// finds the ellipse through them: conics through 5 random points are hypotheses, every
// boundary point within a pixel votes for a hypothesis, the best is refined by least
// squares over its voters. Corresponding points in the two images are the tangent points
// of lines parallel to the board's bottom boundary: translated towards the ellipse with
// their orientation kept, they touch it at the image of one scene point in both views.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

struct Ellipse {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double a = 0, b = 0;         // semi-axes, a ≥ b (px)
  double angle = 0;            // of the a axis, from +u towards +v (rad)

  /// The point of the ellipse farthest along the unit normal n: where a line orthogonal
  /// to n, moved along n, last touches it.
  Eigen::Vector2d TangentPoint(const Eigen::Vector2d& n) const;
  /// The point at parameter t: centre + a cos t e_a + b sin t e_b.
  Eigen::Vector2d PointAt(double t) const;
  /// The Sampson approximation of a point's distance from the ellipse (px).
  double Distance(const Eigen::Vector2d& p) const;
};

struct HalfEllipseOptions {
  int hypotheses = 300;        // random 5-point samples
  double vote_px = 1.0;        // a point votes for an ellipse this close
  int min_points = 8;          // fewer boundary points: nothing to fit
  // the winner must collect this share of the points' votes (the rest: where a region's
  // lower boundary is not the ellipse, e.g. a cylinder's side seen in perspective)
  double min_support = 0.5;
  uint64_t seed = 1;           // of the sampling (the fit is deterministic)
};

struct HalfEllipseFit {
  bool found = false;
  std::string detail;          // why not, when not found
  Ellipse ellipse;
  int support = 0;             // voters of the winning hypothesis
  double rms_px = 0;           // of the voters after refinement
};

enum class BoundarySide { kBottom, kTop, kLeft, kRight };

/// The outermost mask pixel towards side, per column (bottom, top) or per row (left, right)
/// inside roi, moved to the maximum of the gray-level gradient magnitude along the scan
/// within ±2 px (sub-pixel, by a parabola; with antialiased edges that is where the edge
/// lies between pixels).
std::vector<Eigen::Vector2d> BoundaryPoints(const cv::Mat& mask, const cv::Mat& gray,
                                            const cv::Rect& roi, BoundarySide side);

/// BoundaryPoints towards the bottom: for a convex region seen from above, its lower half
/// outline.
std::vector<Eigen::Vector2d> LowerBoundaryPoints(const cv::Mat& mask, const cv::Mat& gray,
                                                 const cv::Rect& roi);

/// The ellipse through the points (a lower half, or any arc of at least a quarter).
HalfEllipseFit FitHalfEllipse(const std::vector<Eigen::Vector2d>& points,
                              const HalfEllipseOptions& options = {});

/// The ellipse of a given shape (shape's axes' ratio and orientation), scaled by ρ and
/// moved, through the points: a circle concentric with another, in a parallel plane at
/// nearly the same depth — a peg's bottom face over its hole's rim — images as the rim's
/// ellipse scaled. Three unknowns (centre, ρ: the conic (p − c)ᵀ S⁻¹ (p − c) = ρ² is linear
/// in S⁻¹c and cᵀS⁻¹c − ρ²), so 3-point hypotheses; far better conditioned on a half arc
/// than a free ellipse, whose centre and minor axis a lower half leaves loose.
/// The result's ellipse has a = ρ·shape.a, b = ρ·shape.b.
HalfEllipseFit FitScaledEllipse(const std::vector<Eigen::Vector2d>& points, const Ellipse& shape,
                                const HalfEllipseOptions& options = {});

/// The unit normal of a line direction d that points down the image (+v).
Eigen::Vector2d DownwardNormal(const Eigen::Vector2d& d);

/// A region's lower half ellipse and its tangent point for a line orthogonal to normal.
struct LowerHalfEllipse {
  bool found = false;
  std::string detail;                    // why not, when not found
  Ellipse ellipse;
  Eigen::Vector2d tangent = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> points;   // the lower boundary it was fitted to
};

/// LowerBoundaryPoints over the mask's bounding box (grown by 3 px), FitHalfEllipse, and
/// the tangent point along normal.
/// With shape given (a > 0), the ellipse is fitted by FitScaledEllipse.
LowerHalfEllipse MeasureLowerHalfEllipse(const cv::Mat& mask, const cv::Mat& gray,
                                         const Eigen::Vector2d& normal,
                                         const HalfEllipseOptions& options = {},
                                         const Ellipse& shape = {});

/// The same in coordinates whose origin lies at −d (a window's result in the full image
/// when d is the window's top-left corner).
Ellipse Translated(Ellipse e, const Eigen::Vector2d& d);
LowerHalfEllipse Translated(LowerHalfEllipse h, const Eigen::Vector2d& d);

}  // namespace servobench
