// One convention for every law: the error is s − s* (twist laws and TCP-increment laws
// alike), and rank and condition come from one tolerance (matrix_rank.h).

#include <gtest/gtest.h>

#include "controllers/matrix_rank.h"
#include "controllers/registry.h"

namespace servobench {
namespace {

TEST(ErrorConventionTest, TcpLawsReportSMinusSStarAndStepAgainstIt) {
  const Eigen::Vector2d Q(110, 95), Q_star(100, 100), Sv(0.2, 0.3);
  const Eigen::Matrix2d J = Eigen::Vector2d(1000, 800).asDiagonal();   // px per m
  for (const char* name : {"projection_jacobian", "initial_jacobian", "broyden"}) {
    const TcpServoStep step = MakeTcpServoLaw(name)->Step(Q, Q_star, Sv, J);
    EXPECT_LT((step.error - (Q - Q_star)).norm(), 1e-12) << name;
    // C = −s J⁻¹ (s − s*): towards the goal
    const Eigen::Vector2d expected = -0.5 * J.inverse() * (Q - Q_star);
    EXPECT_LT((step.C - expected).norm(), 1e-12) << name;
    EXPECT_EQ(step.rank, 2) << name;
    EXPECT_NEAR(step.condition, 1.25, 1e-12) << name;
  }
}

TEST(ErrorConventionTest, OneRankToleranceForEveryMatrixShape) {
  // a 4×3 stereo Jacobian with one direction 1e-11 of the largest: below σ_max·1e-9·4
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(4, 3);
  J(0, 0) = 1000, J(1, 1) = 500, J(2, 2) = 1e-8;
  int rank = 0;
  double condition = 0;
  RankAndCondition(J, &rank, &condition);
  EXPECT_EQ(rank, 2);
  EXPECT_TRUE(std::isinf(condition));
  // the truncated inverse leaves that direction alone
  EXPECT_EQ(TruncatedPseudoInverse(J)(2, 2), 0);
  J(2, 2) = 1e-3;   // well above the tolerance: full rank, σ_max / σ_min
  RankAndCondition(J, &rank, &condition);
  EXPECT_EQ(rank, 3);
  EXPECT_NEAR(condition, 1e6, 1e-3);
}

}  // namespace
}  // namespace servobench
