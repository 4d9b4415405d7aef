#pragma once
// The pinhole camera model in the OpenCV convention (x right, y down, z along the
// optical axis; pixel (0, 0) is the centre of the top-left pixel). No distortion:
// MuJoCo renders an ideal pinhole.

#include <Eigen/Core>

namespace servobench {

struct PinholeIntrinsics {
  int width = 0;    // image width in pixels
  int height = 0;   // image height in pixels
  double fu = 0;    // focal length in pixels along u (columns)
  double fv = 0;    // focal length in pixels along v (rows)
  double u0 = 0;    // principal point, column
  double v0 = 0;    // principal point, row

  /// Intrinsics of MuJoCo 2.2.2's renderer: square pixels, vertical field of view
  /// fovy_deg, principal point at the image centre ((W − 1)/2, (H − 1)/2).
  static PinholeIntrinsics FromFovy(double fovy_deg, int width, int height);

  /// The field of view (degrees) that gives focal length fv at this height.
  double FovyDeg() const;

  /// Pixel coordinates of a point p_CP in the camera frame (requires z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& p_CP) const;

  /// Normalised image coordinates (x, y) = ((u − u0)/fu, (v − v0)/fv).
  Eigen::Vector2d Normalize(const Eigen::Vector2d& uv) const;

  /// The point at depth z along the ray through pixel uv, in the camera frame.
  Eigen::Vector3d Backproject(const Eigen::Vector2d& uv, double z) const;

  /// The unit normal, in the camera frame, of the interpretation plane of an image line:
  /// the plane through the optical centre and the line through pixel uv with line angle
  /// θ (direction (−sin θ, cos θ) in pixels). Cervera et al.'s eq. 6, Fu ≠ Fv allowed.
  Eigen::Vector3d InterpretationPlaneNormal(const Eigen::Vector2d& uv, double theta) const;

  /// The 3×3 camera matrix K.
  Eigen::Matrix3d K() const;
};

}  // namespace servobench
