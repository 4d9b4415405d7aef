// The AR shape descriptor: the same shape moved, turned and scaled stays close; the
// board's four hole shapes stay apart.

#include "perception/shape_ar.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace servobench {
namespace {

// a hole shape as a polygon (pixels, centred on the origin), turned and placed
std::vector<cv::Point2d> Shape(const std::string& name, double scale) {
  std::vector<cv::Point2d> p;
  if (name == "circle") {
    for (int k = 0; k < 24; ++k) p.emplace_back(17 * std::cos(2 * M_PI * k / 24), 17 * std::sin(2 * M_PI * k / 24));
  } else if (name == "square") {
    p = {{-13, -13}, {13, -13}, {13, 13}, {-13, 13}};
  } else if (name == "rectangle") {
    p = {{-12, -17}, {12, -17}, {12, 17}, {-12, 17}};
  } else {   // cross: arms 50 long, 12 wide
    p = {{-6, -25}, {6, -25}, {6, -6}, {25, -6}, {25, 6}, {6, 6}, {6, 25}, {-6, 25}, {-6, 6}, {-25, 6}, {-25, -6}, {-6, -6}};
  }
  for (cv::Point2d& q : p) q *= scale;
  return p;
}

cv::Mat Draw(const std::vector<cv::Point2d>& shape, double turn_rad, cv::Point2d at) {
  cv::Mat mask(400, 400, CV_8U, cv::Scalar(0));
  std::vector<cv::Point> polygon;
  for (const cv::Point2d& q : shape) {
    const double x = q.x * std::cos(turn_rad) - q.y * std::sin(turn_rad) + at.x;
    const double y = q.x * std::sin(turn_rad) + q.y * std::cos(turn_rad) + at.y;
    polygon.emplace_back(cvRound(x * 16), cvRound(y * 16));
  }
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255), cv::LINE_8, 4);
  return mask;
}

TEST(ArShapeTest, InvariantToTranslationRotationAndScaleAndTellsTheHolesApart) {
  const std::vector<std::string> names = {"circle", "square", "rectangle", "cross"};
  std::vector<std::vector<ArShapeDescriptor>> views(names.size());
  for (size_t s = 0; s < names.size(); ++s) {
    for (double turn : {0.0, 0.3, 1.1, 2.5}) {
      for (double scale : {3.0, 4.5}) {
        views[s].push_back(DescribeRegion(Draw(Shape(names[s], scale), turn, {190 + 20 * turn, 210 - 15 * turn})));
      }
    }
  }
  double worst_within = 0, best_between = INFINITY;
  for (size_t s = 0; s < names.size(); ++s) {
    for (size_t t = s; t < names.size(); ++t) {
      for (const ArShapeDescriptor& a : views[s]) {
        for (const ArShapeDescriptor& b : views[t]) {
          const double d = ShapeDistance(a, b);
          if (s == t) worst_within = std::max(worst_within, d);
          else best_between = std::min(best_between, d);
        }
      }
    }
  }
  EXPECT_LT(worst_within, 0.5 * best_between)
      << "same shape up to " << worst_within << ", different shapes from " << best_between;
}

TEST(ArShapeTest, RefusesEmptyMasksAndBadOptions) {
  EXPECT_THROW(DescribeRegion(cv::Mat(50, 50, CV_8U, cv::Scalar(0))), std::invalid_argument);
  ArShapeOptions o;
  o.order = 0;
  EXPECT_THROW(DescribeRegion(Draw(Shape("square", 3), 0, {200, 200}), o), std::invalid_argument);
}

}  // namespace
}  // namespace servobench
