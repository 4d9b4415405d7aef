// Perception on rendered images of the pliers: blob centroids and axes against the
// projected geometry of the handles, labels consistent between the cameras, the stereo
// estimates against the true 3D handles, and the windowed detector against the whole image
// along a moving arm's views.

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "controllers/blob2d.h"
#include "harness/blob_observation.h"
#include "harness/calibration.h"
#include "harness/camera.h"
#include "harness/scenes.h"
#include "harness/arm.h"
#include "harness/world.h"
#include "perception/blob_tracker.h"
#include "perception/windowed_blobs.h"
#include "tests/harness/shared_renderer.h"
#include "tests/perception/same_blobs.h"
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

// windows around the handles and anywhere: what lies wholly inside comes out bit for bit
TEST_F(PliersPerceptionTest, AWindowOfARenderedViewReportsItsHandlesBitForBit) {
  Renderer& renderer = testing::SharedRenderer();
  const RigInfo& rig = FindRig(FindScene("pliers"), "eye_in_hand");
  const BlobOptions options;
  std::mt19937 rng(5);
  int clean = 0;
  for (const std::string& name : {rig.left_camera, rig.right_camera}) {
    const cv::Mat image = renderer.Render(*world_, world_->CameraId(name)).bgr;
    const std::vector<Blob> whole = DetectBlobs(image, options);
    ASSERT_EQ(whole.size(), 2u) << name;
    const cv::Rect around = whole[0].bounding_box | whole[1].bounding_box;
    std::uniform_int_distribution<int> grow(1, 40);
    for (int trial = 0; trial < 50; ++trial) {
      const int left = grow(rng), top = grow(rng), right = grow(rng), bottom = grow(rng);
      const cv::Rect w(around.x - left, around.y - top, around.width + left + right, around.height + top + bottom);
      const WindowBlobs found = DetectBlobsInWindow(image, w, options);
      if (found.cut_by_window) continue;   // a stray pixel of the floor's colour on its edge
      ++clean;
      testing::ExpectSameBlobs(found.blobs, whole, name + " window " + std::to_string(trial));
    }
    // the window cutting one handle in two: flagged
    const cv::Rect half = whole[0].bounding_box;
    EXPECT_TRUE(DetectBlobsInWindow(image, cv::Rect(half.x + half.width / 2, 0, 320, 240), options).cut_by_window)
        << name;
  }
  EXPECT_GT(clean, 80);
}

// the arm moves along a smooth joint path (with one jump of the camera on the way), and
// each frame's windowed blobs are those of the whole image, within the features'
// tolerance (0.05 px, 0.05 degrees); most frames were searched in a window only
TEST_F(PliersPerceptionTest, TheWindowedDetectorAgreesWithTheWholeImageAlongAMovingArmsViews) {
  Renderer& renderer = testing::SharedRenderer();
  const RigInfo& rig = FindRig(FindScene("pliers"), "eye_in_hand");
  const BlobOptions options;
  const std::vector<std::string> joints = ArmConfig().joints;
  Eigen::VectorXd q_home(7), dq(7), jump(7);
  for (int j = 0; j < 7; ++j) q_home[j] = world_->JointPosition(world_->JointId(joints[j]));
  dq << 0.25, 0.12, -0.1, 0.05, 0.1, -0.15, 1.0;   // across the image, nearer, and turning
  jump << 0.06, 0, 0, 0, 0, 0, 0;                     // the camera swings aside for one frame
  const int frames = 60, jump_frame = 35;
  const std::string names[2] = {rig.left_camera, rig.right_camera};
  WindowedBlobDetector detectors[2] = {WindowedBlobDetector(options), WindowedBlobDetector(options)};
  int windowed = 0, after_jump_windowed = 0;
  double largest_motion_px = 0;
  std::vector<Blob> before[2];
  for (int k = 0; k < frames; ++k) {
    const double s = 0.5 * (1 - std::cos(M_PI * k / (frames - 1)));
    world_->SetJointPositions(joints, q_home + s * dq + (k == jump_frame ? jump : Eigen::VectorXd::Zero(7)));
    for (int c = 0; c < 2; ++c) {
      const cv::Mat image = renderer.Render(*world_, world_->CameraId(names[c])).bgr;
      const std::vector<Blob> whole = DetectBlobs(image, options);
      const std::vector<Blob> tracked = detectors[c].Detect(image);
      const std::string where = names[c] + " frame " + std::to_string(k);
      ASSERT_EQ(whole.size(), 2u) << where;
      ASSERT_EQ(tracked.size(), 2u) << where;
      for (int i = 0; i < 2; ++i) {
        EXPECT_LT((tracked[i].centroid - whole[i].centroid).norm(), 0.05) << where;
        EXPECT_LT(std::abs(WrapLineAngle(tracked[i].theta - whole[i].theta)) * 180 / M_PI, 0.05) << where;
        EXPECT_EQ(tracked[i].touches_border, whole[i].touches_border) << where;
        EXPECT_FALSE(whole[i].touches_border) << where << ": the path leaves the image";
      }
      if (!before[c].empty() && k != jump_frame && k != jump_frame + 1) {
        for (int i = 0; i < 2; ++i) {
          double nearest = INFINITY;
          for (const Blob& b : before[c]) nearest = std::min(nearest, (whole[i].centroid - b.centroid).norm());
          largest_motion_px = std::max(largest_motion_px, nearest);
        }
      }
      before[c] = whole;
      if (k == jump_frame) {
        EXPECT_FALSE(detectors[c].windowed()) << where << ": the jump leaves the window";
      }
      if (detectors[c].windowed()) ++windowed;
      if (k == jump_frame + 2 && detectors[c].windowed()) ++after_jump_windowed;
    }
  }
  EXPECT_GT(largest_motion_px, 2.0) << "the handles hardly move along the path";
  EXPECT_GE(windowed, 2 * (frames - 4) * 9 / 10) << "the window is hardly ever trusted";
  EXPECT_EQ(after_jump_windowed, 2) << "two frames after the jump, the window is back";
}

}  // namespace
}  // namespace servobench
