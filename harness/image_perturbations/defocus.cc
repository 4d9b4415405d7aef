// Defocus: a Gaussian blur of the whole image (perception/image_corruption.h's DefocusBlur).

#include "harness/image_perturbation.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

class Defocus : public ImageEffect {
 public:
  struct Params {
    double defocus_sigma_px = 0;
    template <typename V>
    void Describe(V& v) {
      v("defocus_sigma_px", defocus_sigma_px, "σ of a Gaussian defocus blur, px; [0, 20]");
    }
  };
  static bool Active(const Params& p) { return p.defocus_sigma_px > 0; }

  Defocus(const Params& p, uint64_t /*seed*/) : sigma_px_(p.defocus_sigma_px) {}
  void Apply(cv::Mat* bgr, const ImageContext&) override { DefocusBlur(bgr, sigma_px_); }

 private:
  double sigma_px_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(
    ImagePerturbationEntryFor<Defocus>("defocus", "a Gaussian defocus blur", ImageStage::kOptics));

}  // namespace
}  // namespace servobench
