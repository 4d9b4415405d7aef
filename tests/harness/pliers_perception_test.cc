// Perception on rendered images of the pliers: blob centroids and axes against the
// projected geometry of the handles, labels consistent between the cameras, and the stereo
// estimates against the true 3D handles.

#include <mujoco/mujoco.h>

#include <cmath>

#include <gtest/gtest.h>

#include "controllers/blob2d.h"
#include "harness/blob_observation.h"
#include "harness/calibration.h"
#include "harness/camera.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blob_tracker.h"
#include "tests/harness/shared_renderer.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

struct Handle {
  Eigen::Vector3d top_W;    // centre of the top face
  Eigen::Vector3d axis_W;   // long axis
};

Handle ReadHandle(const World& world, const char* name) {
  const mjModel* m = world.model();
  const int g = mj_name2id(m, mjOBJ_GEOM, name);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(world.data()->geom_xmat + 9 * g);
  const Eigen::Map<const Eigen::Vector3d> p(world.data()->geom_xpos + 3 * g);
  return {p + R.col(2) * m->geom_size[3 * g + 2], R.col(0)};
}

class PliersPerceptionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = World::Load(ModelPath(FindScene("pliers")));
    world_->ResetToKeyframe("home");
    handles_[0] = ReadHandle(*world_, "pliers_handle_a");
    handles_[1] = ReadHandle(*world_, "pliers_handle_b");
  }
  std::unique_ptr<World> world_;
  Handle handles_[2];
};

TEST_F(PliersPerceptionTest, BlobsMatchTheProjectedHandlesAndAreLabelledAlikeInBothCameras) {
  Renderer& renderer = testing::SharedRenderer();
  const RigInfo& rig = FindRig(FindScene("pliers"), "eye_in_hand");
  int label_of_a[2];
  for (int c = 0; c < 2; ++c) {
    const std::string name = c == 0 ? rig.left_camera : rig.right_camera;
    const CameraModel camera = ReadCamera(*world_, name, 320, 240);
    const std::vector<Blob> blobs =
        CanonicalOrder(DetectBlobs(renderer.Render(*world_, world_->CameraId(name)).bgr, BlobOptions()));
    ASSERT_EQ(blobs.size(), 2u) << name;
    for (int h = 0; h < 2; ++h) {
      const Eigen::Vector2d uv = camera.ProjectWorld(handles_[h].top_W);
      const Eigen::Vector2d tip = camera.ProjectWorld(handles_[h].top_W + 0.01 * handles_[h].axis_W);
      const Eigen::Vector2d dir = tip - uv;
      const double theta = WrapLineAngle(std::atan2(-dir.x(), dir.y()));
      const int i = (blobs[0].centroid - uv).norm() < (blobs[1].centroid - uv).norm() ? 0 : 1;
      if (h == 0) label_of_a[c] = i;
      EXPECT_LT((blobs[i].centroid - uv).norm(), 1.0) << name << " handle " << h;
      EXPECT_LT(std::abs(WrapLineAngle(blobs[i].theta - theta)) * 180 / M_PI, 1.0) << name << " handle " << h;
      EXPECT_TRUE(blobs[i].axis_reliable);
    }
  }
  EXPECT_EQ(label_of_a[0], label_of_a[1]) << "the cameras label the handles differently";
}

TEST_F(PliersPerceptionTest, StereoRecoversTheHandlesIn3D) {
  Renderer& renderer = testing::SharedRenderer();
  const RigInfo& rig = FindRig(FindScene("pliers"), "eye_in_hand");
  std::vector<Blob> blobs[2];
  blobs[0] = CanonicalOrder(DetectBlobs(renderer.Render(*world_, world_->CameraId(rig.left_camera)).bgr, BlobOptions()));
  blobs[1] = CanonicalOrder(DetectBlobs(renderer.Render(*world_, world_->CameraId(rig.right_camera)).bgr, BlobOptions()));
  ASSERT_EQ(blobs[0].size(), 2u);
  ASSERT_EQ(blobs[1].size(), 2u);
  const StereoCalibration truth = TrueCalibration(*world_, rig, "eye_in_hand_E", 320, 240);
  const StereoBlobObservation o = MakeStereoBlobObservation(blobs[0], blobs[1], truth);
  const Eigen::Isometry3d X_EW = world_->SitePose(world_->SiteId("eye_in_hand_E")).inverse();
  for (const StereoBlob& blob : o.blobs) {
    double best = INFINITY;
    const Handle* match = nullptr;
    for (const Handle& h : handles_) {
      const double d = (X_EW * h.top_W - blob.p_E).norm();
      if (d < best) best = d, match = &h;
    }
    EXPECT_LT(best, 0.005) << "triangulated point " << blob.p_E.transpose();
    const double angle = std::acos(std::min(1.0, std::abs(blob.d_E.dot(X_EW.linear() * match->axis_W))));
    EXPECT_LT(angle * 180 / M_PI, 5.0);
  }
}

}  // namespace
}  // namespace servobench
