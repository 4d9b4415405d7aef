// Blob moments and labels on images drawn with known geometry.

#include "perception/blobs.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "config/config_error.h"
#include "perception/blob_tracker.h"

namespace servobench {
namespace {

// a filled, orange, rotated rectangle: centroid and axis known exactly
void DrawBar(cv::Mat& image, cv::Point2f centre, float length, float width, float angle_deg) {
  cv::Point2f corners[4];
  cv::RotatedRect(centre, cv::Size2f(length, width), angle_deg).points(corners);
  std::vector<cv::Point> polygon;
  for (const cv::Point2f& p : corners) polygon.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
  cv::fillConvexPoly(image, polygon, cv::Scalar(0, 107, 255), cv::LINE_8, 4);
}

TEST(BlobsTest, CentroidAxisAndElongationOfDrawnBars) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  DrawBar(image, {100.25f, 120.5f}, 80, 10, 30);
  DrawBar(image, {220.0f, 100.0f}, 60, 12, -70);
  BlobOptions options;
  const std::vector<Blob> blobs = DetectBlobs(image, options);
  ASSERT_EQ(blobs.size(), 2u);
  const Blob& a = blobs[0].centroid.x() < 160 ? blobs[0] : blobs[1];
  const Blob& b = blobs[0].centroid.x() < 160 ? blobs[1] : blobs[0];
  EXPECT_NEAR(a.centroid.x(), 100.25, 0.1);
  EXPECT_NEAR(a.centroid.y(), 120.5, 0.1);
  EXPECT_NEAR(a.axis_angle * 180 / M_PI, 30, 0.5);   // v down: +30° turns clockwise
  EXPECT_NEAR(a.theta * 180 / M_PI, -60, 0.5);
  EXPECT_NEAR(b.axis_angle * 180 / M_PI, -70, 0.5);
  EXPECT_NEAR(b.theta * 180 / M_PI, 20, 0.5);
  EXPECT_NEAR(a.elongation, 8, 1.0);   // the rasterised bar is a little wider than 10 px
  EXPECT_TRUE(a.axis_reliable);
  EXPECT_FALSE(a.touches_border);
}

TEST(BlobsTest, RoundBlobHasNoReliableAxisAndBorderBlobsAreFlagged) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(image, {160, 120}, 15, cv::Scalar(0, 107, 255), cv::FILLED);
  cv::circle(image, {5, 120}, 15, cv::Scalar(0, 107, 255), cv::FILLED);
  const std::vector<Blob> blobs = DetectBlobs(image, BlobOptions());
  ASSERT_EQ(blobs.size(), 2u);
  for (const Blob& b : blobs) {
    if (b.centroid.x() > 100) {
      EXPECT_FALSE(b.axis_reliable);
      EXPECT_FALSE(b.touches_border);
    } else {
      EXPECT_TRUE(b.touches_border);
    }
  }
}

TEST(BlobsTest, ThresholdsRejectOtherColoursAndBadRanges) {
  cv::Mat image(100, 100, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(image, {50, 50}, 10, cv::Scalar(255, 0, 0), cv::FILLED);   // blue
  EXPECT_TRUE(DetectBlobs(image, BlobOptions()).empty());
  ColorThresholds t;
  t.value_min = 300;
  EXPECT_THROW(t.Validate(), ConfigError);
}

// two handles of a V, drawn at any rotation: the canonical order follows the object
TEST(BlobTrackerTest, CanonicalOrderIsRotationInvariant) {
  for (double turn_deg : {0.0, 45.0, 100.0, -60.0}) {
    cv::Mat image(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
    const double t = turn_deg * M_PI / 180;
    auto rotate = [&](double x, double y) {
      return cv::Point2f(float(160 + x * std::cos(t) - y * std::sin(t)),
                         float(120 + x * std::sin(t) + y * std::cos(t)));
    };
    // handle "a" on the +x side of the V, whose axis points to +y: across the axis it
    // comes first, whatever the turn
    DrawBar(image, rotate(18, 30), 60, 8, float(turn_deg + 90 - 15));
    DrawBar(image, rotate(-18, 30), 60, 8, float(turn_deg + 90 + 15));
    const std::vector<Blob> ordered = CanonicalOrder(DetectBlobs(image, BlobOptions()));
    ASSERT_EQ(ordered.size(), 2u);
    const cv::Point2f a = rotate(18, 30);
    EXPECT_NEAR(ordered[0].centroid.x(), a.x, 1.0) << turn_deg;
    EXPECT_NEAR(ordered[0].centroid.y(), a.y, 1.0) << turn_deg;
  }
}

Blob At(double u, double v) {
  Blob b;
  b.centroid = {u, v};
  b.area_px = 100;
  return b;
}

TEST(BlobTrackerTest, KeepsLabelsAndReportsLostSplitAndJumps) {
  BlobTracker tracker(2, 20);
  TrackResult r = tracker.Update({At(100, 100), At(200, 100)});
  ASSERT_EQ(r.status, TrackStatus::kOk);
  const Eigen::Vector2d first = r.blobs[0].centroid;
  // the detections come in another order: labels follow the blobs
  r = tracker.Update({At(203, 101), At(104, 99)});
  ASSERT_EQ(r.status, TrackStatus::kOk);
  EXPECT_NEAR((r.blobs[0].centroid - first).norm(), 4.1, 0.1);
  EXPECT_EQ(tracker.Update({At(104, 99)}).status, TrackStatus::kLost);
  EXPECT_EQ(tracker.Update({At(104, 99), At(203, 101), At(150, 150)}).status, TrackStatus::kSplit);
  const TrackResult jumped = tracker.Update({At(104, 99), At(260, 101)});
  EXPECT_EQ(jumped.status, TrackStatus::kJumped);
  EXPECT_NE(jumped.detail.find("moved"), std::string::npos);
}

}  // namespace
}  // namespace servobench
