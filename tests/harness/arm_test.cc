// The arm: its Jacobian against finite differences of the tool pose, a commanded twist
// against the motion the physics actually produces, and the joint-range guard.

#include <mujoco/mujoco.h>

#include <gtest/gtest.h>

#include "harness/arm.h"
#include "harness/errors.h"
#include "harness/world.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

std::unique_ptr<World> PliersWorld() {
  std::unique_ptr<World> world = World::Load(testing::ModelsDir() + "/scenes/pliers/scene.xml");
  world->ResetToKeyframe("home");
  return world;
}

ArmConfig EyeInHand() {
  ArmConfig config;
  config.tool_site = "eye_in_hand_E";
  return config;
}

TEST(ArmTest, ToolJacobianMatchesFiniteDifferencesOfThePose) {
  std::unique_ptr<World> world = PliersWorld();
  Arm arm(*world, EyeInHand());
  const Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.2, 0.4, -0.3, 1.4, 0.5, 1.0, -0.7).finished();
  world->SetJointPositions(arm.config().joints, q0);
  const Eigen::MatrixXd J = arm.ToolJacobian();
  const Eigen::Isometry3d X0 = arm.ToolPose();
  const double h = 1e-6;
  Eigen::MatrixXd J_numeric(6, 7);
  for (int i = 0; i < 7; ++i) {
    Eigen::VectorXd q = q0;
    q[i] += h;
    world->SetJointPositions(arm.config().joints, q);
    J_numeric.col(i) = BodyTwistBetween(X0, arm.ToolPose(), h);
  }
  EXPECT_MATRIX_NEAR(J, J_numeric, 1e-5);
}

// drive the physics with the velocity servos, re-solving the twist every 10 ms, and compare
// the body twist that carried the tool from one pose to the next with the command
void ExpectTracksTwist(const Vector6d& V_E) {
  std::unique_ptr<World> world = PliersWorld();
  Arm arm(*world, EyeInHand());
  const double control_period = 0.01;
  const int substeps = static_cast<int>(std::lround(control_period / world->timestep()));
  auto run = [&](double seconds) {
    for (int k = 0; k < std::lround(seconds / control_period); ++k) {
      const ArmCommand command = arm.CommandTwist(V_E, control_period);
      ASSERT_EQ(command.speed_scale, 1.0);
      ASSERT_FALSE(command.limit_guard_active);
      world->Step(substeps);
    }
  };
  run(0.1);  // let the servos take up the motion
  const Eigen::Isometry3d X0 = arm.ToolPose();
  const double horizon = 0.3;
  run(horizon);
  const Vector6d V_measured = BodyTwistBetween(X0, arm.ToolPose(), horizon);
  const Eigen::Vector3d v = V_E.head<3>(), w = V_E.tail<3>();
  if (v.norm() > 0) {
    EXPECT_LT((V_measured.head<3>() - v).norm(), 0.02 * v.norm())
        << "commanded v " << v.transpose() << ", measured " << V_measured.head<3>().transpose();
  } else {
    EXPECT_LT(V_measured.head<3>().norm(), 0.02 * 0.05);  // 2% of a slow 5 cm/s
  }
  if (w.norm() > 0) {
    EXPECT_LT((V_measured.tail<3>() - w).norm(), 0.02 * w.norm())
        << "commanded ω " << w.transpose() << ", measured " << V_measured.tail<3>().transpose();
  } else {
    EXPECT_LT(V_measured.tail<3>().norm(), 0.02 * 0.2);  // 2% of a slow 0.2 rad/s
  }
}

TEST(ArmTest, TracksATranslation) {
  Vector6d V;
  V << 0.04, -0.03, 0.05, 0, 0, 0;
  ExpectTracksTwist(V);
}

TEST(ArmTest, TracksARotation) {
  Vector6d V;
  V << 0, 0, 0, 0.1, -0.15, 0.3;
  ExpectTracksTwist(V);
}

TEST(ArmTest, TracksAScrewMotion) {
  Vector6d V;
  V << 0.03, 0.02, -0.04, -0.2, 0.1, 0.25;
  ExpectTracksTwist(V);
}

TEST(ArmTest, ScalesUniformlyToRespectJointSpeedLimits) {
  std::unique_ptr<World> world = PliersWorld();
  Arm arm(*world, EyeInHand());
  Vector6d V;
  V << 2.0, 0, 0, 0, 0, 3.0;  // far beyond what the joints can do
  const ArmCommand command = arm.JointVelocitiesForTwist(V, 0.01);
  EXPECT_LT(command.speed_scale, 1.0);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(command.qdot[i]), arm.speed_limits()[i] + 1e-12) << i;
  }
  // scaling keeps the direction of the tool's motion
  const Vector6d achieved = arm.ToolJacobian() * command.qdot;
  EXPECT_GT(achieved.normalized().dot(V.normalized()), 0.999);
}

// spin the tool about its optical axis for long enough that the wrist runs out of range:
// the guard must stop every joint inside its range, at every physics step
TEST(ArmTest, NeverCrossesAJointLimit) {
  std::unique_ptr<World> world = PliersWorld();
  ArmConfig config = EyeInHand();
  Arm arm(*world, config);
  Vector6d V;
  V << 0, 0, 0.05, 0.3, 0, 3.0;
  bool guard_was_needed = false;
  for (int k = 0; k < 300; ++k) {   // 10 s at 30 Hz
    guard_was_needed |= arm.CommandTwist(V, 1.0 / 30).limit_guard_active;
    for (int s = 0; s < 17; ++s) {
      world->Step(1);
      const Eigen::VectorXd q = arm.JointPositions();
      for (int i = 0; i < 7; ++i) {
        ASSERT_GT(q[i], arm.lower_limits()[i]) << "joint " << i << " at t = " << world->time();
        ASSERT_LT(q[i], arm.upper_limits()[i]) << "joint " << i << " at t = " << world->time();
      }
    }
  }
  EXPECT_TRUE(guard_was_needed) << "the test never reached a joint limit";
}

// with no twist asked for, the null-space term alone moves the joints towards the middle
// of their ranges while the tool stays where it is
TEST(ArmTest, NullSpaceMotionAvoidsJointLimitsWithoutMovingTheTool) {
  std::unique_ptr<World> world = PliersWorld();
  Arm arm(*world, EyeInHand());
  const Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.3, 0.5, 1.2, 1.3, -0.6, 1.0, 0.2).finished();
  world->SetJointPositions(arm.config().joints, q0);
  const ArmCommand command = arm.JointVelocitiesForTwist(Vector6d::Zero(), 0.01);
  EXPECT_GT(command.qdot.norm(), 1e-3);
  EXPECT_LT((arm.ToolJacobian() * command.qdot).norm(), 1e-9);
  // the distance to the middle of the ranges, H(q), decreases along the motion
  auto H = [&](const Eigen::VectorXd& q) {
    const Eigen::VectorXd mid = 0.5 * (arm.lower_limits() + arm.upper_limits());
    const Eigen::VectorXd range = arm.upper_limits() - arm.lower_limits();
    return ((q - mid).array() / range.array()).square().sum();
  };
  EXPECT_LT(H(q0 + 0.01 * command.qdot), H(q0));
}

TEST(ArmTest, RejectsAMismatchedActuator) {
  std::unique_ptr<World> world = PliersWorld();
  ArmConfig config = EyeInHand();
  std::swap(config.actuators[0], config.actuators[1]);
  EXPECT_THROW(Arm(*world, config), UsageError);
}

}  // namespace
}  // namespace servobench
