#include "perception/hand_tip.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "config/config_error.h"

namespace servobench {

void HandTipOptions::Validate() const {
  color.Validate();
}

HandTip DetectHandTip(const cv::Mat& bgr, const HandTipOptions& options) {
  BlobOptions blob_options;
  blob_options.color = options.color;
  blob_options.min_area_px = options.min_area_px;
  blob_options.min_elongation = 1;
  const std::vector<Blob> blobs = DetectBlobs(bgr, blob_options);   // largest first
  HandTip result;
  if (blobs.size() < 2) {
    result.detail = "found " + std::to_string(blobs.size()) + " finger-tip markers, 2 expected";
    return result;
  }
  if (blobs[0].area_px > options.max_area_ratio * blobs[1].area_px) {
    result.detail = "the second finger-tip marker is " + std::to_string(blobs[1].area_px) +
                    " px against " + std::to_string(blobs[0].area_px) + " px: one finger is hidden";
    return result;
  }
  const Blob* a = &blobs[0];
  const Blob* b = &blobs[1];
  if (b->centroid.x() < a->centroid.x()) std::swap(a, b);
  result.found = true;
  result.markers[0] = a->centroid;
  result.markers[1] = b->centroid;
  result.tip = 0.5 * (a->centroid + b->centroid);
  const Eigen::Vector2d d = b->centroid - a->centroid;
  result.width_px = d.norm();
  result.tilt_rad = std::atan2(d.y(), d.x());
  result.touches_border = a->touches_border || b->touches_border;
  return result;
}

HandTip Translated(HandTip tip, const Eigen::Vector2d& d) {
  if (!tip.found) return tip;   // no points to move
  tip.tip += d;
  for (Eigen::Vector2d& m : tip.markers) m += d;
  return tip;
}

}  // namespace servobench
