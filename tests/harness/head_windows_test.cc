// Measuring in windows (the head scenarios' servo cycles): a window's result, translated
// into the image, is the whole image's; a window that misses its features falls back to
// the whole image; and where the believed projection puts the window.

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "harness/arm.h"
#include "harness/camera.h"
#include "harness/head.h"
#include "harness/head_calibration.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/scenarios/head_task.h"
#include "harness/world.h"
#include "perception/blobs.h"
#include "perception/half_ellipse.h"
#include "perception/hand_tip.h"
#include "perception/lines.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

constexpr int kWidth = 1280, kHeight = 960;   // as the head scenarios render, 4x MSAA

struct HeadScene {
  std::unique_ptr<World> world;
  Renderer* renderer = nullptr;
  int cameras[2];
  cv::Mat Whole(int c) { return renderer->Render(*world, cameras[c]).bgr; }
  HeadRender render = [this](int c, const cv::Rect& window) {
    return renderer->RenderWindow(*world, cameras[c], window).bgr;
  };
};

// (filled in place: render refers to the scene)
void Load(HeadScene& s) {
  const SceneInfo& scene = FindScene("peg_in_hole");
  s.world = World::Load(ModelPath(scene));
  s.world->ResetToKeyframe(scene.keyframe);
  s.world->Forward();
  s.renderer = &testing::SharedRenderer({kWidth, kHeight, false, 4});
  s.cameras[0] = s.world->CameraId("head_left");
  s.cameras[1] = s.world->CameraId("head_right");
}

Matrix34d TrueM(const World& world, int c) {
  return TrueProjectionMatrix(ReadCamera(world, c == 0 ? "head_left" : "head_right", kWidth, kHeight));
}

// the hand tip in a window where the true projection puts it: one window per view, no
// fallback, the whole image's markers within the antialiasing's noise
TEST(HeadWindowsTest, TheHandTipInItsWindowIsTheWholeImagesHandTip) {
  HeadScene s;
  Load(s);
  for (int c = 0; c < 2; ++c) {
    const HandTip whole = DetectHandTip(s.Whole(c));
    ASSERT_TRUE(whole.found) << whole.detail;
    ViewCounts counts;
    const HandTip windowed = MeasureHandTip(s.render, c, *s.world, TrueM(*s.world, c), {kWidth, kHeight}, {}, counts);
    EXPECT_EQ(counts.windows, 1);
    EXPECT_EQ(counts.fallbacks, 0);
    EXPECT_EQ(counts.whole, 0);
    ASSERT_TRUE(windowed.found) << windowed.detail;
    for (int i = 0; i < 2; ++i) EXPECT_LT((windowed.markers[i] - whole.markers[i]).norm(), 0.02) << "camera " << c;
    EXPECT_NEAR(windowed.width_px, whole.width_px, 0.02);
    EXPECT_FALSE(windowed.touches_border);
  }
}

// a believed projection 300 px off: the window sees no markers, the whole image is measured
TEST(HeadWindowsTest, AWindowThatMissesTheHandFallsBackToTheWholeImage) {
  HeadScene s;
  Load(s);
  Matrix34d M = TrueM(*s.world, 0);
  M.row(0) += 300 * M.row(2);   // u shifted by 300 px
  ViewCounts counts;
  const HandTip tip = MeasureHandTip(s.render, 0, *s.world, M, {kWidth, kHeight}, {}, counts);
  EXPECT_EQ(counts.windows, 1);
  EXPECT_EQ(counts.fallbacks, 1);
  EXPECT_EQ(counts.whole, 1);
  const HandTip whole = DetectHandTip(s.Whole(0));
  ASSERT_TRUE(tip.found);
  EXPECT_EQ((tip.tip - whole.tip).norm(), 0);   // the same whole image, measured alike
  // no M (not calibrated yet): the whole image at once
  ViewCounts none;
  MeasureHandTip(s.render, 0, *s.world, Matrix34d::Zero(), {kWidth, kHeight}, {}, none);
  EXPECT_EQ(none.windows, 0);
  EXPECT_EQ(none.whole, 1);
}

TEST(HeadWindowsTest, TheWindowHoldsTheProjectedPointsAndTheMargin) {
  HeadScene s;
  Load(s);
  const Matrix34d M = TrueM(*s.world, 0);
  const CameraModel camera = ReadCamera(*s.world, "head_left", kWidth, kHeight);
  // two points in front of the head camera, 0.9 m along its axis, 5 cm apart
  const Eigen::Vector3d a = camera.X_WC * Eigen::Vector3d(-0.03, 0.01, 0.9);
  const Eigen::Vector3d b = camera.X_WC * Eigen::Vector3d(0.02, -0.02, 0.9);
  const cv::Rect w = WindowAround(M, {a, b}, 20, {kWidth, kHeight});
  ASSERT_FALSE(w.empty());
  for (const Eigen::Vector3d& P : {a, b}) {
    const Eigen::Vector2d p = camera.ProjectWorld(P);
    EXPECT_GE(p.x() - w.x, 20);
    EXPECT_GE(p.y() - w.y, 20);
    EXPECT_GE(w.x + w.width - 1 - p.x(), 20);
    EXPECT_GE(w.y + w.height - 1 - p.y(), 20);
  }
  // and no more than the margin and a pixel's rounding beyond them
  const Eigen::Vector2d pa = camera.ProjectWorld(a), pb = camera.ProjectWorld(b);
  EXPECT_LE(w.width, std::abs(pa.x() - pb.x()) + 2 * 20 + 3);
  EXPECT_LE(w.height, std::abs(pa.y() - pb.y()) + 2 * 20 + 3);
  // nothing to window: no M, a point behind the camera, a window of half the image or more
  EXPECT_TRUE(WindowAround(Matrix34d::Zero(), {a}, 20, {kWidth, kHeight}).empty());
  EXPECT_TRUE(WindowAround(M, {a, camera.X_WC * Eigen::Vector3d(0, 0, -0.5)}, 20, {kWidth, kHeight}).empty());
  EXPECT_TRUE(WindowAround(M, {a}, 400, {kWidth, kHeight}).empty());
  // clipped at the image's edge: a point 10 px inside the left edge, a 30 px margin
  const double u = 10, fu = camera.intrinsics.fu, cu = camera.intrinsics.u0;
  const cv::Rect edge = WindowAround(M, {camera.X_WC * Eigen::Vector3d((u - cu) / fu * 0.9, 0, 0.9)}, 30, {kWidth, kHeight});
  ASSERT_FALSE(edge.empty());
  EXPECT_EQ(edge.x, 0);
  EXPECT_NEAR(edge.br().x, u + 30, 2);
}

// what a window may cut: a region within guard_px of a window edge that is not the image's
TEST(HeadWindowsTest, AWindowMayCutOnlyAtItsEdgesInsideTheImage) {
  const cv::Size image(1280, 960);
  HeadView inside;
  inside.whole = false;
  inside.window = cv::Rect(100, 200, 300, 150);
  // a box (window pixels) 4 px from the left edge: cut with a guard of 4, not of 3
  EXPECT_TRUE(inside.MayCut(cv::Rect(4, 50, 20, 20), 4, image));
  EXPECT_FALSE(inside.MayCut(cv::Rect(4, 50, 20, 20), 3, image));
  // and likewise at the right (its last column is 299), top and bottom edges
  EXPECT_TRUE(inside.MayCut(cv::Rect(270, 50, 26, 20), 4, image));
  EXPECT_FALSE(inside.MayCut(cv::Rect(270, 50, 25, 20), 4, image));
  EXPECT_TRUE(inside.MayCut(cv::Rect(50, 0, 20, 20), 0, image));
  EXPECT_TRUE(inside.MayCut(cv::Rect(50, 130, 20, 20), 0, image));
  EXPECT_FALSE(inside.MayCut(cv::Rect(50, 129, 20, 20), 0, image));
  // a window at the image's corner: its edges there are the image's, nothing is cut there
  HeadView corner;
  corner.whole = false;
  corner.window = cv::Rect(0, 0, 300, 150);
  EXPECT_FALSE(corner.MayCut(cv::Rect(0, 0, 20, 20), 4, image));
  EXPECT_TRUE(corner.MayCut(cv::Rect(0, 0, 300, 20), 0, image));
  // the whole image cuts nothing
  HeadView whole;
  whole.window = cv::Rect(cv::Point(0, 0), image);
  EXPECT_FALSE(whole.MayCut(cv::Rect(0, 0, 1280, 960), 4, image));
}

// the calibration on a 4 x 4 x 4 grid (its first 16 positions in one plane, where no DLT
// is unique) without a prior: it looks at whole images until its sightings leave that
// plane, then in windows, and estimates both cameras
TEST(HeadWindowsTest, CalibrationWindowsOnceItsSightingsFixAProvisionalMatrix) {
  HeadScene s;
  Load(s);
  ArmConfig arm_config;
  arm_config.tool_site = "tcp";
  Arm arm(*s.world, arm_config);
  HeadCalibrationConfig config;
  config.centre_W = Eigen::Vector3d(0.62, 0, 0.34);
  config.half_extent_m = Eigen::Vector3d(0.07, 0.17, 0.07);
  config.points_per_axis = 4;
  ViewCounts counts;
  const HeadCalibration cal = CalibrateHead(*s.world, arm, s.render, {kWidth, kHeight}, arm.ToolPose().linear(),
                                            config, nullptr, counts);
  EXPECT_EQ(cal.positions, 64);
  for (int c = 0; c < 2; ++c) {
    EXPECT_GE(cal.cameras[c].pairs, 60) << c;
    EXPECT_LT(cal.cameras[c].rms_reprojection_px, 1.0) << c;
  }
  EXPECT_GE(counts.whole, 2 * 16);   // the first plane's
  EXPECT_GT(counts.windows, 2 * 40);
  EXPECT_LE(counts.fallbacks, 2);
}

// the pegs' measurements on a window of the image, translated, are those on the whole
// image: the region lies whole in the window and the measurement looks only near it
TEST(HeadWindowsTest, PegMeasurementsOnAWindowEqualThoseOnTheWholeImage) {
  HeadScene s;
  Load(s);
  for (int c = 0; c < 2; ++c) {
    const cv::Mat image = s.Whole(c).clone();
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    // the standing cylinder's bottom half ellipse
    const cv::Mat paint = SegmentColor(image, ColorThresholds{55, 78, 100, 255, 40, 255});
    const cv::Rect box = cv::boundingRect(paint);
    ASSERT_GT(box.area(), 100);
    const cv::Rect window = cv::Rect(box.x - 17, box.y - 23, box.width + 40, box.height + 31) & cv::Rect(0, 0, kWidth, kHeight);
    const Eigen::Vector2d origin(window.x, window.y);
    const Eigen::Vector2d n(0.05, 1);
    const LowerHalfEllipse whole = MeasureLowerHalfEllipse(paint, Saturation(image), n.normalized());
    const LowerHalfEllipse part =
        Translated(MeasureLowerHalfEllipse(paint(window), Saturation(image(window)), n.normalized()), origin);
    ASSERT_TRUE(whole.found && part.found);
    EXPECT_LT((part.tangent - whole.tangent).norm(), 1e-9);
    EXPECT_LT((part.ellipse.centre - whole.ellipse.centre).norm(), 1e-9);
    EXPECT_EQ(part.points.size(), whole.points.size());
    // the scaled-shape fit, its shape's centre given in the window's pixels
    const LowerHalfEllipse shaped_whole = MeasureLowerHalfEllipse(paint, Saturation(image), n.normalized(), {}, whole.ellipse);
    const LowerHalfEllipse shaped_part = Translated(
        MeasureLowerHalfEllipse(paint(window), Saturation(image(window)), n.normalized(), {}, Translated(whole.ellipse, -origin)),
        origin);
    EXPECT_LT((shaped_part.tangent - shaped_whole.tangent).norm(), 1e-9);
    // the standing cuboid's bottom edge
    const cv::Mat yellow = SegmentColor(image, ColorThresholds{18, 34, 100, 255, 40, 255});
    const cv::Rect ybox = cv::boundingRect(yellow);
    const cv::Rect ywindow = cv::Rect(ybox.x - 9, ybox.y - 12, ybox.width + 30, ybox.height + 20) & cv::Rect(0, 0, kWidth, kHeight);
    const BottomEdge edge_whole = FindMaskBottomEdge(yellow, gray);
    const BottomEdge edge_part = Translated(FindMaskBottomEdge(yellow(ywindow), gray(ywindow)), Eigen::Vector2d(ywindow.x, ywindow.y));
    ASSERT_TRUE(edge_whole.found && edge_part.found);
    EXPECT_LT((edge_part.midpoint - edge_whole.midpoint).norm(), 1e-9);
    for (int i = 0; i < 2; ++i) EXPECT_LT((edge_part.corners[i] - edge_whole.corners[i]).norm(), 1e-9);
    EXPECT_NEAR(edge_part.line.mean_v, edge_whole.line.mean_v, 1e-9);
    EXPECT_NEAR(edge_part.angle_deg, edge_whole.angle_deg, 1e-9);
  }
}

}  // namespace
}  // namespace servobench
