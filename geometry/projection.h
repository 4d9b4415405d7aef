#pragma once
// Projection matrices (Pauli, Schmidt and Sommer): the image point of a 3D point P in the
// manipulator frame is p = (1/ξ) M (P, 1) with ξ = Mv3 · (P, 1) (eq. 5); its Jacobian
// follows from M alone (eq. 6), stacked over two cameras in eq. 8; two cameras' image
// points give the 3D point back by linear triangulation.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace servobench {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

/// p = (1/ξ) M (P, 1), ξ = Mv3 · (P, 1). Throws std::domain_error when ξ ≤ 0 (the point is
/// behind the camera).
Eigen::Vector2d ProjectWithMatrix(const Matrix34d& M, const Eigen::Vector3d& P);

/// ∂p/∂P (2×3): ∂p_i/∂P_j = (m_ij ξ − m_3j (Mv_i · P̃)) / ξ² (eq. 6).
Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Matrix34d& M, const Eigen::Vector3d& P);

/// The stereo Jacobian J = [J1; J2] (4×3) of both cameras' image points (eq. 8).
Eigen::Matrix<double, 4, 3> StereoProjectionJacobian(const Matrix34d& M1, const Matrix34d& M2,
                                                     const Eigen::Vector3d& P);

/// The optical centre of a camera with projection matrix M: M's right null vector,
/// dehomogenised (M (C, 1) = 0). Throws std::domain_error for a camera at infinity.
Eigen::Vector3d CameraCentre(const Matrix34d& M);

/// The 3D point whose images through M1 and M2 are nearest p1 and p2 in the algebraic
/// sense (linear triangulation: the null vector of the four rows p_x m3 − m1, p_y m3 − m2).
/// Throws std::domain_error for a point at infinity.
Eigen::Vector3d TriangulateWithMatrices(const Matrix34d& M1, const Matrix34d& M2,
                                        const Eigen::Vector2d& p1, const Eigen::Vector2d& p2);

}  // namespace servobench
