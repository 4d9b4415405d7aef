#pragma once
// Stereo geometry of points and lines (Cervera et al., eqs. 5–10, 15–17), for a parallel
// rig and for any relative pose of the two cameras (the head's verged cameras).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/pinhole.h"

namespace servobench {

/// Depth of a point seen by a parallel rig (eq. 5): Z = b Fu / (uL − uR).
double DepthFromDisparity(double baseline_m, double fu, double u_left, double u_right);

// Interpretation planes of image lines (eq. 6): PinholeIntrinsics::InterpretationPlaneNormal.

/// The point closest to both viewing rays (their common perpendicular's midpoint), in
/// frame A, for pixels uv_a of camera A and uv_b of camera B with B at pose X_AB.
/// Works for any rig geometry; on a parallel rig its depth equals DepthFromDisparity.
Eigen::Vector3d TriangulateMidpoint(const PinholeIntrinsics& ka, const PinholeIntrinsics& kb,
                                    const Eigen::Isometry3d& X_AB, const Eigen::Vector2d& uv_a,
                                    const Eigen::Vector2d& uv_b);

/// The unit direction of the 3D line where two interpretation planes meet (eq. 17), both
/// normals in one frame. The sign is arbitrary; callers align it with a reference.
Eigen::Vector3d LineDirectionFromPlanes(const Eigen::Vector3d& n_a, const Eigen::Vector3d& n_b);

/// A 3D line as a point on it and a unit direction.
struct Line3 {
  Eigen::Vector3d point;
  Eigen::Vector3d direction;
};

/// The line where the planes n1·p + d1 = 0 and n2·p + d2 = 0 meet; its point is the one
/// closest to the origin. Throws std::domain_error for (near-)parallel planes.
Line3 IntersectPlanes(const Eigen::Vector3d& n1, double d1, const Eigen::Vector3d& n2, double d2);

}  // namespace servobench
