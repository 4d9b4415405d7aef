#pragma once
// The autoregressive shape model of Dubois and Glanz (1986), as Pauli et al. use it to
// match a peg's face to the board's holes: the region's boundary, resampled at equal arc
// length, becomes the sequence of its distances from the centroid; an AR(m) model
// r_k = α + Σ θ_j r_{k−j} + √β ε_k, fitted over the closed boundary, describes the shape.
// Distances from the centroid make it translation invariant, fitting every circular shift
// makes it independent of the starting point (so of rotation, up to resampling), and
// dividing r by its mean makes it scale invariant.

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

struct ArShapeOptions {
  int order = 4;       // m
  int samples = 32;    // boundary points after resampling (fewer: neighbours differ more)
};

struct ArShapeDescriptor {
  Eigen::VectorXd theta;   // θ_1..θ_m
  double alpha = 0;        // α (r normalised to mean 1)
  double sigma = 0;        // √β, the residual's standard deviation
  double spread = 0;       // standard deviation of r (mean 1): 0 for a circle
  /// (θ_1..θ_m, 10·spread, 10·√β): the vector compared between shapes (α = 1 − Σθ is
  /// implied; the spreads are weighted to the θs' scale).
  Eigen::VectorXd Features() const;
};

/// Describes a closed contour (as cv::findContours returns it). Throws
/// std::invalid_argument for fewer than 8 points or options out of range.
ArShapeDescriptor DescribeContour(const std::vector<cv::Point>& contour,
                                  const ArShapeOptions& options = {});

/// Describes the largest region of a binary mask; throws std::invalid_argument when the
/// mask is empty.
ArShapeDescriptor DescribeRegion(const cv::Mat& mask, const ArShapeOptions& options = {});

/// Euclidean distance between two descriptors' features.
double ShapeDistance(const ArShapeDescriptor& a, const ArShapeDescriptor& b);

}  // namespace servobench
