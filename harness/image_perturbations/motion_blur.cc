// Motion blur from the camera's own motion: a line blur by the principal point's image
// motion over the exposure, from the camera's last commanded twist and the depth on its
// axis (perception/image_corruption.h's MotionBlur).

#include "harness/image_perturbation.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

class MotionBlurEffect : public ImageEffect {
 public:
  struct Params {
    double motion_blur_exposure_s = 0;
    template <typename V>
    void Describe(V& v) {
      v("motion_blur_exposure_s", motion_blur_exposure_s,
        "motion blur over this exposure from the camera's own velocity, s (0: none); [0, 0.5]");
    }
  };
  static bool Active(const Params& p) { return p.motion_blur_exposure_s > 0; }

  MotionBlurEffect(const Params& p, uint64_t /*seed*/) : exposure_s_(p.motion_blur_exposure_s) {}
  void Apply(cv::Mat* bgr, const ImageContext& context) override { MotionBlur(bgr, context.motion_px(exposure_s_)); }

 private:
  double exposure_s_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(ImagePerturbationEntryFor<MotionBlurEffect>(
    "motion_blur", "a line blur along the image motion the camera's velocity makes over an exposure",
    ImageStage::kMotion));

}  // namespace
}  // namespace servobench
