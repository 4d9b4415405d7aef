// An exposure or gain change: every pixel value times a factor, saturated
// (perception/image_corruption.h's ScaleExposure).

#include "harness/image_perturbation.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

class ExposureGain : public ImageEffect {
 public:
  struct Params {
    double exposure_gain = 1;
    template <typename V>
    void Describe(V& v) {
      v("exposure_gain", exposure_gain, "every pixel value times this (an exposure or gain change), saturated; [0.05, 20]");
    }
  };
  static bool Active(const Params& p) { return p.exposure_gain != 1; }

  ExposureGain(const Params& p, uint64_t /*seed*/) : gain_(p.exposure_gain) {}
  void Apply(cv::Mat* bgr, const ImageContext&) override { ScaleExposure(bgr, gain_); }

 private:
  double gain_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(ImagePerturbationEntryFor<ExposureGain>(
    "exposure_gain", "every pixel value scaled (an exposure or gain change)", ImageStage::kExposure));

}  // namespace
}  // namespace servobench
