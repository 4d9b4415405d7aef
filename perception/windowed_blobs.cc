#include "perception/windowed_blobs.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace servobench {
namespace {

// the largest distance from a blob of `now` to the nearest blob of `before`: how far the
// blobs moved between the two frames, without knowing which is which
double LargestMotionPx(const std::vector<Blob>& before, const std::vector<Blob>& now) {
  double largest = 0;
  for (const Blob& b : now) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Blob& a : before) nearest = std::min(nearest, (b.centroid - a.centroid).norm());
    if (!before.empty()) largest = std::max(largest, nearest);
  }
  return largest;
}

}  // namespace

WindowedBlobDetector::WindowedBlobDetector(const BlobOptions& options, const BlobWindowMargin& margin)
    : options_(options), margin_(margin) {}

void WindowedBlobDetector::Reset() {
  previous_.clear();
  previous_motion_px_ = 0;
  windowed_ = false;
  window_ = cv::Rect();
}

cv::Rect WindowedBlobDetector::NextWindow() const {
  cv::Rect around = previous_.front().bounding_box;
  for (const Blob& b : previous_) around |= b.bounding_box;
  // a blob keeps moving about as fast as it did into the last frame; the slack covers
  // the change of speed and of shape from one frame to the next
  const int margin = std::max(margin_.min_px, static_cast<int>(std::ceil(previous_motion_px_)) + margin_.slack_px);
  return cv::Rect(around.x - margin, around.y - margin, around.width + 2 * margin, around.height + 2 * margin);
}

std::vector<Blob> WindowedBlobDetector::Detect(const cv::Mat& bgr) {
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  std::vector<Blob> blobs;
  windowed_ = false;
  window_ = previous_.empty() ? cv::Rect() : NextWindow() & image;
  if (!window_.empty() && window_ != image) {
    WindowBlobs found = DetectBlobsInWindow(bgr, window_, options_);
    // fewer blobs than before: one left the window (or the image); a cut component: one
    // reaches beyond the window, and only the whole image tells its true extent
    if (found.blobs.size() >= previous_.size() && !found.cut_by_window) {
      blobs = std::move(found.blobs);
      windowed_ = true;
    }
  }
  if (!windowed_) blobs = DetectBlobs(bgr, options_);
  previous_motion_px_ = LargestMotionPx(previous_, blobs);
  previous_ = blobs;
  return blobs;
}

}  // namespace servobench
