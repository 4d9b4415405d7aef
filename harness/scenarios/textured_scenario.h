#pragma once
// The textured scenes' scenario (poster.cc, clutter.cc): the planar-target task of the
// dots scenarios on a textured poster, for the image-based laws (feature matching,
// photometric servoing, learned laws) that need texture to see anything. The poster
// (scikit-image's astronaut, public domain, in grey: models/textures/LICENSES.md) lies
// under the coloured dots, in the dots' frame T, so that everything of the dots scenarios
// holds on it: start and goal as the target's pose in E, sampled starts and the canonical
// tasks, the dots as the loop's measurement (its goal test, the trace, the performance
// tests' metrics; point laws servo on them as on the dots) and pose success. An image law
// sees the rendered images: the poster, the dots and what is around them, which the
// Scenes say (the scene files, whether all of it is one plane, the poster's default side).
//
// mount "free": the free camera (mono or the stereo rig, exact motion); "arm": the
// eye-in-hand PA-10 (the stereo rig, the arm's limits and dynamics). Lighting: the scene's
// top light (intensity and direction) and the headlight (ambient and diffuse), set at the
// start; episode.perturbation.image.light_change_* changes it during the episode.

#include <cmath>
#include <set>
#include <string>

#include "harness/scenario.h"
#include "harness/scenarios/dots_task.h"
#include "harness/world.h"

namespace servobench {

template <typename Scenes>
class TexturedScenario : public Scenario, public dots_task::DotsScenarioTraits {
 public:
  struct Params : dots_task::DotsParams {
    std::string mount = "free";
    double side_m = Scenes::kPosterSide_m;
    dots_task::Lighting lighting;

    Params() {
      camera = "mono";
      // the free camera's start (ViSP's tutorial-ibvs-4pts, scaled: 0.5 m goal)
      start.t_m = Eigen::Vector3d(0.1, -0.07, 0.7);
      start.thetau_deg = Eigen::Vector3d(10, -10, 50);
    }
    template <typename V>
    void Describe(V& v) {
      v("mount", mount, "what carries the camera: the free camera (mono or stereo) or the eye-in-hand arm "
                        "(stereo); free | arm, arm with camera stereo");
      v("side_m", side_m, "the poster's side, m (the dots lie on it); [0.05, 2], at least the dots' extent");
      dots_task::DotsParams::Describe(v);
      v("lighting", lighting);
    }
    void Validate() const {
      dots_task::DotsParams::Validate();
      Require(mount == "free" || camera == "stereo", "camera: the arm carries the stereo rig (mono is the free camera's)");
      Require(side_m >= std::sqrt(2.0) * target.side_m + 2 * target.radius_m,
              "side_m " + FormatNumber(side_m) + " is smaller than the dots' extent");
      lighting.Validate();
    }
  };
  static void LoopDefaults(LoopConfig* loop) { loop->timeout_s = 60; }
  static std::string GroupLabel(const Params& p) { return "mount=" + p.mount + " " + DotsScenarioTraits::GroupLabel(p); }
  static std::set<std::string> Labelled() {
    std::set<std::string> labelled = DotsScenarioTraits::Labelled();
    labelled.insert("mount");
    return labelled;
  }
  static Observables ObservablesOf(const Params& p) {
    Observables o = DotsScenarioTraits::ObservablesOf(p);
    o.planar_target = Scenes::kPlanar;
    return o;
  }

  TexturedScenario(const EpisodeConfig& config, const Params& params) : config_(config), params_(params) {}
  Next Initialize(ServoLoop& loop) override {
    const bool free = params_.mount == "free";
    const std::string scene = free ? Scenes::kFreeCamera : Scenes::kArm;
    World& world = loop.LoadScene(scene);
    const int poster = world.GeomId("poster");
    world.SetGeomPlacement(poster, world.GeomLocalPosition(poster),
                           Eigen::Vector3d(params_.side_m / 2, params_.side_m / 2, world.GeomSize(poster).z()));
    dots_task::Light(world, params_.lighting);
    if (free) return dots_task::RunFreeCamera(loop, config_, params_, &episode_);
    return dots_task::RunArm(loop, FindScene(scene).keyframe, config_, params_, &episode_);
  }
  void Judge(ServoLoop& loop) override { dots_task::Judge(loop, episode_); }

 private:
  const EpisodeConfig& config_;
  Params params_;
  dots_task::DotsEpisode episode_;
};

}  // namespace servobench
