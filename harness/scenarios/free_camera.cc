// free_camera (free_camera.h).

#include <memory>

#include "harness/scenarios/free_camera.h"
#include "harness/world.h"

namespace servobench {

using dots_task::DotsEpisode;

FreeCameraScenario::Params::Params() {
  camera = "mono";
  // ViSP's tutorial-ibvs-4pts start, scaled to this target (0.5 m goal, 0.1 m square)
  start.t_m = Eigen::Vector3d(0.1, -0.07, 0.7);
  start.thetau_deg = Eigen::Vector3d(10, -10, 50);
}

void FreeCameraScenario::PlaceCamera(World& world, const Eigen::Isometry3d& X_WE) {
  X_WE_ = X_WE;
  world.SetMocapPose(body_, X_WE * Eigen::Translation3d(0, 0, -0.06));
}

MaybeEnd FreeCameraScenario::Run(ServoLoop& loop) {
  World& world = loop.LoadScene("free_camera");
  body_ = world.BodyId("free_camera");
  loop.UseToolPose([this] { return X_WE_; });

  DotsEpisode& episode = episode_ = dots_task::MakeEpisode(world, params_);
  PlaceCamera(world, episode.X_WE_goal);
  if (MaybeEnd lost = dots_task::PerceiveGoal(loop, config_, &episode)) return lost;

  const Eigen::Isometry3d X_ET_start = params_.StartX_ET();
  dots_task::RecordStart(loop, X_ET_start);
  PlaceCamera(world, episode.X_WT * X_ET_start.inverse());

  const double dt = loop.control_period();
  dots_task::DotsPhase phase(loop, loop.law(), episode, [&](const Vector6d& twist_E) {
    PlaceCamera(world, X_WE_ * SE3Exp(twist_E * dt));
    world.Step(loop.substeps());   // time goes on; nothing in the scene has dynamics
    return ArmCommand{};
  });
  return dots_task::RunServo(loop, phase);
}

namespace {
[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<FreeCameraScenario>(
      "free_camera", "a kinematic camera (mono or the stereo rig) over four coloured dots, twist laws"));

}  // namespace

}  // namespace servobench
