// clutter: the poster with the dots (smaller, 0.25 m) among textured boxes and a cylinder
// of several heights, a distractor poster, on a textured gravel floor
// (models/scenes/clutter/), below the free camera or the eye-in-hand arm: what a camera
// sees is not one plane (a homography refused: feature_ibvs takes the fundamental matrix),
// the depth prior is wrong off the poster, and matches may land on the distractor
// (textured_scenario.h).

#include "harness/scenarios/textured_scenario.h"

namespace servobench {
namespace {

struct ClutterScenes {
  static constexpr const char* kFreeCamera = "clutter_free_camera";
  static constexpr const char* kArm = "clutter_arm";
  static constexpr bool kPlanar = false;   // boxes and a cylinder stand on the floor
  static constexpr double kPosterSide_m = 0.25;
};

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<TexturedScenario<ClutterScenes>>(
    "clutter", "the dots' poster among textured objects at several depths and a distractor on a textured floor, "
               "below the free camera or the eye-in-hand arm: the image-based laws' non-planar task"));

}  // namespace
}  // namespace servobench
