#pragma once
// The peg board in an image of the head: the bright board region (its top and front
// faces), the line of its bottom boundary (whose orientation gives the tangent direction
// of Pauli et al.'s corresponding points) and its holes, the regions the board encloses.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

struct BoardOptions {
  int value_min = 170;        // the board is bright …
  int saturation_max = 70;    // … and unsaturated (the table is darker, the pegs coloured)
  int min_area_px = 1500;     // of the board region
  int min_hole_area_px = 15;  // smaller enclosed regions are rendering speckle
};

struct BoardHole {
  std::vector<cv::Point> contour;
  cv::Rect box;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double area_px = 0;
};

struct BoardView {
  bool found = false;
  std::string detail;                     // why not, when not found
  cv::Mat mask;                           // the board region, CV_8U 255
  Eigen::Vector2d bottom_direction{1, 0}; // unit, pointing to +u
  Eigen::Vector2d bottom_point{0, 0};     // a point of the bottom boundary line
  double bottom_rms_px = 0;               // of the boundary pixels about the line
  std::vector<BoardHole> holes;           // ordered by centroid u (left to right)
};

/// Finds the largest bright, unsaturated region and what it encloses.
BoardView FindBoard(const cv::Mat& bgr, const BoardOptions& options = {});

/// The pixels of hole i (CV_8U 255): inside its contour and not the board's. (The contour
/// OpenCV traces around a hole runs through the board's pixels next to it.)
cv::Mat HoleMask(const BoardView& board, int i);

}  // namespace servobench
