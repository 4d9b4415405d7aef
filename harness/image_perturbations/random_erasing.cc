// Random erasing (Zhong et al., AAAI 2020): square patches of one random colour each,
// placed anew on every image (perception/image_corruption.h's EraseRandomPatches), from
// the episode's seed in a stream of its own.

#include "harness/image_perturbation.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

class RandomErasing : public ImageEffect {
 public:
  struct Params {
    int erase_count = 0;
    int erase_size_px = 32;
    template <typename V>
    void Describe(V& v) {
      v("erase_count", erase_count, "random erasing: square patches of random colour per image; [0, 100]");
      v("erase_size_px", erase_size_px, "random erasing: each patch's side, px; [1, 4096]");
    }
  };
  static bool Active(const Params& p) { return p.erase_count > 0; }
  static bool DrawsFromSeed(const Params&) { return true; }

  RandomErasing(const Params& p, uint64_t seed) : params_(p), rng_(EpisodeStream(seed, "eras")) {}
  void Apply(cv::Mat* bgr, const ImageContext&) override {
    EraseRandomPatches(bgr, params_.erase_count, params_.erase_size_px, rng_);
  }

 private:
  Params params_;
  std::mt19937_64 rng_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(ImagePerturbationEntryFor<RandomErasing>(
    "random_erasing", "square patches of random colour at random places (Zhong et al. 2020)",
    ImageStage::kOcclusion));

}  // namespace
}  // namespace servobench
