// The TCP-increment laws (Pauli et al., eq. 7) in closed loop against synthetic cameras,
// and the triangulation the head scenarios lift goals with, as round trips.

#include "controllers/tcp_servo.h"

#include <gtest/gtest.h>

#include "controllers/external.h"

#include "geometry/pinhole.h"
#include "controllers/projection_servo.h"
#include "controllers/registry.h"
#include "tests/controllers/camera_matrix.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::CameraMatrix;

// the head's two cameras, 0.16 m apart, looking at the board
const Matrix34d kM1 = CameraMatrix({1.35, 0.08, 0.86}, {0.62, 0, 0.24});
const Matrix34d kM2 = CameraMatrix({1.35, -0.08, 0.86}, {0.62, 0, 0.24});

Eigen::VectorXd Stereo(const Eigen::Vector3d& P) {
  Eigen::VectorXd Q(4);
  Q << ProjectWithMatrix(kM1, P), ProjectWithMatrix(kM2, P);
  return Q;
}

// runs a law until it stops (C = 0) or 200 cycles; returns the cycles
int RunLaw(TcpServoLaw& law, const Eigen::VectorXd& Q_star, Eigen::Vector3d* P) {
  for (int k = 0; k < 200; ++k) {
    const TcpServoStep step = law.Step(Stereo(*P), Q_star, *P, StereoProjectionJacobian(kM1, kM2, *P));
    if (step.within_eta) return k;
    *P += step.C;
  }
  return 200;
}

TEST(TcpServoTest, EveryRegisteredLawBringsThePointToItsGoal) {
  const Eigen::Vector3d goal(0.62, -0.15, 0.27);
  for (const auto& entry : TcpServoLaws().entries()) {
    Json params = {{"eta_px", 0.05}};
    // the external law, with the numpy port of the paper's law as its process
    if (entry.name == "external") {
      params["command"] = "/usr/bin/python3 " + std::string(SERVOBENCH_SOURCE_DIR) +
                          "/examples/python_controller/projection_jacobian.py";
      SetCommandPolicy({params["command"]}, false);   // as --command would allow it
    }
    const auto law = MakeTcpServoLaw(entry.name, params);
    Eigen::Vector3d P(0.55, -0.05, 0.40);
    const int cycles = RunLaw(*law, Stereo(goal), &P);
    EXPECT_LT(cycles, 200) << entry.name;
    EXPECT_LT((P - goal).norm(), 1e-3) << entry.name << ": stopped at " << P.transpose();
  }
}

TEST(TcpServoTest, TheJacobianBaselinesDifferFromThePapersLaw) {
  // from far off, the kept first Jacobian and Broyden's estimate take other paths than the
  // law that re-evaluates J at every step: the registry's entries are not one law thrice
  const Eigen::Vector3d goal(0.62, 0.15, 0.26);
  std::vector<Eigen::Vector3d> second_points;
  for (const char* name : {"projection_jacobian", "initial_jacobian", "broyden"}) {
    const auto law = MakeTcpServoLaw(name, {{"servo_factor", 0.3}, {"max_step_m", 0.2}});
    Eigen::Vector3d P(0.45, -0.20, 0.45);
    for (int k = 0; k < 3; ++k) P += law->Step(Stereo(P), Stereo(goal), P, StereoProjectionJacobian(kM1, kM2, P)).C;
    second_points.push_back(P);
  }
  EXPECT_GT((second_points[0] - second_points[1]).norm(), 1e-4);
  EXPECT_GT((second_points[0] - second_points[2]).norm(), 1e-4);
}

TEST(TcpServoTest, EtaStopsOnTheReachableErrorAndReportsTheRest) {
  TcpServoConfig config;
  config.eta_px = 0.5;
  ProjectionJacobianLaw law(config);
  const Eigen::Vector3d P(0.62, 0, 0.3);
  const Eigen::Matrix<double, 4, 3> J = StereoProjectionJacobian(kM1, kM2, P);
  // an error orthogonal to J's range: no motion removes it; the law must stop
  Eigen::FullPivLU<Eigen::MatrixXd> lu(J.transpose());
  const Eigen::Vector4d unreachable = lu.kernel().col(0).normalized() * 3.0;
  TcpServoStep step = law.Step(Stereo(P), Stereo(P) + unreachable, P, J);
  EXPECT_TRUE(step.within_eta);
  EXPECT_TRUE(step.C.isZero());
  EXPECT_NEAR(step.residual, 3.0, 1e-9);
  // a reachable error of the same size moves the hand by s J† e
  const Eigen::Vector4d reachable = J * Eigen::Vector3d(0.003, 0, 0);
  step = law.Step(Stereo(P), Stereo(P) + reachable, P, J);
  EXPECT_FALSE(step.within_eta);
  EXPECT_MATRIX_NEAR(step.C, Eigen::Vector3d(0.0015, 0, 0), 1e-9);
}

TEST(TcpServoTest, StepsAreClippedPerComponentAndBadInputIsRefused) {
  TcpServoConfig config;
  config.max_step_m = 0.01;
  ProjectionJacobianLaw law(config);
  const Eigen::Vector3d P(0.62, 0, 0.3);
  const Eigen::Matrix<double, 4, 3> J = StereoProjectionJacobian(kM1, kM2, P);
  const TcpServoStep step = law.Step(Stereo(P), Stereo(P + Eigen::Vector3d(0.5, 0, 0)), P, J);
  EXPECT_LE(step.C.cwiseAbs().maxCoeff(), 0.01 + 1e-12);
  EXPECT_THROW(law.Step(Stereo(P), Stereo(P), Eigen::Vector2d(0, 0), J), std::invalid_argument);
  TcpServoConfig bad;
  bad.servo_factor = 3;
  EXPECT_THROW(ValidateConfig(bad), ConfigError);
  try {
    MakeTcpServoLaw("newton");
    FAIL() << "an unknown law was made";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("broyden, external, initial_jacobian, projection_jacobian"), std::string::npos) << e.what();
  }
}

// Broyden's update is the least change of J that satisfies the secant condition
// J·ΔS = ΔQ for the last executed increment (Broyden 1965): checked on the Jacobian the
// law uses in the cycle after a move, for a J_model that it must no longer consult
TEST(TcpServoTest, BroydenSatisfiesTheSecantConditionWithTheLeastChange) {
  const auto law = MakeTcpServoLaw("broyden");
  const Eigen::Vector3d P1(0.55, -0.05, 0.40), P2(0.57, -0.02, 0.38);
  const Eigen::MatrixXd J1 = StereoProjectionJacobian(kM1, kM2, P1);
  const Eigen::Vector4d goal = Stereo(Eigen::Vector3d(0.62, -0.15, 0.27));
  const TcpServoStep first = law->Step(Stereo(P1), goal, P1, J1);
  EXPECT_MATRIX_NEAR(first.J, J1, 1e-12);
  // a model Jacobian that is wrong on purpose: Broyden ignores it after the first cycle
  const Eigen::MatrixXd wrong = 3 * J1 + Eigen::MatrixXd::Ones(4, 3);
  const TcpServoStep second = law->Step(Stereo(P2), goal, P2, wrong);
  const Eigen::Vector3d dS = P2 - P1;
  const Eigen::Vector4d dQ = Stereo(P2) - Stereo(P1);
  EXPECT_MATRIX_NEAR(Eigen::Vector4d(second.J * dS), dQ, 1e-9);
  // orthogonal to ΔS nothing changed
  const Eigen::Vector3d across = dS.unitOrthogonal();
  EXPECT_MATRIX_NEAR(Eigen::Vector4d(second.J * across), Eigen::Vector4d(J1 * across), 1e-9);
}

TEST(TcpServoTest, InitialJacobianKeepsItsFirstJacobian) {
  const auto law = MakeTcpServoLaw("initial_jacobian");
  const Eigen::Vector3d P1(0.55, -0.05, 0.40), P2(0.60, 0.05, 0.30);
  const Eigen::MatrixXd J1 = StereoProjectionJacobian(kM1, kM2, P1);
  const Eigen::MatrixXd J2 = StereoProjectionJacobian(kM1, kM2, P2);
  ASSERT_GT((J1 - J2).norm(), 1.0);   // the model's J does change between the two points
  const Eigen::Vector4d goal = Stereo(Eigen::Vector3d(0.62, -0.15, 0.27));
  law->Step(Stereo(P1), goal, P1, J1);
  EXPECT_MATRIX_NEAR(law->Step(Stereo(P2), goal, P2, J2).J, J1, 1e-12);
  // the paper's law takes the model's J at every step
  const auto paper = MakeTcpServoLaw("projection_jacobian");
  paper->Step(Stereo(P1), goal, P1, J1);
  EXPECT_MATRIX_NEAR(paper->Step(Stereo(P2), goal, P2, J2).J, J2, 1e-12);
}

TEST(TcpServoTest, TriangulationInvertsBothProjections) {
  for (const Eigen::Vector3d& P : {Eigen::Vector3d(0.62, -0.15, 0.235), Eigen::Vector3d(0.5, 0.2, 0.45),
                                   Eigen::Vector3d(0.9, 0.0, 0.6)}) {
    const Eigen::Vector3d back = TriangulateWithMatrices(kM1, kM2, ProjectWithMatrix(kM1, P), ProjectWithMatrix(kM2, P));
    EXPECT_LT((back - P).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace servobench
