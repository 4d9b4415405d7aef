// Segmentation against images drawn with known regions: the difference of two images is
// where they were drawn differently, the nearest region is the one whose centre is
// nearest, and an object held by a hand that moved a few pixels is the object alone with
// the hand's shift found.

#include "perception/segmentation.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace servobench {
namespace {

const cv::Scalar kBackground(90, 90, 90);

TEST(SegmentationTest, TheDifferenceIsWhereTheImagesWereDrawnDifferently) {
  cv::Mat a(60, 80, CV_8UC3, kBackground), b = a.clone();
  cv::rectangle(b, cv::Rect(10, 20, 15, 5), cv::Scalar(90, 90, 200), cv::FILLED);   // red only
  cv::rectangle(b, cv::Rect(50, 5, 4, 4), cv::Scalar(100, 100, 100), cv::FILLED);   // within threshold
  const cv::Mat d = ImageDifference(a, b);
  EXPECT_EQ(cv::countNonZero(d), 15 * 5);
  EXPECT_EQ(d.at<uchar>(22, 12), 255);
  EXPECT_EQ(d.at<uchar>(6, 51), 0);
}

TEST(SegmentationTest, TheNearestRegionOfEnoughAreaIsChosen) {
  cv::Mat mask = cv::Mat::zeros(100, 100, CV_8U);
  cv::rectangle(mask, cv::Rect(10, 10, 10, 10), 255, cv::FILLED);   // centre (14.5, 14.5)
  cv::rectangle(mask, cv::Rect(70, 70, 10, 10), 255, cv::FILLED);   // centre (74.5, 74.5)
  cv::rectangle(mask, cv::Rect(40, 40, 3, 3), 255, cv::FILLED);     // nearest, too small
  const cv::Mat near_far = NearestRegion(mask, Eigen::Vector2d(60, 60), 30);
  EXPECT_EQ(cv::countNonZero(near_far), 100);
  EXPECT_EQ(near_far.at<uchar>(75, 75), 255);
  EXPECT_TRUE(NearestRegion(mask, Eigen::Vector2d(60, 60), 1000).empty());
}

TEST(SegmentationTest, AHeldObjectIsSeparatedFromAHandThatMoved) {
  const cv::Mat background(120, 160, CV_8UC3, kBackground);
  // a textured hand (so that correlation has something to find), drawn at two places
  auto draw_hand = [](cv::Mat* image, cv::Point at) {
    cv::rectangle(*image, cv::Rect(at.x, at.y, 30, 20), cv::Scalar(30, 160, 30), cv::FILLED);
    cv::rectangle(*image, cv::Rect(at.x + 5, at.y + 4, 8, 6), cv::Scalar(220, 220, 220), cv::FILLED);
    cv::circle(*image, at + cv::Point(22, 12), 4, cv::Scalar(10, 10, 10), cv::FILLED);
  };
  cv::Mat hand = background.clone(), object = background.clone();
  draw_hand(&hand, {60, 40});
  draw_hand(&object, {63, 42});   // the hand came back 3 px right, 2 px down
  const cv::Rect peg(70, 62, 16, 24);   // below the hand, holding it
  cv::rectangle(object, peg, cv::Scalar(200, 40, 40), cv::FILLED);
  const HeldObject held = SegmentHeldObject(object, hand, background);
  ASSERT_TRUE(held.template_offset);
  EXPECT_EQ(*held.template_offset, cv::Point(3, 2));
  EXPECT_EQ(cv::countNonZero(held.region), peg.area());
  EXPECT_EQ(cv::boundingRect(held.region), peg);
}

}  // namespace
}  // namespace servobench
