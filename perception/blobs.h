#pragma once
// Oriented blobs: colour segmentation, connected components and, per blob, area,
// centroid and major inertia axis from the central moments (Cervera et al., §2).

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/spatial.h"   // WrapLineAngle

namespace servobench {

/// An HSV box in OpenCV's ranges (H in [0, 180), S and V in [0, 255]); a hue range with
/// hue_min > hue_max wraps through red.
struct ColorThresholds {
  int hue_min = 5, hue_max = 25;       // orange: RGB (255, 107, 0) has H = 12
  int saturation_min = 150, saturation_max = 255;
  int value_min = 80, value_max = 255;
  template <typename V>
  void Describe(V& v) {
    v("hue_min", hue_min, "lowest hue, OpenCV's H (above hue_max: the range wraps through red); [0, 179]");
    v("hue_max", hue_max, "highest hue, OpenCV's H; [0, 179]");
    v("saturation_min", saturation_min, "lowest saturation; [0, 255], at most saturation_max");
    v("saturation_max", saturation_max, "highest saturation; [0, 255], at least saturation_min");
    v("value_min", value_min, "lowest value (the largest BGR channel); [0, 255], at most value_max");
    v("value_max", value_max, "highest value (the largest BGR channel); [0, 255], at least value_min");
  }
  void Validate() const;               // throws ConfigError naming the field
};

struct BlobOptions {
  ColorThresholds color;
  int min_area_px = 30;                // smaller components are noise
  double min_elongation = 2.0;         // major/minor axis ratio for a reliable axis
  template <typename V>
  void Describe(V& v) {
    v("color", color);
    v("min_area_px", min_area_px, "smallest blob, px (smaller components are noise); [1, 100000]");
    v("min_elongation", min_elongation, "major/minor axis ratio from which a blob's axis is reliable; [1, 100]");
  }
  void Validate() const;   // throws ConfigError naming the field
};

/// A region's central moments μ_pq = Σ (u − ū)^p (v − v̄)^q over its pixels, in pixels,
/// for 2 ≤ p + q ≤ 4 (μ00 is the area, μ10 = μ01 = 0): what the image-moment laws need
/// beyond the centroid (the interaction of order-3 moments takes order 4; Chaumette 2004).
struct RegionMoments {
  double mu[5][5] = {};   // mu[p][q], zero where p + q > 4
};

struct Blob {
  double area_px = 0;
  Eigen::Vector2d centroid;            // (u, v) in pixels, top-left pixel centre at (0, 0)
  // major axis direction angle α (rad, in (−π/2, π/2]): direction (cos α, sin α) in
  // (u, v) with v pointing down
  double axis_angle = 0;
  // the line angle θ of the paper's (ρ, θ) line x cos θ + y sin θ = ρ through the
  // centroid along the axis: θ = α − π/2, wrapped to (−π/2, π/2]. (The paper's θ = π/2 − φ
  // with φ measured with v up; θ = 0 is a vertical blob.)
  double theta = 0;
  double elongation = 1;               // sqrt(λ_major / λ_minor) of the inertia tensor
  bool axis_reliable = false;          // elongation ≥ min_elongation
  bool touches_border = false;         // cut by the image edge: its moments are biased
  cv::Rect bounding_box;
  RegionMoments moments;               // all zero where no region was measured (ideal perception)
};

/// Binary mask of the pixels inside the thresholds (CV_8U, 255 inside).
cv::Mat SegmentColor(const cv::Mat& bgr, const ColorThresholds& thresholds);

/// Every connected component of the mask with at least min_area_px pixels, largest
/// first (equal areas by centroid v, then u), with its moments.
std::vector<Blob> FindBlobs(const cv::Mat& mask, const BlobOptions& options);

/// The HSV saturation channel (CV_8U): where a colour-segmented region's edge is sharpest
/// (a coloured peg against the grey board or brown table; gray levels may hardly differ).
cv::Mat Saturation(const cv::Mat& bgr);

/// SegmentColor then FindBlobs.
std::vector<Blob> DetectBlobs(const cv::Mat& bgr, const BlobOptions& options);

/// The blobs of one window of an image.
struct WindowBlobs {
  std::vector<Blob> blobs;      // in the image's pixel coordinates, ordered as FindBlobs
  // some component (of any area) reaches an edge of the window that lies inside the
  // image: it may go on outside the window, so it (or one of its pieces) is untrustworthy
  bool cut_by_window = false;
};

/// DetectBlobs on the pixels of `window` only (clipped to the image; it must overlap it).
/// A component that lies wholly inside the window comes out bit for bit as DetectBlobs
/// reports it: the same area, centroid, axis, bounding box and touches_border (the
/// image's border, not the window's). DetectBlobs is the case window = the whole image.
WindowBlobs DetectBlobsInWindow(const cv::Mat& bgr, const cv::Rect& window, const BlobOptions& options);

}  // namespace servobench
