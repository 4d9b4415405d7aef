#pragma once
// Straight boundaries for cuboid pegs and rectangular holes (Pauli et al., §7). A region's
// boundary points, placed on the gray-level gradient maxima (sub-pixel), give its lines by
// a randomized Hough transform (2-point hypotheses voted for by the points, the winner
// refined by least squares over its voters); corners are where the lines cut each other.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

struct ImageLine {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();      // on the line: its support's centroid
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX(); // unit, pointing to +u (or +v if vertical)
  double t_min = 0, t_max = 0;                          // its support's extent along direction
  int support = 0;                                      // points that voted for it
  double mean_v = 0;                                    // of its support

  Eigen::Vector2d End(int i) const { return point + (i == 0 ? t_min : t_max) * direction; }
  double Length() const { return t_max - t_min; }
  /// The angle of direction from +u towards +v, in (−90°, 90°].
  double AngleDeg() const;
};

/// The intersection of two lines (throws std::domain_error for parallel lines).
Eigen::Vector2d Intersect(const ImageLine& a, const ImageLine& b);

struct BottomEdge {
  bool found = false;
  std::string detail;
  ImageLine line;
  Eigen::Vector2d corners[2];  // left, right: where the side lines cut the bottom line
  Eigen::Vector2d midpoint = Eigen::Vector2d::Zero();
  double angle_deg = 0;        // of the bottom line
};

/// The line through the most points (within inlier_px), refined by least squares over
/// them: 2-point hypotheses voted for by the points (a randomized Hough transform). Crisp
/// (not antialiased) edges step by whole pixels: inlier_px must take in a step on either
/// side, or a one-row run wins and the angle comes out 0.
ImageLine FitDominantLine(const std::vector<Eigen::Vector2d>& points, double inlier_px = 1.2,
                          int hypotheses = 200);

/// A box-shaped region's front bottom edge from its mask and a gray image: the front face
/// is the region's pixels of the shade found just above the middle of its lowest edge
/// (flat, evenly lit faces render in one shade each), its bottom edge the dominant line of
/// its lower boundary, and the corners where the face's left and right boundary lines cut
/// it. A turned cuboid shows a side face at one end; the silhouette's corner there is not
/// the same scene point in both cameras, the front face's is. Sub-pixel boundary points
/// (gradient maxima) matter: fitted to whole-pixel rows, a 25 px edge's angle comes in
/// steps of 2°.
BottomEdge FindMaskBottomEdge(const cv::Mat& mask, const cv::Mat& gray, double min_length = 8);

/// The same in coordinates whose origin lies at −d (a window's result in the full image
/// when d is the window's top-left corner).
ImageLine Translated(ImageLine line, const Eigen::Vector2d& d);
BottomEdge Translated(BottomEdge edge, const Eigen::Vector2d& d);

struct Quadrilateral {
  bool found = false;
  std::string detail;
  // near (bottom) left, near right, far (top) left, far right
  Eigen::Vector2d corners[4];
  double bottom_angle_deg = 0;
};

/// A quadrilateral region's four sides from its mask: the dominant line of each of its
/// bottom, top, left and right boundaries (sub-pixel points on the gray-level gradient
/// maxima; the left and right ones over the middle half of its rows, clear of the
/// corners), and their corners. For a rectangular hole's rim seen from above.
Quadrilateral FindMaskQuadrilateral(const cv::Mat& mask, const cv::Mat& gray);

}  // namespace servobench
