// dots: the eye-in-hand PA-10 servoes onto the planar target of coloured dots, by any
// twist law: the classic laws' task with an arm's kinematics, speed limits and dynamics
// in the loop, beside the free camera's exact motion. Start and goal are the target's
// pose in E, as for the free camera; the arm reaches them by inverse kinematics.

#include <memory>

#include "harness/arm.h"
#include "harness/scenario.h"
#include "harness/scenarios/dots_task.h"
#include "harness/world.h"

namespace servobench {
namespace {

using dots_task::DotsEpisode;
using dots_task::DotsParams;

class DotsScenario : public Scenario, public dots_task::DotsScenarioTraits {
 public:
  struct Params : DotsParams {
    Params() {
      // within the arm's comfortable reach over the target (the rig starts 0.46 m up)
      goal.t_m = Eigen::Vector3d(0, 0, 0.4);
      start.t_m = Eigen::Vector3d(0.04, -0.03, 0.5);
      start.thetau_deg = Eigen::Vector3d(5, -5, 30);
    }
    void Validate() const {
      DotsParams::Validate();
      Require(camera == "stereo", "camera: the arm carries the stereo rig (mono is the free camera's)");
    }
  };
  static void LoopDefaults(LoopConfig* loop) { loop->timeout_s = 90; }

  DotsScenario(const EpisodeConfig& config, const Params& params) : config_(config), params_(params) {}
  MaybeEnd Run(ServoLoop& loop) override;
  void Judge(ServoLoop& loop) override { dots_task::Judge(loop, episode_); }

 private:
  const EpisodeConfig& config_;
  Params params_;
  DotsEpisode episode_;
};

MaybeEnd DotsScenario::Run(ServoLoop& loop) {
  const SceneInfo& scene = FindScene("dots");
  World& world = loop.LoadScene("dots");
  ArmConfig arm_config;
  arm_config.tool_site = "eye_in_hand_E";
  Arm& arm = loop.MakeArm(arm_config);

  DotsEpisode& episode = episode_ = dots_task::MakeEpisode(world, params_);
  const Eigen::VectorXd q_home = arm.JointPositions();
  Eigen::VectorXd q_goal, q_start;
  if (!arm.SolveInverseKinematics(episode.X_WE_goal, q_home, &q_goal)) {
    return EpisodeEnd{"unreachable", "no joint configuration reaches the goal pose"};
  }
  // the arm is at the goal after the IK
  if (MaybeEnd lost = dots_task::PerceiveGoal(loop, config_, &episode)) return lost;

  const Eigen::Isometry3d X_ET_start = params_.StartX_ET();
  dots_task::RecordStart(loop, X_ET_start);
  if (!arm.SolveInverseKinematics(episode.X_WT * X_ET_start.inverse(), q_goal, &q_start)) {
    return EpisodeEnd{"unreachable", "no joint configuration reaches the start pose"};
  }
  world.ResetToKeyframe(scene.keyframe);
  world.SetJointPositions(arm_config.joints, q_start);
  arm.Stop();

  const double dt = loop.control_period();
  dots_task::DotsPhase phase(loop, loop.law(), episode, [&](const Vector6d& twist_E) {
    const ArmCommand command = arm.CommandTwist(twist_E, dt);
    world.Step(loop.substeps());
    return command;
  });
  return dots_task::RunServo(loop, phase);
}

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<DotsScenario>(
      "dots", "the eye-in-hand arm onto four coloured dots on the floor, twist laws (the classic laws' task)"));

}  // namespace

}  // namespace servobench
