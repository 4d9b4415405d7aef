// Blob moments and labels on images drawn with known geometry; detection in a window
// against detection in the whole image.

#include "perception/blobs.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "config/config_error.h"
#include "config/json_archive.h"
#include "perception/blob_tracker.h"
#include "tests/perception/same_blobs.h"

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

// a filled ellipse of semi-axes a along u and b along v: in the plane its central moments
// are μ20 = π a³b/4, μ02 = π ab³/4, μ40 = π a⁵b/8, μ04 = π ab⁵/8, μ22 = π a³b³/24 and the
// odd ones 0; a drawn triangle's, to order 3, are OpenCV's own (cv::moments of the mask)
TEST(BlobsTest, CentralMomentsToOrderFourOfADrawnEllipseAndTriangle) {
  cv::Mat image(300, 400, CV_8UC3, cv::Scalar(0, 0, 0));
  const double a = 60, b = 30;
  // every pixel whose centre lies inside (OpenCV's drawn ellipse is half a pixel larger)
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < 200; ++u) {
      if (std::pow((u - 120.3) / a, 2) + std::pow((v - 150.6) / b, 2) <= 1) image.at<cv::Vec3b>(v, u) = {0, 107, 255};
    }
  }
  const std::vector<cv::Point> triangle = {{250, 60}, {380, 110}, {280, 260}};
  cv::fillConvexPoly(image, triangle, cv::Scalar(0, 107, 255));
  const std::vector<Blob> blobs = DetectBlobs(image, BlobOptions());
  ASSERT_EQ(blobs.size(), 2u);
  const Blob& ellipse = blobs[0].centroid.x() < 200 ? blobs[0] : blobs[1];
  const Blob& tri = blobs[0].centroid.x() < 200 ? blobs[1] : blobs[0];
  const double (&mu)[5][5] = ellipse.moments.mu;
  const double scale4 = M_PI * a * a * a * b / 4, scale6 = M_PI * std::pow(a, 5) * b / 8;
  EXPECT_NEAR(mu[2][0] / scale4, 1, 0.01);
  EXPECT_NEAR(mu[0][2] / (M_PI * a * b * b * b / 4), 1, 0.01);
  EXPECT_NEAR(mu[4][0] / scale6, 1, 0.01);
  EXPECT_NEAR(mu[0][4] / (M_PI * a * std::pow(b, 5) / 8), 1, 0.01);
  EXPECT_NEAR(mu[2][2] / (M_PI * std::pow(a * b, 3) / 24), 1, 0.01);
  EXPECT_NEAR(mu[1][1] / scale4, 0, 1e-3);
  for (const auto& [p, q] : {std::pair{3, 0}, {2, 1}, {1, 2}, {0, 3}, {3, 1}, {1, 3}}) {
    EXPECT_NEAR(mu[p][q] / (p + q == 3 ? scale4 * a : scale6), 0, 1e-3) << p << q;
  }
  cv::Mat mask = cv::Mat::zeros(image.size(), CV_8U);
  cv::fillConvexPoly(mask, triangle, 255);
  const cv::Moments m = cv::moments(mask, true);
  const double (&t)[5][5] = tri.moments.mu;
  EXPECT_NEAR(t[2][0] / m.mu20, 1, 1e-9);
  EXPECT_NEAR(t[1][1] / m.mu11, 1, 1e-9);
  EXPECT_NEAR(t[0][2] / m.mu02, 1, 1e-9);
  EXPECT_NEAR(t[3][0] / m.mu30, 1, 1e-6);
  EXPECT_NEAR(t[2][1] / m.mu21, 1, 1e-6);
  EXPECT_NEAR(t[1][2] / m.mu12, 1, 1e-6);
  EXPECT_NEAR(t[0][3] / m.mu03, 1, 1e-6);
}

TEST(BlobsTest, ThresholdsRejectOtherColoursAndBadRanges) {
  cv::Mat image(100, 100, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(image, {50, 50}, 10, cv::Scalar(255, 0, 0), cv::FILLED);   // blue
  EXPECT_TRUE(DetectBlobs(image, BlobOptions()).empty());
  ColorThresholds t;
  t.value_min = 300;
  EXPECT_THROW(ValidateConfig(t), ConfigError);
}

// bars hard-edged and antialiased (their edge pixels' colours straddle the thresholds),
// discs, specks below the smallest area, and blobs cut by the image border
cv::Mat Clutter() {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  DrawBar(image, {100.25f, 120.5f}, 80, 10, 30);
  DrawBar(image, {220.0f, 100.0f}, 60, 12, -70);
  DrawBar(image, {5.0f, 30.0f}, 50, 9, 80);   // cut by the left border
  cv::ellipse(image, cv::Point(250 * 16, 200 * 16), cv::Size(30 * 16, 7 * 16), 20, 0, 360, cv::Scalar(0, 107, 255),
              cv::FILLED, cv::LINE_AA, 4);
  cv::ellipse(image, cv::Point(160 * 16 + 5, 40 * 16 + 11), cv::Size(12 * 16, 12 * 16), 0, 0, 360,
              cv::Scalar(0, 107, 255), cv::FILLED, cv::LINE_AA, 4);
  cv::circle(image, {300, 235}, 12, cv::Scalar(0, 120, 240), cv::FILLED);   // cut by the bottom border
  cv::rectangle(image, cv::Rect(60, 200, 3, 3), cv::Scalar(0, 107, 255), cv::FILLED);   // a speck: 9 px
  cv::rectangle(image, cv::Rect(140, 180, 2, 4), cv::Scalar(0, 107, 255), cv::FILLED);  // and another
  return image;
}

// whether any pixel of the mask lies on an edge of the window that is inside the image
bool MaskReachesInnerEdge(const cv::Mat& mask, const cv::Rect& w) {
  auto any = [&](const cv::Rect& line) { return cv::countNonZero(mask(line)) > 0; };
  return (w.x > 0 && any({w.x, w.y, 1, w.height})) || (w.y > 0 && any({w.x, w.y, w.width, 1})) ||
         (w.br().x < mask.cols && any({w.br().x - 1, w.y, 1, w.height})) ||
         (w.br().y < mask.rows && any({w.x, w.br().y - 1, w.width, 1}));
}

// the whole image's blobs whose bounding box lies in the window and keeps off its edges
// inside the image: those the window must report bit for bit
std::vector<Blob> WhollyInside(const std::vector<Blob>& blobs, const cv::Rect& w, const cv::Size& image) {
  const cv::Rect inner(w.x > 0 ? w.x + 1 : 0, w.y > 0 ? w.y + 1 : 0, 0, 0);
  const int right = w.br().x < image.width ? w.br().x - 1 : image.width;
  const int bottom = w.br().y < image.height ? w.br().y - 1 : image.height;
  const cv::Rect keep(inner.x, inner.y, right - inner.x, bottom - inner.y);
  std::vector<Blob> inside;
  for (const Blob& b : blobs) {
    if ((b.bounding_box & keep) == b.bounding_box) inside.push_back(b);
  }
  return inside;
}

// SegmentColor converts only the pixels whose largest channel (HSV's V) can be inside
// the box: against OpenCV's whole conversion and inRange, over every one of the 2^24
// colours, for boxes with hue ranges plain and wrapping, and value limits at both ends
TEST(BlobsTest, SegmentColorIsOpenCvsHsvBoxForEveryColour) {
  cv::Mat every(4096, 4096, CV_8UC3);
  for (int i = 0; i < (1 << 24); ++i) {
    every.at<cv::Vec3b>(i >> 12, i & 4095) = cv::Vec3b(i & 255, (i >> 8) & 255, i >> 16);
  }
  cv::Mat hsv;
  cv::cvtColor(every, hsv, cv::COLOR_BGR2HSV);
  auto reference = [&](const ColorThresholds& t) {
    cv::Mat low, high;
    if (t.hue_min <= t.hue_max) {
      cv::inRange(hsv, cv::Scalar(t.hue_min, t.saturation_min, t.value_min),
                  cv::Scalar(t.hue_max, t.saturation_max, t.value_max), low);
      return low;
    }
    cv::inRange(hsv, cv::Scalar(0, t.saturation_min, t.value_min), cv::Scalar(t.hue_max, t.saturation_max, t.value_max), low);
    cv::inRange(hsv, cv::Scalar(t.hue_min, t.saturation_min, t.value_min), cv::Scalar(179, t.saturation_max, t.value_max), high);
    return cv::Mat(low | high);
  };
  for (const ColorThresholds& t : {ColorThresholds{},                          // the pliers' orange
                                   ColorThresholds{170, 8, 120, 255, 60, 255},  // the hand tip's red, wrapping
                                   ColorThresholds{55, 78, 100, 255, 40, 255},  // the cylinder's green
                                   ColorThresholds{0, 179, 0, 255, 0, 255},     // everything
                                   ColorThresholds{90, 130, 0, 40, 200, 230},   // pale, a V band
                                   ColorThresholds{0, 0, 0, 0, 0, 0}}) {        // only black
    const cv::Mat expected = reference(t);
    const cv::Mat mask = SegmentColor(every, t);
    ASSERT_EQ(mask.size(), every.size());
    EXPECT_EQ(cv::countNonZero(mask != expected), 0) << "hue " << t.hue_min << ".." << t.hue_max;
    EXPECT_GT(cv::countNonZero(expected), 0);
  }
  // a window (not continuous in memory) like the whole
  const cv::Rect window(100, 200, 777, 555);
  EXPECT_EQ(cv::countNonZero(SegmentColor(every(window), {}) != reference({})(window)), 0);
}

TEST(BlobWindowTest, AWindowReportsTheWholeImagesBlobsInsideItBitForBit) {
  const cv::Mat image = Clutter();
  const BlobOptions options;
  const std::vector<Blob> whole = DetectBlobs(image, options);
  ASSERT_EQ(whole.size(), 6u);
  const cv::Mat mask = SegmentColor(image, options.color);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> x(-40, 320), y(-40, 240), size(1, 360);
  int clean = 0, cut = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const cv::Rect asked(x(rng), y(rng), size(rng), size(rng));
    const cv::Rect w = asked & cv::Rect(0, 0, image.cols, image.rows);
    if (w.empty()) continue;
    const std::string where = "window (" + std::to_string(w.x) + ", " + std::to_string(w.y) + ") " +
                              std::to_string(w.width) + " x " + std::to_string(w.height);
    // per pixel: the window's mask is the crop of the whole image's
    EXPECT_EQ(cv::countNonZero(SegmentColor(image(w), options.color) != mask(w)), 0) << where;
    const WindowBlobs found = DetectBlobsInWindow(image, asked, options);
    EXPECT_EQ(found.cut_by_window, MaskReachesInnerEdge(mask, w)) << where;
    const std::vector<Blob> inside = WhollyInside(whole, w, image.size());
    if (!found.cut_by_window) {
      ++clean;
      testing::ExpectSameBlobs(found.blobs, inside, where);
    } else {
      ++cut;
      // what lies wholly inside is still exact; the cut pieces come besides
      for (const Blob& b : inside) {
        const auto same = std::find_if(found.blobs.begin(), found.blobs.end(),
                                       [&](const Blob& f) { return f.bounding_box == b.bounding_box; });
        ASSERT_NE(same, found.blobs.end()) << where;
        testing::ExpectSameBlob(*same, b, where);
      }
    }
  }
  EXPECT_GT(clean, 40);   // both kinds of window were tried
  EXPECT_GT(cut, 40);
  // the whole image as a window is DetectBlobs
  const WindowBlobs all = DetectBlobsInWindow(image, cv::Rect(0, 0, 320, 240), options);
  EXPECT_FALSE(all.cut_by_window);
  testing::ExpectSameBlobs(all.blobs, whole, "the whole image");
}

TEST(BlobWindowTest, AComponentCutByTheWindowIsFlaggedButTheImageBorderIsNoCut) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  DrawBar(image, {100.0f, 120.0f}, 80, 10, 0);   // u from 60 to 140
  const Blob bar = DetectBlobs(image, BlobOptions()).at(0);
  // the window's left edge through the bar: a piece of it, flagged
  const WindowBlobs cut = DetectBlobsInWindow(image, cv::Rect(100, 80, 100, 80), BlobOptions());
  EXPECT_TRUE(cut.cut_by_window);
  ASSERT_EQ(cut.blobs.size(), 1u);
  EXPECT_LT(cut.blobs[0].area_px, 0.6 * bar.area_px);
  EXPECT_EQ(cut.blobs[0].bounding_box.x, 100);
  // a speck too small to be a blob, on the window's edge, still flags it: it may be the
  // end of a large blob outside
  cv::rectangle(image, cv::Rect(200, 30, 2, 2), cv::Scalar(0, 107, 255), cv::FILLED);
  const WindowBlobs speck = DetectBlobsInWindow(image, cv::Rect(40, 31, 200, 150), BlobOptions());
  EXPECT_TRUE(speck.cut_by_window);
  ASSERT_EQ(speck.blobs.size(), 1u);
  testing::ExpectSameBlob(speck.blobs[0], bar, "bar beside the speck");
  // a bar cut by the image's border, in a window along that border: not cut by the window,
  // and touches_border as in the whole image
  DrawBar(image, {10.0f, 200.0f}, 60, 10, 0);
  const Blob at_border = DetectBlobs(image, BlobOptions()).at(1);
  ASSERT_TRUE(at_border.touches_border);
  const WindowBlobs along = DetectBlobsInWindow(image, cv::Rect(-10, 180, 70, 40), BlobOptions());
  EXPECT_FALSE(along.cut_by_window);
  ASSERT_EQ(along.blobs.size(), 1u);
  testing::ExpectSameBlob(along.blobs[0], at_border, "bar at the border");
  EXPECT_THROW(DetectBlobsInWindow(image, cv::Rect(320, 0, 10, 10), BlobOptions()), std::out_of_range);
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
