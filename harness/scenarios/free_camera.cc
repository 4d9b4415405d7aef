// free_camera (free_camera.h).

#include <memory>

#include "harness/scenarios/free_camera.h"

namespace servobench {

FreeCameraScenario::Params::Params() {
  camera = "mono";
  // ViSP's tutorial-ibvs-4pts start, scaled to this target (0.5 m goal, 0.1 m square)
  start.t_m = Eigen::Vector3d(0.1, -0.07, 0.7);
  start.thetau_deg = Eigen::Vector3d(10, -10, 50);
}

Next FreeCameraScenario::Initialize(ServoLoop& loop) {
  loop.LoadScene("free_camera");
  return dots_task::RunFreeCamera(loop, config_, params_, &episode_);
}

namespace {
[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<FreeCameraScenario>(
      "free_camera", "a kinematic camera (mono or the stereo rig) over four coloured dots, twist laws"));

}  // namespace

}  // namespace servobench
