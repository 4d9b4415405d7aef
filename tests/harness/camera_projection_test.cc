// The camera model agrees with the rendered images: the projected centre of every small
// sphere lands within 0.5 px of the centroid of its blob in the image, for both rigs, at
// several zoom settings, with the head panned, tilted and verged. Independent truth: the
// renderer knows nothing of our intrinsics or frame conventions.

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "harness/camera.h"
#include "harness/head.h"
#include "harness/renderer.h"
#include "harness/world.h"
#include "tests/harness/shared_renderer.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

struct Marker {
  Eigen::Vector3d p_W;
  double radius;
};

std::vector<Marker> Markers(const World& world) {
  std::vector<Marker> out;
  const mjModel* m = world.model();
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (name && std::string(name).rfind("marker_", 0) == 0) {
      out.push_back({Eigen::Map<const Eigen::Vector3d>(world.data()->geom_xpos + 3 * g),
                     m->geom_size[3 * g]});
    }
  }
  return out;
}

// the centroids of the bright blobs in a rendered image
std::vector<Eigen::Vector2d> BlobCentroids(const cv::Mat& bgr) {
  cv::Mat gray, mask, labels, stats, centroids;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::threshold(gray, mask, 128, 255, cv::THRESH_BINARY);
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Eigen::Vector2d> out;
  for (int i = 1; i < n; ++i) {
    out.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
  }
  return out;
}

// checks every well-separated, fully visible marker; returns how many were checked
int CheckProjection(World& world, const std::string& camera, const RenderOptions& options) {
  Renderer& renderer = testing::SharedRenderer(options);
  const CameraModel c = ReadCamera(world, camera, options.width, options.height);
  const std::vector<Eigen::Vector2d> blobs =
      BlobCentroids(renderer.Render(world, world.CameraId(camera)).bgr);
  const std::vector<Marker> markers = Markers(world);

  struct Seen { Eigen::Vector2d uv; double radius_px; };
  std::vector<Seen> seen;
  for (const Marker& marker : markers) {
    const Eigen::Vector3d p_C = c.ToCamera(marker.p_W);
    seen.push_back({c.intrinsics.Project(p_C), c.intrinsics.fv * marker.radius / p_C.z()});
  }
  int checked = 0;
  double worst = 0;
  for (size_t i = 0; i < seen.size(); ++i) {
    const double margin = seen[i].radius_px + 2;
    const Eigen::Vector2d& uv = seen[i].uv;
    if (uv.x() < margin || uv.y() < margin || uv.x() > options.width - 1 - margin ||
        uv.y() > options.height - 1 - margin) {
      continue;  // partly outside the image: its blob's centroid is cut
    }
    bool crowded = false;
    for (size_t j = 0; j < seen.size(); ++j) {
      if (j != i && (seen[j].uv - uv).norm() < seen[i].radius_px + seen[j].radius_px + 3) {
        crowded = true;
      }
    }
    if (crowded) continue;
    double best = INFINITY;
    for (const Eigen::Vector2d& b : blobs) best = std::min(best, (b - uv).norm());
    EXPECT_LT(best, 0.5) << camera << " marker " << i << " projected at (" << uv.transpose()
                         << "), fovy " << c.intrinsics.FovyDeg() << " deg";
    worst = std::max(worst, best);
    ++checked;
  }
  std::printf("%s fovy %.1f deg: %d markers, worst %.3f px\n", camera.c_str(),
              c.intrinsics.FovyDeg(), checked, worst);
  return checked;
}

RenderOptions Options() {
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  return options;
}

TEST(CameraProjectionTest, EyeInHandRigAtTwoZoomSettings) {
  std::unique_ptr<World> world =
      World::Load(testing::TestModelsDir() + "/markers_eye_in_hand/scene.xml");
  world->ResetToKeyframe("home");
  for (const char* camera : {"eye_in_hand_left", "eye_in_hand_right"}) {
    for (double fovy : {45.0, 30.0}) {
      SetCameraFovyDeg(*world, world->CameraId(camera), fovy);
      EXPECT_GE(CheckProjection(*world, camera, Options()), 5) << camera << " fovy " << fovy;
    }
  }
}

TEST(CameraProjectionTest, EyeInHandRigAfterArmMotion) {
  std::unique_ptr<World> world =
      World::Load(testing::TestModelsDir() + "/markers_eye_in_hand/scene.xml");
  world->SetJointPositions({"S1", "S2", "S3", "E1", "E2", "W1", "W2"},
                           (Eigen::VectorXd(7) << 0.05, 0.35, -0.1, 1.5, 0.1, 1.2, 0.4).finished());
  for (const char* camera : {"eye_in_hand_left", "eye_in_hand_right"}) {
    EXPECT_GE(CheckProjection(*world, camera, Options()), 5) << camera;
  }
}

TEST(CameraProjectionTest, VergedStereoHeadAtThreeZoomSettings) {
  std::unique_ptr<World> world = World::Load(testing::TestModelsDir() + "/markers_head/scene.xml");
  world->ResetToKeyframe("home");
  StereoHead head(*world);
  for (double zoom : {1.0, 1.5, 2.0}) {
    HeadState state;
    state.pan_rad = 0.04;
    state.tilt_rad = 0.57;
    state.verge_left_rad = 0.10;
    state.verge_right_rad = 0.07;
    state.zoom = zoom;
    head.Set(state);
    EXPECT_GE(CheckProjection(*world, "head_left", Options()), 3) << "zoom " << zoom;
    EXPECT_GE(CheckProjection(*world, "head_right", Options()), 3) << "zoom " << zoom;
  }
}

}  // namespace
}  // namespace servobench
