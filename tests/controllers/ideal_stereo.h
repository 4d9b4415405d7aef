#pragma once
// What an ideal, exactly calibrated stereo rig perceives of straight 3D segments standing
// in for blobs: the independent truth the controller tests differentiate.

#include <cmath>
#include <vector>

#include "controllers/features.h"
#include "geometry/spatial.h"

namespace servobench::testing {

// a straight 3D segment: its point and unit axis, in the world
struct Segment {
  Eigen::Vector3d p_W, d_W;
};

inline StereoBlobObservation Observe(const std::vector<Segment>& segments,
                                     const Eigen::Isometry3d& X_WE, const StereoCalibration& cal) {
  StereoBlobObservation o;
  for (const Segment& s : segments) {
    StereoBlob blob;
    blob.p_E = X_WE.inverse() * s.p_W;
    blob.d_E = X_WE.linear().transpose() * s.d_W;
    for (int c = 0; c < 2; ++c) {
      const Eigen::Isometry3d X_CW = (X_WE * cal.camera[c].X_EC).inverse();
      const PinholeIntrinsics& k = cal.camera[c].intrinsics;
      const Eigen::Vector2d uv = k.Project(X_CW * s.p_W);
      const Eigen::Vector2d dir = k.Project(X_CW * (s.p_W + 1e-3 * s.d_W)) - uv;   // (−sin θ, cos θ)
      blob.image[c] = {uv.x(), uv.y(), WrapLineAngle(std::atan2(-dir.x(), dir.y()))};
      blob.n_C[c] = k.InterpretationPlaneNormal(uv, blob.image[c].theta);
    }
    o.blobs.push_back(blob);
  }
  return o;
}

}  // namespace servobench::testing
