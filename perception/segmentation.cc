#include "perception/segmentation.h"

#include <opencv2/imgproc.hpp>

namespace servobench {

cv::Mat GrayImage(const cv::Mat& bgr) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

cv::Mat ImageDifference(const cv::Mat& a, const cv::Mat& b, int threshold) {
  cv::Mat diff, channels[3];
  cv::absdiff(a, b, diff);
  cv::split(diff, channels);
  return (channels[0] > threshold) | (channels[1] > threshold) | (channels[2] > threshold);
}

cv::Mat NearestRegion(const cv::Mat& mask, const Eigen::Vector2d& expected, int min_area_px) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  double best_distance = 1e18;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < min_area_px) continue;
    const Eigen::Vector2d c(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    const double distance = (c - expected).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = i;
    }
  }
  if (best < 0) return cv::Mat();
  return labels == best;
}

HeldObject SegmentHeldObject(const cv::Mat& object, const cv::Mat& hand, const cv::Mat& background,
                             int margin) {
  HeldObject held;
  // object and hand against the background; minus what matches the hand's template
  cv::Mat region = ImageDifference(object, background);
  const cv::Mat hand_region = ImageDifference(hand, background);
  const cv::Rect box = cv::boundingRect(hand_region);
  cv::Mat shifted_hand = hand.clone();
  if (box.area() > 0) {
    const cv::Rect search = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
                            cv::Rect(0, 0, object.cols, object.rows);
    cv::Mat score;
    cv::matchTemplate(GrayImage(object)(search), GrayImage(hand)(box), score, cv::TM_CCORR_NORMED);
    cv::Point best;
    cv::minMaxLoc(score, nullptr, nullptr, nullptr, &best);
    const cv::Point offset = search.tl() + best - box.tl();
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, offset.x, 0, 1, offset.y);
    cv::warpAffine(hand, shifted_hand, shift, hand.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
    held.template_offset = offset;
  }
  region &= ImageDifference(object, shifted_hand);
  cv::morphologyEx(region, region, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));
  cv::morphologyEx(region, region, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8U));
  held.region = region;
  return held;
}

}  // namespace servobench
