// A change of the scene's lighting part-way through an episode (a cloud, a lamp switched
// on): from light_change_at_s on, every light's intensities times light_change_factor.
// It acts on the scene before it renders, so it changes the desired image of no later
// phase alone but everything a camera sees from then on.

#include "harness/image_perturbation.h"
#include "harness/world.h"

namespace servobench {
namespace {

class LightChange : public ImageEffect {
 public:
  struct Params {
    double light_change_at_s = 0;
    double light_change_factor = 1;
    template <typename V>
    void Describe(V& v) {
      v("light_change_at_s", light_change_at_s, "simulated time at which the lights change by light_change_factor, s; [0, 3600]");
      v("light_change_factor", light_change_factor, "the lights' intensities times this from light_change_at_s (1: none); [0, 10]");
    }
  };
  static bool Active(const Params& p) { return p.light_change_factor != 1; }

  LightChange(const Params& p, uint64_t /*seed*/) : params_(p) {}
  void BeforeRender(double t_s, World& world) override {
    if (changed_ || t_s < params_.light_change_at_s) return;
    world.ScaleLighting(params_.light_change_factor);   // once, from then on
    changed_ = true;
  }

 private:
  Params params_;
  bool changed_ = false;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(ImagePerturbationEntryFor<LightChange>(
    "light_change", "every light's intensities scaled from a simulated time on", ImageStage::kScene));

}  // namespace
}  // namespace servobench
