// The cuboid's measurement model of §7 (peg_in_hole.cc): its analytic Jacobian against
// central differences of the model itself, on projection matrices of two verged cameras.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "harness/scenarios/head_task.h"
#include "tests/controllers/camera_matrix.h"

namespace servobench::head_task {
namespace {

TEST(CuboidModelTest, EdgeJacobianEqualsFiniteDifferences) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  // the head's geometry: two cameras 16 cm apart, 0.8 m from the board, verged on it
  const Matrix34d M[2] = {testing::CameraMatrix({1.35, 0.08, 0.86}, {0.62, 0, 0.24}),
                          testing::CameraMatrix({1.35, -0.08, 0.86}, {0.62, 0, 0.24})};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector4d Sv(0.6 + 0.05 * u(rng), 0.1 * u(rng), 0.30 + 0.05 * u(rng), 0.3 * u(rng));
    // the near bottom edge's corners, 30 mm apart, about 4 cm below the TCP
    const Eigen::Vector3d mid(0.01 * u(rng), 0.01 * u(rng), -0.04);
    const Eigen::Vector3d along = Eigen::Vector3d(u(rng), 1, 0.05 * u(rng)).normalized();
    const Eigen::Vector3d corners[2] = {mid - 0.015 * along, mid + 0.015 * along};
    const Eigen::Matrix<double, 6, 4> J = CuboidEdgeJacobian(M, corners, Sv);
    const double h[4] = {1e-6, 1e-6, 1e-6, 1e-6};
    for (int j = 0; j < 4; ++j) {
      Eigen::Vector4d plus = Sv, minus = Sv;
      plus[j] += h[j];
      minus[j] -= h[j];
      Eigen::Matrix<double, 6, 1> d = CuboidEdgeModel(M, corners, Sv, plus) - CuboidEdgeModel(M, corners, Sv, minus);
      for (int c = 0; c < 2; ++c) d[3 * c + 2] = std::remainder(d[3 * c + 2], 180.0);
      const Eigen::Matrix<double, 6, 1> numeric = d / (2 * h[j]);
      const double scale = std::max(1.0, numeric.cwiseAbs().maxCoeff());
      EXPECT_LT((J.col(j) - numeric).cwiseAbs().maxCoeff(), 1e-5 * scale)
          << "trial " << trial << " column " << j << "\nanalytic " << J.col(j).transpose()
          << "\nnumeric  " << numeric.transpose();
    }
  }
}

}  // namespace
}  // namespace servobench::head_task
