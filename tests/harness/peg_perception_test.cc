// Half ellipses and tangent points on rendered head images (Pauli et al., §6), judged
// against the projection of the true 3D circles: the round hole's rim and the standing
// cylinder's bottom edge in the home keyframe.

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
  Renderer& renderer = testing::SharedRenderer({kWidth, kHeight});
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
    const LowerHalfEllipse m = MeasureLowerHalfEllipse(HoleMask(board.holes[0], gray.size()), gray, n);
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
    cv::Mat gray;
    cv::cvtColor(v.bgr[c], gray, cv::COLOR_BGR2GRAY);
    const LowerHalfEllipse m = MeasureLowerHalfEllipse(paint, gray, n);
    ASSERT_TRUE(m.found) << m.detail;
    const Eigen::Vector2d truth = v.camera[c].ProjectWorld(bottom[TangentIndex(bottom, v.camera[c], n)]);
    std::printf("zoom %.1f camera %d: peg tangent point off by %.2f px\n", GetParam(), c,
                (m.tangent - truth).norm());
    EXPECT_LT((m.tangent - truth).norm(), 0.6) << "camera " << c;
  }
}

INSTANTIATE_TEST_SUITE_P(Zoom, PegPerception, ::testing::Values(1.0, 1.5));

}  // namespace
}  // namespace servobench
