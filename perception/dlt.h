#pragma once
// The camera's 3×4 projection matrix from 3D–2D correspondences by linear least squares
// (the direct linear transform) with Hartley's normalisation of both point sets, as Pauli
// et al. estimate each head camera's M from tool-centre-point positions in the
// manipulator frame and the hand tip's image positions.

#include <vector>

#include <Eigen/Core>

#include "geometry/projection.h"

namespace servobench {

struct ProjectionEstimate {
  Matrix34d M;                      // scaled so that |Mv3 (first three)| = 1, points in front
  double rms_reprojection_px = 0;   // over the training pairs
  double max_reprojection_px = 0;
};

/// Needs at least 6 pairs not all on one plane. Throws std::invalid_argument for too few
/// or mismatched pairs, std::domain_error for a degenerate configuration.
ProjectionEstimate EstimateProjectionMatrix(const std::vector<Eigen::Vector3d>& P,
                                            const std::vector<Eigen::Vector2d>& p);

}  // namespace servobench
