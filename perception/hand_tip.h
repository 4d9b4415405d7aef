#pragma once
// The hand tip in an image of the external head: the two red finger-tip markers of the
// gripper (models/pa10/gripper/gripper.xml). The tip is the midpoint of their centroids;
// their distance is the finger width and the angle of the line joining them the finger
// tilt, the two quantities Pauli et al. servo during shape inspection.
//
// The paper finds the hand tip by a Hough transform plus normalised cross-correlation on
// monochrome images. Painted tips are what a lab would stick on a gripper for the same
// job; they make the detection sub-pixel and independent of what is behind the hand (the
// dark arm base lies right below the fingers in the head's view), so the servo and the
// calibration are judged rather than the detector.

#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "perception/blobs.h"

namespace servobench {

struct HandTipOptions {
  // red, with the hue range wrapping through 0
  ColorThresholds color{170, 8, 120, 255, 60, 255};
  int min_area_px = 6;           // each marker
  double max_area_ratio = 4;     // the two markers differ at most this much in area

  template <typename V>
  void Describe(V& v) {
    v("color", color);
    v("min_area_px", min_area_px, "each finger-tip marker's smallest area, px; [1, 100000]");
    v("max_area_ratio", max_area_ratio, "the two markers' areas differ at most this much; [1, 100]");
  }
  void Validate() const;   // throws ConfigError naming the field
};

struct HandTip {
  bool found = false;
  std::string detail;            // why not, when not found
  Eigen::Vector2d tip;           // midpoint of the two marker centroids (px)
  Eigen::Vector2d markers[2];    // left-most first
  double width_px = 0;           // distance between the marker centroids
  double tilt_rad = 0;           // angle of the line from markers[0] to markers[1] (v down)
  bool touches_border = false;
};

/// Finds the two finger-tip markers in a BGR image.
HandTip DetectHandTip(const cv::Mat& bgr, const HandTipOptions& options = {});

/// The same detection in coordinates whose origin lies at −d: a window's result in the
/// full image when d is the window's top-left corner.
HandTip Translated(HandTip tip, const Eigen::Vector2d& d);

}  // namespace servobench
