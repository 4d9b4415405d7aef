#pragma once
// The planar target's dots (models/scenes/dots/target.xml): discs of six saturated hues,
// so that each dot is labelled by its colour alone, whatever the target's pose — a 180°
// turn about the optical axis included, which no layout-based labelling can tell apart.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perception/blobs.h"
#include "perception/windowed_blobs.h"

namespace servobench {

/// The dots' hues in label order (OpenCV's H in [0, 180)): red, yellow, green, cyan,
/// blue, magenta, as the target's materials.
constexpr int kDotHues[] = {0, 30, 60, 90, 120, 150};
constexpr int kMaxDots = 6;

struct DotOptions {
  int hue_tolerance = 12;     // a dot's pixels: within ± this of its hue
  int saturation_min = 120;
  int value_min = 60;
  int min_area_px = 6;        // smaller components are noise
  template <typename V>
  void Describe(V& v) {
    v("hue_tolerance", hue_tolerance, "a dot's pixels lie within ± this of its hue, OpenCV's H (hues are 30 apart); [1, 14]");
    v("saturation_min", saturation_min, "lowest saturation of a dot's pixels; [0, 255]");
    v("value_min", value_min, "lowest value (the largest BGR channel) of a dot's pixels; [0, 255]");
    v("min_area_px", min_area_px, "smallest dot, px (smaller components are noise); [1, 100000]");
  }
};

struct DotDetection {
  std::vector<Blob> dots;     // dots[i]: the largest component of hue i (area 0: none)
  std::vector<bool> found;
  bool all_found() const;
  bool any_at_border() const; // a dot cut by the image edge: it is leaving the image
  std::string Missing() const;   // "dot 2 (green), dot 3 (cyan)"
};

/// The first `count` dots (1 ≤ count ≤ kMaxDots) of a BGR image.
DotDetection DetectDots(const cv::Mat& bgr, int count, const DotOptions& options);

/// DetectDots frame after frame, each hue searched near its last frame's components by a
/// WindowedBlobDetector of its own (the whole image where its window cannot be trusted):
/// the same detection as DetectDots but for a component of a dot's hue that appears
/// wholly outside that hue's window.
class WindowedDotDetector {
 public:
  WindowedDotDetector(int count, const DotOptions& options);
  DotDetection Detect(const cv::Mat& bgr);
  void Reset();   // the next Detect searches whole images
  /// How many hues the last Detect found in their windows alone.
  int windowed_hues() const;

 private:
  std::vector<WindowedBlobDetector> hues_;   // hues_[i]: dot i's
};

/// "red", "yellow", …
const char* DotColorName(int label);

}  // namespace servobench
