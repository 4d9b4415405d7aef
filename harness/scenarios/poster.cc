// poster: the dots on a textured poster on a black floor (models/scenes/poster/), below
// the free camera or the eye-in-hand arm: the image-based laws' planar task
// (textured_scenario.h).

#include "harness/scenarios/textured_scenario.h"

namespace servobench {
namespace {

struct PosterScenes {
  static constexpr const char* kFreeCamera = "poster_free_camera";
  static constexpr const char* kArm = "poster_arm";
  static constexpr bool kPlanar = true;   // all a camera sees is the floor's plane
  static constexpr double kPosterSide_m = 0.4;
};

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<TexturedScenario<PosterScenes>>(
    "poster", "a textured poster under the four dots, below the free camera or the eye-in-hand arm: "
              "the image-based laws' planar task"));

}  // namespace
}  // namespace servobench
