#include "perception/board.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace servobench {

BoardView FindBoard(const cv::Mat& bgr, const BoardOptions& o) {
  BoardView view;
  cv::Mat hsv, bright;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(0, 0, o.value_min), cv::Scalar(180, o.saturation_max, 255), bright);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(bright, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  for (int i = 1; i < n; ++i) {
    if (best < 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  }
  if (best < 0 || stats.at<int>(best, cv::CC_STAT_AREA) < o.min_area_px) {
    view.detail = "no bright region of " + std::to_string(o.min_area_px) + " px or more (the board)";
    return view;
  }
  view.mask = labels == best;

  // the bottom boundary: the lowest board pixel per column, over the middle 80% of its span
  const int x0 = stats.at<int>(best, cv::CC_STAT_LEFT), w = stats.at<int>(best, cv::CC_STAT_WIDTH);
  std::vector<cv::Point2f> bottom;
  for (int u = x0 + w / 10; u < x0 + w - w / 10; ++u) {
    for (int v = view.mask.rows - 1; v >= 0; --v) {
      if (view.mask.at<uint8_t>(v, u)) {
        bottom.emplace_back(static_cast<float>(u), static_cast<float>(v) + 0.5f);
        break;
      }
    }
  }
  if (bottom.size() < 10) {
    view.detail = "the board's bottom boundary spans " + std::to_string(bottom.size()) + " columns";
    return view;
  }
  cv::Vec4f line;
  cv::fitLine(bottom, line, cv::DIST_HUBER, 0, 0.01, 0.01);
  view.bottom_direction = Eigen::Vector2d(line[0], line[1]).normalized();
  if (view.bottom_direction.x() < 0) view.bottom_direction = -view.bottom_direction;
  view.bottom_point = Eigen::Vector2d(line[2], line[3]);
  double sq = 0;
  for (const cv::Point2f& p : bottom) {
    const Eigen::Vector2d d = Eigen::Vector2d(p.x, p.y) - view.bottom_point;
    const double off = d.x() * view.bottom_direction.y() - d.y() * view.bottom_direction.x();
    sq += off * off;
  }
  view.bottom_rms_px = std::sqrt(sq / bottom.size());

  // the holes: contours the board's region encloses
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(view.mask.clone(), contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  for (size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] < 0) continue;   // an outer boundary
    const double area = cv::contourArea(contours[i]);
    if (area < o.min_hole_area_px) continue;
    BoardHole hole;
    hole.contour = contours[i];
    hole.box = cv::boundingRect(contours[i]);
    hole.area_px = area;
    const cv::Moments m = cv::moments(contours[i]);
    hole.centroid = Eigen::Vector2d(m.m10 / m.m00, m.m01 / m.m00);
    view.holes.push_back(hole);
  }
  std::sort(view.holes.begin(), view.holes.end(),
            [](const BoardHole& a, const BoardHole& b) { return a.centroid.x() < b.centroid.x(); });
  view.found = true;
  return view;
}

cv::Mat HoleMask(const BoardView& board, int i) {
  cv::Mat mask = cv::Mat::zeros(board.mask.size(), CV_8U);
  cv::drawContours(mask, std::vector<std::vector<cv::Point>>{board.holes.at(i).contour}, 0,
                   cv::Scalar(255), cv::FILLED);
  return mask & ~board.mask;
}

}  // namespace servobench
