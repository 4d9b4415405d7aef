#pragma once
// Spatial algebra shared by the harness and the control laws. Twists are 6-vectors
// (v, ω) expressed in the frame their name says; poses are Eigen::Isometry3d in Drake's
// monogram notation (X_AB is the pose of frame B in frame A).

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace servobench {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Wraps an angle to (−π/2, π/2]: line angles are undirected.
double WrapLineAngle(double angle);

/// The cross-product matrix: Skew(a) * b == a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& a);

/// The screw transform that re-expresses a twist given in frame B (at B's origin) in
/// frame A (at A's origin): V_A = TwistTransform(X_AB) * V_B, with
/// TwistTransform(X_AB) = [R, [p]× R; 0, R] (Cervera et al., eq. 14).
Matrix6d TwistTransform(const Eigen::Isometry3d& X_AB);

/// The rotation vector (unit axis times angle in [0, π]) of a rotation matrix.
Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R);

/// Exponential on SO(3) of a rotation vector r (θu, radians): the rotation by |r| about
/// r/|r| (Rodrigues). Inverse of RotationLog for angles in [0, π).
Eigen::Matrix3d SO3Exp(const Eigen::Vector3d& r);

/// The angle between two undirected lines with these directions, in degrees, in [0, 90].
double AngleBetweenLinesDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

/// A line angle in degrees wrapped to [−90, 90] (std::remainder by 180).
double WrapLineAngleDeg(double deg);

/// Logarithm on SE(3): the twist ξ (v, ω), expressed in the pose's own frame, with
/// X = exp(ξ). Inverse of SE3Exp.
Vector6d SE3Log(const Eigen::Isometry3d& X);

/// Exponential on SE(3) of a twist ξ (v, ω): the pose reached by moving at body twist ξ
/// for unit time from the identity.
Eigen::Isometry3d SE3Exp(const Vector6d& xi);

/// The constant body twist (expressed in the moving frame) that carries X_W0 to X_W1 in
/// dt seconds: X_W1 = X_W0 * SE3Exp(V * dt).
Vector6d BodyTwistBetween(const Eigen::Isometry3d& X_W0, const Eigen::Isometry3d& X_W1,
                          double dt);

/// Absolute orientation (Umeyama 1991, without scale; Horn 1987): the rigid motion X_BA
/// that best maps points measured in frame A onto the same points measured in frame B,
/// p_B ≈ X_BA p_A in the least-squares sense. Needs at least 3 pairs, not all on one line;
/// throws std::domain_error otherwise (and std::invalid_argument for lists of two sizes).
Eigen::Isometry3d FitRigidMotion(const std::vector<Eigen::Vector3d>& p_A,
                                 const std::vector<Eigen::Vector3d>& p_B);

}  // namespace servobench
