#include "controllers/blob3d.h"

#include <stdexcept>

#include "controllers/registry.h"

namespace servobench {

Eigen::VectorXd Blob3dController::Features(const StereoBlobObservation& o) const {
  Eigen::VectorXd s(6 * o.blobs.size());
  for (size_t i = 0; i < o.blobs.size(); ++i) {
    s.segment<3>(6 * i) = o.blobs[i].p_E;
    s.segment<3>(6 * i + 3) = o.blobs[i].d_E;
  }
  return s;
}

Eigen::MatrixXd Blob3dController::InteractionMatrix(const StereoBlobObservation& o,
                                                    const StereoCalibration&) const {
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(6 * o.blobs.size(), 6);
  for (size_t i = 0; i < o.blobs.size(); ++i) {
    L.block<3, 3>(6 * i, 0) = -Eigen::Matrix3d::Identity();
    L.block<3, 3>(6 * i, 3) = Skew(o.blobs[i].p_E);
    L.block<3, 3>(6 * i + 3, 3) = Skew(o.blobs[i].d_E);
  }
  return L;
}

Eigen::VectorXd Blob3dController::Error(const Eigen::VectorXd& s,
                                        const Eigen::VectorXd& s_star) const {
  return s - s_star;
}

void Blob3dController::Align(StereoBlobObservation* current,
                             const StereoBlobObservation& desired) const {
  if (current->blobs.size() != desired.blobs.size()) {
    throw std::invalid_argument("blob3d: current and desired observations differ in blob count");
  }
  for (size_t i = 0; i < current->blobs.size(); ++i) {
    if (current->blobs[i].d_E.dot(desired.blobs[i].d_E) < 0) {
      current->blobs[i].d_E = -current->blobs[i].d_E;
    }
  }
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<Blob3dController>(
    "blob3d", "Cervera et al. 3D: stereo point and axis direction per blob, eq. 18"));
}  // namespace

}  // namespace servobench
