// dots: the eye-in-hand PA-10 servoes onto the planar target of coloured dots, by any
// twist law: the classic laws' task with an arm's kinematics, speed limits and dynamics
// in the loop, beside the free camera's exact motion. Start and goal are the target's
// pose in E, as for the free camera; the arm reaches them by inverse kinematics.

#include <memory>

#include "harness/scenario.h"
#include "harness/scenarios/dots_task.h"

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
  Next Initialize(ServoLoop& loop) override;
  void Judge(ServoLoop& loop) override { dots_task::Judge(loop, episode_); }

 private:
  const EpisodeConfig& config_;
  Params params_;
  DotsEpisode episode_;
};

Next DotsScenario::Initialize(ServoLoop& loop) {
  loop.LoadScene("dots");
  return dots_task::RunArm(loop, FindScene("dots").keyframe, config_, params_, &episode_);
}

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<DotsScenario>(
      "dots", "the eye-in-hand arm onto four coloured dots on the floor, twist laws (the classic laws' task)"));

}  // namespace

}  // namespace servobench
