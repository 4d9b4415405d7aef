// The dots detector on synthetic images: each disc found by its hue at its centre, a
// missing colour named, a disc cut by the image edge flagged; the windowed detector the
// same as the whole image's along a moving target.

#include "perception/dots.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "config/config_error.h"
#include "tests/perception/same_blobs.h"

namespace servobench {
namespace {

// a disc of dot i's hue, fully saturated, drawn at 8× sub-pixel precision
void Disc(cv::Mat* bgr, int label, const cv::Point2d& centre, double radius) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(kDotHues[label], 255, 230)), pixel;
  cv::cvtColor(hsv, pixel, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = pixel.at<cv::Vec3b>(0, 0);
  cv::circle(*bgr, cv::Point(cvRound(centre.x * 8), cvRound(centre.y * 8)), cvRound(radius * 8),
             cv::Scalar(c[0], c[1], c[2]), cv::FILLED, cv::LINE_AA, 3);
}

TEST(DotDetectionTest, EachDotIsFoundByItsHueAtItsCentre) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  const cv::Point2d centres[] = {{60.25, 50.5}, {250.75, 40.125}, {200.5, 190.25}, {90.0, 170.75}, {160.5, 120.5}, {290.25, 200.0}};
  for (int i = 0; i < kMaxDots; ++i) Disc(&image, i, centres[i], 6);
  const DotDetection d = DetectDots(image, kMaxDots, DotOptions{});
  ASSERT_TRUE(d.all_found()) << d.Missing();
  for (int i = 0; i < kMaxDots; ++i) {
    // OpenCV's pixel centres are at integer coordinates, as ours
    EXPECT_NEAR(d.dots[i].centroid.x(), centres[i].x, 0.1) << DotColorName(i);
    EXPECT_NEAR(d.dots[i].centroid.y(), centres[i].y, 0.1) << DotColorName(i);
    EXPECT_FALSE(d.dots[i].touches_border);
  }
  EXPECT_FALSE(d.any_at_border());
}

TEST(DotDetectionTest, AMissingDotIsNamedAndOneAtTheEdgeIsFlagged) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  Disc(&image, 0, {100, 100}, 6);
  Disc(&image, 1, {2, 120}, 6);   // cut by the left edge
  Disc(&image, 3, {200, 100}, 6);
  const DotDetection d = DetectDots(image, 4, DotOptions{});
  EXPECT_FALSE(d.all_found());
  EXPECT_EQ(d.Missing(), "dot 2 (green)");
  EXPECT_TRUE(d.dots[1].touches_border);
  EXPECT_TRUE(d.any_at_border());
  EXPECT_THROW(DetectDots(image, 7, DotOptions{}), ConfigError);
}

// the six dots on a square turning and sliding across the image, 3 px a frame or less,
// with dot 2 (green) leaping across the image at frame 12
cv::Mat TargetFrame(int k) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  const double turn = 0.04 * k;
  for (int i = 0; i < kMaxDots; ++i) {
    const double a = turn + 2 * M_PI * i / kMaxDots;
    cv::Point2d centre(100 + 2.5 * k + 40 * std::cos(a), 90 + 1.5 * k + 40 * std::sin(a));
    if (i == 2 && k >= 12) centre += cv::Point2d(120, 60);
    Disc(&image, i, centre, 5 + 0.05 * k);
  }
  return image;
}

TEST(DotDetectionTest, TheWindowedDetectorFindsWhatTheWholeImageShows) {
  WindowedDotDetector detector(kMaxDots, DotOptions{});
  for (int k = 0; k < 24; ++k) {
    const cv::Mat image = TargetFrame(k);
    const DotDetection whole = DetectDots(image, kMaxDots, DotOptions{});
    const DotDetection windowed = detector.Detect(image);
    ASSERT_TRUE(whole.all_found()) << "frame " << k;
    EXPECT_EQ(windowed.found, whole.found) << "frame " << k;
    testing::ExpectSameBlobs(windowed.dots, whole.dots, "frame " + std::to_string(k));
    // every hue in its window but on the first frame and where green leaps
    EXPECT_EQ(detector.windowed_hues(), k == 0 ? 0 : k == 12 ? kMaxDots - 1 : kMaxDots) << "frame " << k;
  }
  detector.Reset();
  detector.Detect(TargetFrame(0));
  EXPECT_EQ(detector.windowed_hues(), 0);
  EXPECT_THROW(WindowedDotDetector(0, DotOptions{}), ConfigError);
}

}  // namespace
}  // namespace servobench
