#pragma once
// Calibration of the external head against the arm (Pauli et al., §3): the arm carries
// its hand tip through a grid of positions in the manipulator frame, the head's cameras
// detect the tip in their images, and each camera's 3×4 projection matrix comes from the
// pairs by the normalised DLT. The manipulator frame is the world frame (the arm's base
// stands at the world origin).

#include <array>
#include <functional>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "geometry/projection.h"
#include "perception/hand_tip.h"

namespace servobench {

class Arm;
class Renderer;
class World;
struct CameraModel;

struct HeadCalibrationConfig {
  // the grid of TCP positions: centre ± half extent. Not given (NaN): the task's working
  // volume (in front of the head for the optical axis, above the board for insertion)
  Eigen::Vector3d centre_W = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d half_extent_m = Eigen::Vector3d::Constant(NAN);
  int points_per_axis = 3;                          // 3 → 27 positions
  HandTipOptions hand_tip;

  template <typename V>
  void Describe(V& v) {
    v("centre_W", centre_W, "centre of the grid of TCP positions, world (arm base) frame, m, null: the task's "
                            "working volume; null or (-3, 3), norm below 3");
    v("half_extent_m", half_extent_m, "half the grid's extent per axis, m, null: the task's working volume; null or (0.01, 0.5]");
    v("points_per_axis", points_per_axis, "grid positions per axis (3: 27 positions); [2, 8]");
    v("hand_tip", hand_tip);   // the markers every head servo and the calibration look for
  }
  void Validate() const;   // throws ConfigError naming the field
};

struct CameraProjection {
  Matrix34d M = Matrix34d::Zero();
  int pairs = 0;                      // sightings used
  double rms_reprojection_px = 0;     // of the training pairs through M
  double max_reprojection_px = 0;
};

struct HeadCalibration {
  CameraProjection cameras[2];        // left, right
  int positions = 0;                  // visited
};

/// The hand-tip point: midway between the centres of the two finger-tip markers (what
/// DetectHandTip reports), in the world frame, from the arm's kinematics.
Eigen::Vector3d HandTipPoint(const World& world);
/// The centres of the two finger-tip markers (world frame), left finger first.
std::array<Eigen::Vector3d, 2> HandTipMarkerPoints(const World& world);

/// The projection matrix (world → pixels) of a true camera model: K [R | t].
Matrix34d TrueProjectionMatrix(const CameraModel& camera);

/// Renders head camera c (0 left, 1 right) in the world's current state: the window of
/// its image given (the whole image, or part of it at full resolution).
using HeadRender = std::function<cv::Mat(int c, const cv::Rect& window)>;

/// The window of an image of `image` size around where M projects the points, grown by
/// margin_px and clipped to the image; empty where M is not known (zero), a point lies
/// behind the camera, or the window would cover half the image or more (then the whole
/// image is as cheap).
cv::Rect WindowAround(const Matrix34d& M, const std::vector<Eigen::Vector3d>& points_W, double margin_px,
                      const cv::Size& image);

/// How a measurement's views were rendered.
struct ViewCounts {
  int whole = 0, windows = 0;
  int fallbacks = 0;   // windows whose result was measured again on the whole image
};

// A head camera's image, or the window of it a measurement needs, rendered at full
// resolution (Renderer::RenderWindow): perception runs on bgr in window pixels and
// translates its results by origin() into the full image.
struct HeadView {
  cv::Mat bgr;
  cv::Rect window;       // where bgr lies in the full image
  bool whole = true;     // the full image
  Eigen::Vector2d origin() const { return Eigen::Vector2d(window.x, window.y); }
  // whether a region with bounding box `box` (window pixels), grown by guard_px, reaches
  // an edge of the window that is not an edge of the image: the window may cut it there
  bool MayCut(const cv::Rect& box, int guard_px, const cv::Size& image) const;
};

/// measure(view, &trusted) on `window` of camera c's image, and again on the whole image
/// when the window's result cannot be trusted (nothing found, a region the window may
/// cut) or there is no window (empty); counts the views. Where the window holds what is
/// measured whole, the whole image's result within the window's antialiasing.
template <typename Measure>
auto MeasureInWindow(const HeadRender& render, int c, const cv::Rect& window, const cv::Size& image,
                     ViewCounts& counts, Measure measure) {
  bool trusted = false;
  if (!window.empty()) {
    ++counts.windows;
    auto result = measure(HeadView{render(c, window), window, false}, &trusted);
    if (trusted) return result;
    ++counts.fallbacks;
  }
  ++counts.whole;
  const cv::Rect all(cv::Point(0, 0), image);
  return measure(HeadView{render(c, all), all, true}, &trusted);
}

/// The hand tip in camera c: in the window around where M says the two finger-tip
/// markers are, and again in the whole image unless the window holds both markers whole
/// (found, not touching its edge). Where it does, the whole image's result within the
/// window's antialiasing (RendererTest: a few edge pixels), unless a larger red region
/// lay outside the window (the whole image would have taken it). Without M (zero) the
/// whole image.
HandTip MeasureHandTip(const HeadRender& render, int c, const World& world, const Matrix34d& M,
                       const cv::Size& image, const HandTipOptions& options, ViewCounts& counts);

/// Visits the grid (centre and half extent must be given) with the hand at orientation R_WE (kinematically: the arm is placed by
/// inverse kinematics, the scene rendered at rest), detects the tip in both head
/// cameras' images and estimates both M. Leaves the arm at the last grid position.
/// The tip is looked for where `prior` (an earlier calibration of the same head, or
/// none) says it is, or once a camera has 12 sightings where they say it is; whole images
/// before that. Throws std::runtime_error naming the camera when fewer than 8 sightings
/// remain.
HeadCalibration CalibrateHead(World& world, Arm& arm, const HeadRender& render, const cv::Size& image,
                              const Eigen::Matrix3d& R_WE, const HeadCalibrationConfig& config,
                              const HeadCalibration* prior, ViewCounts& counts);

}  // namespace servobench
