// Projection-matrix servoing math against finite differences and a closed loop.

#include "controllers/projection_servo.h"

#include <random>

#include <gtest/gtest.h>

#include "geometry/pinhole.h"
#include "tests/controllers/camera_matrix.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::CameraMatrix;

TEST(ProjectionServoTest, JacobianEqualsFiniteDifferencesOfTheProjection) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  const Matrix34d M = CameraMatrix({1.4, 0.3, 0.9}, {0.6, 0, 0.3}, 40);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d P(0.6 + u(rng), u(rng), 0.3 + u(rng));
    Eigen::Matrix<double, 2, 3> numeric;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d h = 1e-6 * Eigen::Vector3d::Unit(j);
      numeric.col(j) = (ProjectWithMatrix(M, P + h) - ProjectWithMatrix(M, P - h)) / 2e-6;
    }
    EXPECT_MATRIX_NEAR(ProjectionJacobian(M, P), numeric, 1e-5);
  }
}

TEST(ProjectionServoTest, StereoLawBringsThePointToItsGoalAndStopsInsideEta) {
  const Matrix34d M1 = CameraMatrix({1.35, 0.08, 0.83}, {0.6, 0, 0.25}, 40);
  const Matrix34d M2 = CameraMatrix({1.35, -0.08, 0.83}, {0.6, 0, 0.25}, 40);
  const Eigen::Vector3d goal(0.62, -0.15, 0.25);
  Eigen::Vector4d Q_star;
  Q_star << ProjectWithMatrix(M1, goal), ProjectWithMatrix(M2, goal);
  Eigen::Vector3d P(0.5, 0.05, 0.4);
  int steps = 0;
  for (; steps < 100; ++steps) {
    Eigen::Vector4d Q;
    Q << ProjectWithMatrix(M1, P), ProjectWithMatrix(M2, P);
    const Eigen::VectorXd C = ProjectionServoStep(StereoProjectionJacobian(M1, M2, P), Q_star, Q, 0.5, 0.1);
    if (C.isZero()) break;
    P += C;
  }
  EXPECT_LT(steps, 100);
  EXPECT_LT((P - goal).norm(), 1e-3);
  Eigen::Vector4d Q;
  Q << ProjectWithMatrix(M1, P), ProjectWithMatrix(M2, P);
  EXPECT_LE((Q_star - Q).norm(), 0.1);
}

TEST(ProjectionServoTest, RefusesBadInput) {
  const Matrix34d M = CameraMatrix({1.4, 0, 0.9}, {0.6, 0, 0.3}, 40);
  EXPECT_THROW(ProjectWithMatrix(M, Eigen::Vector3d(3, 0, 1.5)), std::domain_error);   // behind
  EXPECT_THROW(ProjectionServoStep(Eigen::MatrixXd::Zero(4, 3), Eigen::VectorXd::Ones(4),
                                   Eigen::VectorXd::Zero(4), 1, 0.1),
               std::domain_error);
  EXPECT_THROW(ProjectionServoStep(Eigen::MatrixXd::Identity(4, 3), Eigen::VectorXd::Ones(3),
                                   Eigen::VectorXd::Zero(4), 1, 0.1),
               std::invalid_argument);
}

}  // namespace
}  // namespace servobench
