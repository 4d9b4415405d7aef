#pragma once
// free_camera: the set-up on which the classic laws are usually compared (ViSP's
// vpSimulatorCamera, Corke's toolbox): a camera with no arm over the planar target of
// coloured dots. Its pose is integrated exactly each control period by the SE(3)
// exponential of the commanded twist, X_WE ← X_WE · exp(T Δt): no speed limits, no
// dynamics. The camera is the eye-in-hand rig (camera "stereo") or one camera of the
// same optics at E (camera "mono"); start and goal are the target's pose in E.
//
// A variant derives from it: its Params derive from these (its constructor may turn its
// own parameters into these, e.g. another goal), and its Judge measures what it adds
// after this one's.

#include "harness/scenario.h"
#include "harness/scenarios/dots_task.h"

namespace servobench {

class FreeCameraScenario : public Scenario, public dots_task::DotsScenarioTraits {
 public:
  struct Params : dots_task::DotsParams {
    Params();
  };
  static void LoopDefaults(LoopConfig* loop) { loop->timeout_s = 60; }

  FreeCameraScenario(const EpisodeConfig& config, const Params& params) : config_(config), params_(params) {}
  Next Initialize(ServoLoop& loop) override;
  /// The performance tests' metrics (dots_task::Judge).
  void Judge(ServoLoop& loop) override { dots_task::Judge(loop, episode_); }

 protected:
  const EpisodeConfig& config_;
  Params params_;
  dots_task::DotsEpisode episode_;   // once Run has set it up
};

}  // namespace servobench
