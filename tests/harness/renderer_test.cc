// The renderer: image size and orientation, metric depth, and what it records.

#include <mujoco/mujoco.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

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
  EXPECT_THROW(Options(0, 10).Validate(), UsageError);
  RenderOptions o;
  o.multisamples = -1;
  EXPECT_THROW(o.Validate(), UsageError);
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
