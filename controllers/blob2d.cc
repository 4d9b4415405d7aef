#include "controllers/blob2d.h"

#include <cmath>

#include "controllers/registry.h"

namespace servobench {

Eigen::Matrix<double, 3, 6> OrientedBlobInteraction(const BlobImageFeature& f,
                                                    const PinholeIntrinsics& k,
                                                    const Eigen::Vector3d& p_C,
                                                    const Eigen::Vector3d& m_C) {
  const double x = (f.u - k.u0) / k.fu, y = (f.v - k.v0) / k.fv, Z = p_C.z();
  Eigen::Matrix<double, 3, 6> L;
  // the point: ẋ = [−1/Z, 0, x/Z, xy, −(1 + x²), y] T, scaled to pixels
  L.row(0) << -1 / Z, 0, x / Z, x * y, -(1 + x * x), y;
  L.row(1) << 0, -1 / Z, y / Z, 1 + y * y, -x * y, -x;
  L.row(0) *= k.fu;
  L.row(1) *= k.fv;
  // the 3D axis: own plane n̂·P = 0 meets the other plane m·(P − p) = 0 along direction
  // d = n̂ × m, through P0 = (m·p) (d × n̂) / |d|², the line's point nearest the centre
  const Eigen::Vector3d n_own =
      k.InterpretationPlaneNormal(Eigen::Vector2d(f.u, f.v), f.theta);
  const Eigen::Vector3d u = n_own.cross(m_C);
  const Eigen::Vector3d P0 = m_C.dot(p_C) * u.cross(n_own) / u.squaredNorm();
  const Eigen::Vector3d d_C = u.normalized();
  // the interpretation plane's unnormalised normal n = P0 × d moves as
  // ṅ = [d]× v + [n]× ω; the pixel line is K⁻ᵀ n = (a, b, ·) with a = n_x/Fu, b = n_y/Fv,
  // and θ = atan2(b, a)
  const Eigen::Vector3d n = P0.cross(d_C);
  Eigen::Matrix<double, 3, 6> n_dot;
  n_dot << Skew(d_C), Skew(n);
  const double a = n.x() / k.fu, b = n.y() / k.fv;
  L.row(2) = (a * n_dot.row(1) / k.fv - b * n_dot.row(0) / k.fu) / (a * a + b * b);
  return L;
}

Eigen::VectorXd StackImageFeatures(const StereoBlobObservation& o) {
  const int n = static_cast<int>(o.blobs.size());
  Eigen::VectorXd s(6 * n);
  for (int c = 0; c < 2; ++c) {
    for (int i = 0; i < n; ++i) {
      const BlobImageFeature& f = o.blobs[i].image[c];
      s.segment<3>(3 * (c * n + i)) << f.u, f.v, f.theta;
    }
  }
  return s;
}

Eigen::VectorXd ImageFeatureError(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) {
  Eigen::VectorXd e = s - s_star;
  for (int i = 2; i < e.size(); i += 3) e[i] = WrapLineAngle(e[i]);
  return e;
}

std::optional<std::string> Blob2dController::Refuses(const Params&, const Observables& o) {
  if (o.cameras < 2) return "blob2d is a stereo law; the scenario has one camera";
  if (!o.oriented_blobs) return "blob2d needs oriented blobs (u, v, θ); the scenario's points have no axis";
  return std::nullopt;
}

Blob2dController::Blob2dController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), angle_scale_(params.angle_unit == "deg" ? 180 / M_PI : 1.0) {
  ValidateConfig(params);
}

Eigen::VectorXd Blob2dController::Features(const StereoBlobObservation& o) const {
  Eigen::VectorXd s = StackImageFeatures(o);
  for (int i = 2; i < s.size(); i += 3) s[i] *= angle_scale_;
  return s;
}

Eigen::MatrixXd Blob2dController::InteractionMatrix(const StereoBlobObservation& o,
                                                    const StereoCalibration& calibration) const {
  const int n = static_cast<int>(o.blobs.size());
  Eigen::MatrixXd L(6 * n, 6);
  for (int c = 0; c < 2; ++c) {
    const int other = 1 - c;
    const CameraCalibration& camera = calibration.camera[c];
    const Eigen::Isometry3d X_CE = camera.X_EC.inverse();
    const Eigen::Matrix3d R_CO = X_CE.linear() * calibration.camera[other].X_EC.linear();
    const Matrix6d M = TwistTransform(X_CE);   // end-effector twist → camera twist
    for (int i = 0; i < n; ++i) {
      const StereoBlob& blob = o.blobs[i];
      L.block<3, 6>(3 * (c * n + i), 0) =
          OrientedBlobInteraction(blob.image[c], camera.intrinsics, X_CE * blob.p_E,
                                  R_CO * blob.n_C[other]) * M;
      L.row(3 * (c * n + i) + 2) *= angle_scale_;
    }
  }
  return L;
}

Eigen::VectorXd Blob2dController::Error(const Eigen::VectorXd& s,
                                        const Eigen::VectorXd& s_star) const {
  Eigen::VectorXd e = s - s_star;
  for (int i = 2; i < e.size(); i += 3) e[i] = WrapLineAngle(e[i] / angle_scale_) * angle_scale_;
  return e;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<Blob2dController>(
    "blob2d", "Cervera et al. 2D: (u, v, θ) per blob and camera, eq. 11–13"));
}  // namespace

}  // namespace servobench
