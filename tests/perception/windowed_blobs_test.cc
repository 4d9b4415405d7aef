// The windowed blob detector on drawn sequences: each frame's blobs bit for bit those of
// the whole image, searched in a window while the blobs move smoothly, and in the whole
// image when a blob jumps out of the window, reaches its edge, or nothing came before.

#include "perception/windowed_blobs.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/perception/same_blobs.h"

namespace servobench {
namespace {

struct Bar {
  cv::Point2f centre;
  float length, width, angle_deg;
};

// orange antialiased bars on a dark background
cv::Mat Frame(const std::vector<Bar>& bars) {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(5, 5, 5));
  for (const Bar& bar : bars) {
    cv::Point2f corners[4];
    cv::RotatedRect(bar.centre, cv::Size2f(bar.length, bar.width), bar.angle_deg).points(corners);
    std::vector<cv::Point> polygon;
    for (const cv::Point2f& p : corners) polygon.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
    cv::fillConvexPoly(image, polygon, cv::Scalar(0, 107, 255), cv::LINE_AA, 4);
  }
  return image;
}

// two handles of a V, turned by turn_deg about (u, v)
std::vector<Bar> Handles(float u, float v, float turn_deg) {
  const float t = turn_deg * float(M_PI) / 180;
  auto at = [&](float x, float y) {
    return cv::Point2f(u + x * std::cos(t) - y * std::sin(t), v + x * std::sin(t) + y * std::cos(t));
  };
  return {{at(15, 0), 50, 8, turn_deg + 75}, {at(-15, 0), 50, 8, turn_deg + 105}};
}

TEST(WindowedBlobDetectorTest, FollowsSmoothlyMovingBlobsInAWindowAndAgreesWithTheWholeImage) {
  const BlobOptions options;
  WindowedBlobDetector detector(options);
  int windowed = 0;
  const int frames = 40;
  for (int k = 0; k < frames; ++k) {
    // up to about 4 px and 2 degrees a frame, faster in the middle
    const float s = 0.5f * (1 - std::cos(float(M_PI) * k / (frames - 1)));
    const cv::Mat image = Frame(Handles(90 + 120 * s, 80 + 60 * s, 50 * s));
    const std::vector<Blob> whole = DetectBlobs(image, options);
    ASSERT_EQ(whole.size(), 2u) << "frame " << k;
    testing::ExpectSameBlobs(detector.Detect(image), whole, "frame " + std::to_string(k));
    if (k == 0) {
      EXPECT_FALSE(detector.windowed()) << "nothing came before the first frame";
    }
    if (detector.windowed()) {
      ++windowed;
      EXPECT_LT(detector.window().area(), image.total() / 3) << "frame " << k;
    }
  }
  EXPECT_EQ(windowed, frames - 1);
}

TEST(WindowedBlobDetectorTest, ABlobThatJumpsOutOfTheWindowIsFoundInTheWholeImage) {
  const BlobOptions options;
  WindowedBlobDetector detector(options);
  std::vector<Bar> bars = Handles(100, 100, 0);
  detector.Detect(Frame(bars));
  ASSERT_FALSE(detector.windowed());
  detector.Detect(Frame(bars));
  ASSERT_TRUE(detector.windowed());
  const cv::Rect window = detector.window();
  // one handle leaps far beyond the window: the window holds one blob of two
  bars[1].centre += cv::Point2f(150, 90);
  cv::Mat image = Frame(bars);
  ASSERT_FALSE(window.contains(bars[1].centre));
  ASSERT_EQ(DetectBlobsInWindow(image, window, options).blobs.size(), 1u);
  testing::ExpectSameBlobs(detector.Detect(image), DetectBlobs(image, options), "after the jump");
  EXPECT_FALSE(detector.windowed());
  EXPECT_EQ(detector.window(), window);
  // and it jumps back halfway, onto the window's edge: cut there, searched whole again
  bars[1].centre -= cv::Point2f(150, 90);
  bars[1].centre.x += float(window.br().x - bars[1].centre.x);
  image = Frame(bars);
  detector.Reset();
  detector.Detect(Frame(Handles(100, 100, 0)));
  detector.Detect(Frame(Handles(100, 100, 0)));
  ASSERT_EQ(detector.window(), window);
  ASSERT_TRUE(DetectBlobsInWindow(image, window, options).cut_by_window);
  testing::ExpectSameBlobs(detector.Detect(image), DetectBlobs(image, options), "at the window's edge");
  EXPECT_FALSE(detector.windowed());
}

TEST(WindowedBlobDetectorTest, TheMarginGrowsWithTheMotion) {
  const BlobOptions options;
  WindowedBlobDetector detector(options);
  // 20 px a frame: beyond the least margin (16 px), so the second frame is searched whole;
  // from then on the window reaches the last motion and the slack (28 px) beyond the
  // last frame's blobs, and follows
  cv::Rect before;
  for (int k = 0; k < 6; ++k) {
    const cv::Mat image = Frame(Handles(60 + 20.0f * k, 120, 0));
    const std::vector<Blob> whole = DetectBlobs(image, options);
    testing::ExpectSameBlobs(detector.Detect(image), whole, "frame " + std::to_string(k));
    EXPECT_EQ(detector.windowed(), k >= 2) << "frame " << k;
    if (k >= 2) {
      EXPECT_LE(detector.window().x, before.x - 28) << "frame " << k;
      EXPECT_GE(detector.window().br().x, before.br().x + 28) << "frame " << k;
    }
    before = whole[0].bounding_box | whole[1].bounding_box;
  }
}

TEST(WindowedBlobDetectorTest, ANewBlobInsideTheWindowIsReportedAndResetSearchesTheWholeImage) {
  const BlobOptions options;
  WindowedBlobDetector detector(options);
  std::vector<Bar> bars = Handles(160, 120, 30);
  detector.Detect(Frame(bars));
  // a third blob below the handles' ends: more blobs than before, wholly inside the window
  bars.push_back({{135, 148}, 12, 6, 0});
  cv::Mat image = Frame(bars);
  const std::vector<Blob> three = detector.Detect(image);
  EXPECT_TRUE(detector.windowed());
  EXPECT_EQ(three.size(), 3u);
  testing::ExpectSameBlobs(three, DetectBlobs(image, options), "a third blob");
  detector.Reset();
  testing::ExpectSameBlobs(detector.Detect(image), DetectBlobs(image, options), "after Reset");
  EXPECT_FALSE(detector.windowed());
  // a frame without blobs leaves no window: the next frame is searched whole
  EXPECT_TRUE(detector.Detect(Frame({})).empty());
  detector.Detect(image);
  EXPECT_FALSE(detector.windowed());
  EXPECT_TRUE(detector.window().empty());
}

}  // namespace
}  // namespace servobench
