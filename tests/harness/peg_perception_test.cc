// Half ellipses, tangent points and straight edges on rendered head images (Pauli et al.,
// §6, §7), judged against the projections of the true 3D geometry: the round hole's rim,
// the standing cylinder's bottom edge, the rectangular hole's corners and the standing
// cuboid's bottom edge in the home keyframe.

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "harness/camera.h"
#include "harness/head.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blobs.h"
#include "perception/board.h"
#include "perception/half_ellipse.h"
#include "perception/lines.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

constexpr int kWidth = 640, kHeight = 480;

struct Views {
  std::unique_ptr<World> world;
  cv::Mat bgr[2];
  CameraModel camera[2];
};

Views RenderHome(double zoom) {
  Views v;
  const SceneInfo& scene = FindScene("peg_in_hole");
  v.world = World::Load(ModelPath(scene));
  v.world->ResetToKeyframe(scene.keyframe);
  StereoHead head(*v.world);
  head.SetZoom(zoom);
  v.world->Forward();
  // antialiased, as the head scenarios render: sub-pixel edges need it
  Renderer& renderer = testing::SharedRenderer({kWidth, kHeight, false, 4});
  const char* names[2] = {"head_left", "head_right"};
  for (int c = 0; c < 2; ++c) {
    v.bgr[c] = renderer.Render(*v.world, v.world->CameraId(names[c])).bgr;
    v.camera[c] = ReadCamera(*v.world, names[c], kWidth, kHeight);
  }
  return v;
}

// the 3D circle's points, centre p, radius r, horizontal
std::vector<Eigen::Vector3d> Circle(const Eigen::Vector3d& p, double r, int n = 2000) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    points.push_back(p + r * Eigen::Vector3d(std::cos(t), std::sin(t), 0));
  }
  return points;
}

// the index of the circle point whose image lies farthest along the normal n
int TangentIndex(const std::vector<Eigen::Vector3d>& circle, const CameraModel& camera,
                 const Eigen::Vector2d& n) {
  int best = 0;
  double best_value = -1e18;
  for (size_t i = 0; i < circle.size(); ++i) {
    const double value = n.dot(camera.ProjectWorld(circle[i]));
    if (value > best_value) {
      best_value = value;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// the image direction of the board's bottom front edge (world y at the board's front)
Eigen::Vector2d TrueBottomDirection(const CameraModel& camera) {
  const Eigen::Vector2d a = camera.ProjectWorld(Eigen::Vector3d(0.69, -0.1, 0.2));
  const Eigen::Vector2d b = camera.ProjectWorld(Eigen::Vector3d(0.69, 0.1, 0.2));
  return (b - a).normalized();
}

double AngleDeg(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

class PegPerception : public ::testing::TestWithParam<double> {};

TEST_P(PegPerception, RimTangentPointsMatchTheProjectedRim) {
  const Views v = RenderHome(GetParam());
  const Eigen::Vector3d centre = v.world->SitePose(v.world->SiteId("hole_circle")).translation();
  // the 24-gon's inscribed radius is 17 mm; its corners reach 17.1
  const std::vector<Eigen::Vector3d> rim = Circle(centre, 0.01705);
  int index[2];
  for (int c = 0; c < 2; ++c) {
    const BoardView board = FindBoard(v.bgr[c]);
    ASSERT_TRUE(board.found) << board.detail;
    ASSERT_EQ(board.holes.size(), 4u);
    // the board's bottom boundary has the direction of the projected front edge
    const Eigen::Vector2d d_true = TrueBottomDirection(v.camera[c]);
    EXPECT_LT(AngleDeg(board.bottom_direction, d_true), 0.5) << "camera " << c;
    const Eigen::Vector2d n = DownwardNormal(board.bottom_direction);
    cv::Mat gray;
    cv::cvtColor(v.bgr[c], gray, cv::COLOR_BGR2GRAY);
    const LowerHalfEllipse m = MeasureLowerHalfEllipse(HoleMask(board, 0), gray, n);
    ASSERT_TRUE(m.found) << m.detail;
    index[c] = TangentIndex(rim, v.camera[c], n);
    const Eigen::Vector2d truth = v.camera[c].ProjectWorld(rim[index[c]]);
    std::printf("zoom %.1f camera %d: rim tangent point off by %.2f px (ellipse a %.1f b %.1f px)\n",
                GetParam(), c, (m.tangent - truth).norm(), m.ellipse.a, m.ellipse.b);
    EXPECT_LT((m.tangent - truth).norm(), 0.6) << "camera " << c;
    // the whole outline's ellipse is centred on the rim's projected centre; the half
    // ellipse alone leaves its centre free by pixels
    std::vector<Eigen::Vector2d> outline;
    for (const cv::Point& p : board.holes[0].contour) outline.emplace_back(p.x, p.y);
    const HalfEllipseFit full = FitHalfEllipse(outline);
    ASSERT_TRUE(full.found) << full.detail;
    EXPECT_LT((full.ellipse.centre - v.camera[c].ProjectWorld(centre)).norm(), 0.5);
  }
  // the paper's premise: both tangent points are images of (nearly) one rim point
  EXPECT_LT(1e3 * (rim[index[0]] - rim[index[1]]).norm(), 1.0);
}

TEST_P(PegPerception, CylinderBottomTangentPointMatchesTheProjectedEdge) {
  const Views v = RenderHome(GetParam());
  const Eigen::Vector3d body = v.world->BodyPose(v.world->BodyId("peg_cylinder")).translation();
  const std::vector<Eigen::Vector3d> bottom = Circle(body - Eigen::Vector3d(0, 0, 0.03), 0.015);
  for (int c = 0; c < 2; ++c) {
    const BoardView board = FindBoard(v.bgr[c]);
    ASSERT_TRUE(board.found) << board.detail;
    const Eigen::Vector2d n = DownwardNormal(board.bottom_direction);
    const cv::Mat paint = SegmentColor(v.bgr[c], ColorThresholds{55, 78, 100, 255, 40, 255});

    const cv::Mat sat = Saturation(v.bgr[c]);
    const LowerHalfEllipse m = MeasureLowerHalfEllipse(paint, sat, n);
    ASSERT_TRUE(m.found) << m.detail;
    const Eigen::Vector2d truth = v.camera[c].ProjectWorld(bottom[TangentIndex(bottom, v.camera[c], n)]);
    std::printf("zoom %.1f camera %d: peg tangent point off by %.2f px\n", GetParam(), c,
                (m.tangent - truth).norm());
    EXPECT_LT((m.tangent - truth).norm(), 0.6) << "camera " << c;
  }
}

TEST_P(PegPerception, RectangleHoleCornersMatchTheProjectedRim) {
  const Views v = RenderHome(GetParam());
  const Eigen::Vector3d centre = v.world->SitePose(v.world->SiteId("hole_rectangle")).translation();
  // near (+x, towards the head) left and right as the head sees them, then far
  const Eigen::Vector3d corners[4] = {centre + Eigen::Vector3d(0.012, -0.017, 0),
                                      centre + Eigen::Vector3d(0.012, 0.017, 0),
                                      centre + Eigen::Vector3d(-0.012, -0.017, 0),
                                      centre + Eigen::Vector3d(-0.012, 0.017, 0)};
  for (int c = 0; c < 2; ++c) {
    const BoardView board = FindBoard(v.bgr[c]);
    ASSERT_TRUE(board.found) << board.detail;
    cv::Mat gray;
    cv::cvtColor(v.bgr[c], gray, cv::COLOR_BGR2GRAY);
    const Quadrilateral q = FindMaskQuadrilateral(HoleMask(board, 2), gray);
    ASSERT_TRUE(q.found) << q.detail;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int i = 0; i < 4; ++i) mean += q.corners[i] / 4;
    // the corners' mean is the projected centre (to first order: the rectangle is small)
    EXPECT_LT((mean - v.camera[c].ProjectWorld(centre)).norm(), 0.5) << "camera " << c;
    for (int i = 0; i < 4; ++i) {
      const double error = (q.corners[i] - v.camera[c].ProjectWorld(corners[i])).norm();
      const Eigen::Vector2d dv = q.corners[i] - v.camera[c].ProjectWorld(corners[i]);
      std::printf("zoom %.1f camera %d corner %d off by %.2f px (%.2f, %.2f)\n", GetParam(), c, i, error, dv.x(), dv.y());
      EXPECT_LT(error, 1.0) << "camera " << c << " corner " << i;
    }
  }
}

TEST_P(PegPerception, CuboidBottomEdgeMatchesTheProjectedEdge) {
  const Views v = RenderHome(GetParam());
  const Eigen::Vector3d body = v.world->BodyPose(v.world->BodyId("peg_cuboid")).translation();
  const Eigen::Vector3d left = body + Eigen::Vector3d(0.01, -0.015, -0.03);
  const Eigen::Vector3d right = body + Eigen::Vector3d(0.01, 0.015, -0.03);
  for (int c = 0; c < 2; ++c) {
    const cv::Mat paint = SegmentColor(v.bgr[c], ColorThresholds{18, 34, 100, 255, 40, 255});

    cv::Mat gray;
    cv::cvtColor(v.bgr[c], gray, cv::COLOR_BGR2GRAY);
    const BottomEdge e = FindMaskBottomEdge(paint, gray);
    ASSERT_TRUE(e.found) << e.detail;
    const Eigen::Vector2d l = v.camera[c].ProjectWorld(left), r = v.camera[c].ProjectWorld(right);
    const Eigen::Vector2d d = r - l;
    const double angle = std::atan2(d.y(), d.x()) * 180 / M_PI;
    std::printf("zoom %.1f camera %d: cuboid edge midpoint off by %.2f px, angle by %.2f deg\n",
                GetParam(), c, (e.midpoint - 0.5 * (l + r)).norm(), e.angle_deg - angle);
    EXPECT_LT((e.midpoint - 0.5 * (l + r)).norm(), 0.8);
    EXPECT_LT(std::abs(e.angle_deg - angle), 1.5);
  }
}

INSTANTIATE_TEST_SUITE_P(Zoom, PegPerception, ::testing::Values(1.0, 1.5));

}  // namespace
}  // namespace servobench
