#pragma once
// The one rank convention of every law, twist and TCP-increment alike: a singular value
// counts when above RankTolerance (σ_max · 1e-9 · max(rows, cols)); the rank, the
// condition number and the pseudo-inverse all use it, so the trace's rank, the
// min_rank metric and the directions a law moves in agree.

#include <Eigen/Core>

namespace servobench {

/// The singular-value cut-off: σ_max · 1e-9 · max(rows, cols).
double RankTolerance(const Eigen::VectorXd& sigma, const Eigen::MatrixXd& A);
/// Rank and condition number σ_max / σ_min of A; the condition is ∞ below full column
/// rank (a direction A cannot see).
void RankAndCondition(const Eigen::MatrixXd& A, int* rank, double* condition);
/// The pseudo-inverse that inverts only the singular values RankAndCondition counts.
Eigen::MatrixXd TruncatedPseudoInverse(const Eigen::MatrixXd& A);

}  // namespace servobench
