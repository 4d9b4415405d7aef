// Half-ellipse and line fits on synthetic points with known truth (the rendered-image
// checks are in tests/harness/peg_perception_test.cc).

#include "perception/half_ellipse.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "perception/lines.h"

namespace servobench {
namespace {

Ellipse Truth() {
  Ellipse e;
  e.centre = {320.3, 241.7};
  e.a = 24;
  e.b = 15;
  e.angle = 0.08;
  return e;
}

// the lower half (v below the centre) with noise, plus outliers
std::vector<Eigen::Vector2d> LowerHalf(const Ellipse& e, double noise, int outliers) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, noise);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i <= 60; ++i) {
    const Eigen::Vector2d p = e.PointAt(M_PI * i / 60.0);   // t in [0, π]: +v side
    points.push_back(p + Eigen::Vector2d(n(rng), n(rng)));
  }
  std::uniform_real_distribution<double> u(-30, 30);
  for (int i = 0; i < outliers; ++i) points.push_back(e.centre + Eigen::Vector2d(u(rng), u(rng) + 20));
  return points;
}

TEST(HalfEllipseTest, ARandomizedHoughFitOfAHalfArcFindsItsTangentPointDespiteOutliers) {
  const Ellipse truth = Truth();
  const HalfEllipseFit fit = FitHalfEllipse(LowerHalf(truth, 0.1, 15));
  ASSERT_TRUE(fit.found) << fit.detail;
  EXPECT_GE(fit.support, 55);
  const Eigen::Vector2d n = DownwardNormal(Eigen::Vector2d(1, 0.05));
  EXPECT_LT((fit.ellipse.TangentPoint(n) - truth.TangentPoint(n)).norm(), 0.15);
  // the tangent point is the support point: no point of the ellipse lies farther along n
  double best = -1e18;
  for (int i = 0; i < 20000; ++i) best = std::max(best, n.dot(truth.PointAt(2 * M_PI * i / 20000)));
  EXPECT_NEAR(n.dot(truth.TangentPoint(n)), best, 1e-6);
}

TEST(HalfEllipseTest, TheScaledShapeFitRecoversCentreAndScaleFromAHalfArc) {
  const Ellipse rim = Truth();
  Ellipse peg = rim;
  peg.a *= 0.88;
  peg.b *= 0.88;
  peg.centre += Eigen::Vector2d(3.2, -6.1);
  const HalfEllipseFit fit = FitScaledEllipse(LowerHalf(peg, 0.1, 10), rim);
  ASSERT_TRUE(fit.found) << fit.detail;
  EXPECT_LT((fit.ellipse.centre - peg.centre).norm(), 0.1);
  EXPECT_NEAR(fit.ellipse.a / rim.a, 0.88, 0.005);
  // a free fit to the same half arc leaves the centre looser
  const HalfEllipseFit free = FitHalfEllipse(LowerHalf(peg, 0.1, 10));
  ASSERT_TRUE(free.found);
  EXPECT_GT((free.ellipse.centre - peg.centre).norm(), (fit.ellipse.centre - peg.centre).norm());
}

TEST(HalfEllipseTest, TooFewPointsAreReportedNotFitted) {
  const HalfEllipseFit fit = FitHalfEllipse({{0, 0}, {1, 1}, {2, 0}});
  EXPECT_FALSE(fit.found);
  EXPECT_NE(fit.detail.find("boundary points"), std::string::npos);
}

TEST(LinesTest, TheDominantLineOfTwoEdgesIsTheLongerAndItsCornerTheirIntersection) {
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 60; ++i) points.emplace_back(100 + i, 200 + 0.05 * i);   // long edge
  for (int i = 1; i < 15; ++i) points.emplace_back(160 + 0.3 * i, 203 - i);    // short edge
  const ImageLine line = FitDominantLine(points);
  // the short edge's first points lie within the vote band near the corner: a small pull
  EXPECT_NEAR(line.AngleDeg(), std::atan(0.05) * 180 / M_PI, 0.3);
  EXPECT_GE(line.support, 60);
  ImageLine other;
  other.point = {160, 203};
  other.direction = Eigen::Vector2d(0.3, -1).normalized();
  const Eigen::Vector2d corner = Intersect(line, other);
  EXPECT_LT((corner - Eigen::Vector2d(160, 203)).norm(), 0.25);
}

TEST(LinesTest, BoundaryPointsOfAnAntialiasedEdgeAreSubPixel) {
  // a horizontal edge at v = 49.1 (pixel centres at integers) rendered with area
  // coverage: the rows above it are the region
  cv::Mat gray(100, 40, CV_8U), mask(100, 40, CV_8U);
  for (int v = 0; v < 100; ++v) {
    const double coverage = std::max(0.0, std::min(1.0, 49.1 + 0.5 - v));   // of [v − ½, v + ½]
    for (int u = 0; u < 40; ++u) {
      gray.at<uint8_t>(v, u) = static_cast<uint8_t>(40 + 160 * (1 - coverage));
      mask.at<uint8_t>(v, u) = coverage >= 0.5 ? 255 : 0;
    }
  }
  const std::vector<Eigen::Vector2d> points = BoundaryPoints(mask, gray, cv::Rect(0, 0, 40, 100), BoundarySide::kBottom);
  ASSERT_EQ(points.size(), 40u);
  // whole-pixel boundaries would say 49.5 (the lowest region row's edge): 0.4 off
  for (const Eigen::Vector2d& p : points) EXPECT_NEAR(p.y(), 49.1, 0.25);
}

}  // namespace
}  // namespace servobench
