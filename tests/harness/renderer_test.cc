// The renderer: image size and orientation, metric depth, and what it records.

#include <mujoco/mujoco.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "config/json_archive.h"
#include "harness/camera.h"
#include "harness/errors.h"
#include "harness/renderer.h"
#include "harness/world.h"
#include "tests/harness/shared_renderer.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

RenderOptions Options(int w, int h) {
  RenderOptions o;
  o.width = w;
  o.height = h;
  return o;
}

TEST(RendererTest, ImagesHaveTheRequestedSizeAndRecordTheGlRenderer) {
  Renderer& renderer = testing::SharedRenderer(Options(200, 150));
  std::unique_ptr<World> world = World::Load(testing::ModelsDir() + "/scenes/pliers/scene.xml");
  world->ResetToKeyframe("home");
  const RenderedView view = renderer.Render(*world, world->CameraId("eye_in_hand_left"), true);
  EXPECT_EQ(view.bgr.cols, 200);
  EXPECT_EQ(view.bgr.rows, 150);
  EXPECT_EQ(view.bgr.type(), CV_8UC3);
  EXPECT_EQ(view.depth_m.type(), CV_32F);
  EXPECT_FALSE(renderer.gl_renderer().empty());
  EXPECT_NE(renderer.gl_renderer(), "unknown");
  EXPECT_TRUE(renderer.egl_platform() == "device" || renderer.egl_platform() == "surfaceless");
}

TEST(RendererTest, OnlyOneRendererPerProcess) {
  testing::SharedRenderer();
  EXPECT_THROW(Renderer second, std::logic_error);
}

TEST(RendererTest, RejectsOutOfRangeOptions) {
  EXPECT_THROW(ValidateConfig(Options(0, 10)), UsageError);
  RenderOptions o;
  o.multisamples = -1;
  EXPECT_THROW(ValidateConfig(o), UsageError);
}

// a window rendered through its own off-axis frustum is the crop of the full image, with
// the head's 4x MSAA too: windows inside, at the edges, of odd sizes. Not always bit for
// bit: the frustum is single precision in mjvGLCamera, so a few edge pixels whose
// coverage is a rounding away from a sample can differ (measured: at most 28 channel
// values of a 640x960 window, 1 in 65000)
TEST(RendererTest, AWindowIsTheCropOfTheFullImage) {
  RenderOptions o = Options(1280, 960);
  o.multisamples = 4;
  Renderer& renderer = testing::SharedRenderer(o);
  std::unique_ptr<World> world = World::Load(testing::ModelsDir() + "/scenes/peg_in_hole/scene.xml");
  world->ResetToKeyframe("home");
  for (const char* name : {"head_left", "head_right"}) {
    const int camera = world->CameraId(name);
    const cv::Mat full = renderer.Render(*world, camera).bgr.clone();
    ASSERT_GT(cv::norm(full, cv::NORM_L1), 0);
    for (const cv::Rect& window : {cv::Rect(480, 360, 320, 240), cv::Rect(7, 901, 123, 59),
                                   cv::Rect(0, 0, 64, 48), cv::Rect(1279, 0, 1, 960),
                                   cv::Rect(640, 0, 640, 960)}) {
      const cv::Mat part = renderer.RenderWindow(*world, camera, window).bgr;
      ASSERT_EQ(part.size(), window.size());
      cv::Mat differ;
      cv::compare(part, full(window), differ, cv::CMP_NE);
      const int values = window.area() * 3;
      EXPECT_LE(cv::countNonZero(differ.reshape(1)), values / 5000 + 1)
          << name << " window " << window.width << "x" << window.height << " at " << window.x << ", " << window.y;
    }
    // a window leaves nothing behind: the whole view renders as before
    EXPECT_EQ(cv::norm(renderer.Render(*world, camera).bgr, full, cv::NORM_INF), 0);
    // and a window is not any crop: one shifted by a pixel differs everywhere there are edges
    const cv::Rect window(480, 360, 320, 240);
    cv::Mat differ;
    cv::compare(renderer.RenderWindow(*world, camera, window + cv::Point(1, 0)).bgr, full(window), differ, cv::CMP_NE);
    EXPECT_GT(cv::countNonZero(differ.reshape(1)), window.area() * 3 / 100);
  }
  EXPECT_THROW(renderer.RenderWindow(*world, 0, cv::Rect(1200, 0, 100, 10)), std::out_of_range);
  EXPECT_THROW(renderer.RenderWindow(*world, 0, cv::Rect(0, 0, 0, 10)), std::out_of_range);
}

// depth along the optical axis at each marker's centre equals the distance to the sphere's
// near surface, from the true camera pose: checks the depth linearisation and the flip
TEST(RendererTest, DepthIsMetricAlongTheOpticalAxis) {
  Renderer& renderer = testing::SharedRenderer(Options(320, 240));
  std::unique_ptr<World> world =
      World::Load(testing::TestModelsDir() + "/markers_eye_in_hand/scene.xml");
  world->ResetToKeyframe("home");
  const CameraModel c = ReadCamera(*world, "eye_in_hand_left", 320, 240);
  const RenderedView view = renderer.Render(*world, world->CameraId("eye_in_hand_left"), true);
  const mjModel* m = world->model();
  int checked = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (!name || std::string(name).rfind("marker_", 0) != 0) continue;
    const Eigen::Vector3d p_C =
        c.ToCamera(Eigen::Map<const Eigen::Vector3d>(world->data()->geom_xpos + 3 * g));
    const Eigen::Vector2d uv = c.intrinsics.Project(p_C);
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u < 2 || v < 2 || u > 317 || v > 237) continue;
    // the ray through the pixel centre meets the sphere's near side
    const Eigen::Vector3d ray = c.intrinsics.Backproject(Eigen::Vector2d(u, v), 1.0);
    const Eigen::Vector3d dir = ray.normalized();
    const double b = dir.dot(p_C), radius = m->geom_size[3 * g];
    const double disc = b * b - (p_C.squaredNorm() - radius * radius);
    ASSERT_GT(disc, 0) << name;
    const double z_expected = (b - std::sqrt(disc)) * dir.z();
    EXPECT_NEAR(view.depth_m.at<float>(v, u), z_expected, 1e-3) << name;
    ++checked;
  }
  EXPECT_GE(checked, 5);
  // the floor plane z_W = 0 seen through pixel (8, 8): intersect its ray with the plane
  const Eigen::Vector3d ray_W = c.X_WC.linear() * c.intrinsics.Backproject({8, 8}, 1.0);
  const double z_floor = -c.X_WC.translation().z() / ray_W.z();  // ray's z_C is 1 per unit
  EXPECT_NEAR(view.depth_m.at<float>(8, 8), z_floor, 2e-3);
}

}  // namespace
}  // namespace servobench
