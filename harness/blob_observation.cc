#include "harness/blob_observation.h"

#include <stdexcept>

#include "perception/stereo.h"

namespace servobench {

BlobImageFeature ImageFeatureOf(const Blob& b) {
  return {b.centroid.x(), b.centroid.y(), b.theta, b.area_px, b.moments};
}

StereoBlobObservation MakeStereoBlobObservation(const std::vector<Blob>& left,
                                                const std::vector<Blob>& right,
                                                const StereoCalibration& believed) {
  if (left.size() != right.size()) {
    throw std::invalid_argument("stereo blobs: " + std::to_string(left.size()) + " left, " +
                                std::to_string(right.size()) + " right");
  }
  const CameraCalibration& L = believed.camera[kLeft];
  const CameraCalibration& R = believed.camera[kRight];
  const Eigen::Isometry3d X_LR = L.X_EC.inverse() * R.X_EC;
  StereoBlobObservation o;
  for (size_t i = 0; i < left.size(); ++i) {
    StereoBlob blob;
    blob.image[kLeft] = ImageFeatureOf(left[i]);
    blob.image[kRight] = ImageFeatureOf(right[i]);
    const Eigen::Vector3d p_L =
        TriangulateMidpoint(L.intrinsics, R.intrinsics, X_LR, left[i].centroid, right[i].centroid);
    blob.p_E = L.X_EC * p_L;
    blob.n_C[kLeft] = L.intrinsics.InterpretationPlaneNormal(left[i].centroid, left[i].theta);
    blob.n_C[kRight] = R.intrinsics.InterpretationPlaneNormal(right[i].centroid, right[i].theta);
    blob.d_E = LineDirectionFromPlanes(L.X_EC.linear() * blob.n_C[kLeft],
                                       R.X_EC.linear() * blob.n_C[kRight]);
    o.blobs.push_back(blob);
  }
  return o;
}

}  // namespace servobench
