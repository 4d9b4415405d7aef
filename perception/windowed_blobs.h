#pragma once
// Blob detection that searches only a window around the last frame's blobs, as ViSP's
// vpDot2 tracks a dot, and the whole image whenever the window cannot be trusted: its
// blobs are always those DetectBlobs would report for the whole image, bit for bit, as
// long as nothing new appears outside the window.

#include <vector>

#include <opencv2/core.hpp>

#include "perception/blobs.h"

namespace servobench {

/// How far the window reaches beyond the last frame's blobs. Only a matter of speed: a
/// blob that outruns the margin reaches the window's edge, and the frame is searched whole.
struct BlobWindowMargin {
  int min_px = 16;     // at least this much on every side
  int slack_px = 8;    // beyond the last frame's largest centroid motion
};

class WindowedBlobDetector {
 public:
  explicit WindowedBlobDetector(const BlobOptions& options, const BlobWindowMargin& margin = {});

  /// This frame's blobs, as DetectBlobs(bgr, options): from the window around the last
  /// frame's blobs where that window finds at least as many blobs as the last frame and
  /// none of its components reaches the window's edge; otherwise from the whole image (the
  /// first frame after construction or Reset(), a frame after one without blobs, a lost or
  /// leaving blob).
  std::vector<Blob> Detect(const cv::Mat& bgr);

  /// Forgets the last frame: the next Detect searches the whole image (a new phase or
  /// episode, or a camera that jumped).
  void Reset();

  /// Whether the last Detect's blobs came from a window smaller than the image.
  bool windowed() const { return windowed_; }
  /// The window the last Detect searched first (empty when there was none).
  const cv::Rect& window() const { return window_; }

 private:
  // the bounding rectangle of the last frame's blobs, grown by the margin
  cv::Rect NextWindow() const;

  BlobOptions options_;
  BlobWindowMargin margin_;
  std::vector<Blob> previous_;
  double previous_motion_px_ = 0;   // the largest centroid motion into the last frame
  bool windowed_ = false;
  cv::Rect window_;
};

}  // namespace servobench
