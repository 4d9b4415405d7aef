// A test-only image perturbation in one file, registering itself as every image
// perturbation does (harness/image_perturbation.h), with no other edit:
// declared_perturbation_test.cc checks that it reaches describe, specs (its range refused
// by path), records, episode ids, group keys and summaries, that ideal perception refuses
// it, and that the loop applies it to the images a law sees.

#include <atomic>

#include "harness/image_perturbation.h"

namespace servobench {

/// How many images the test vignette has darkened in this process.
std::atomic<int>& TestVignetteApplied() {
  static std::atomic<int> applied{0};
  return applied;
}

namespace {

// a lens vignette: every value times 1 − strength·(r / r_corner)², r from the image centre
class TestVignette : public ImageEffect {
 public:
  struct Params {
    double test_vignette_strength = 0;
    template <typename V>
    void Describe(V& v) {
      v("test_vignette_strength", test_vignette_strength, "the corners' darkening, 0: none, 1: black; [0, 1]");
    }
  };
  static bool Active(const Params& p) { return p.test_vignette_strength > 0; }

  TestVignette(const Params& p, uint64_t /*seed*/) : strength_(p.test_vignette_strength) {}
  void Apply(cv::Mat* bgr, const ImageContext&) override {
    const double cu = (bgr->cols - 1) / 2.0, cv = (bgr->rows - 1) / 2.0, corner_sq = cu * cu + cv * cv;
    for (int r = 0; r < bgr->rows; ++r) {
      for (int c = 0; c < bgr->cols; ++c) {
        const double factor = 1 - strength_ * ((c - cu) * (c - cu) + (r - cv) * (r - cv)) / corner_sq;
        cv::Vec3b& px = bgr->at<cv::Vec3b>(r, c);
        for (int k = 0; k < 3; ++k) px[k] = cv::saturate_cast<uchar>(px[k] * factor);
      }
    }
    ++TestVignetteApplied();
  }

 private:
  double strength_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(ImagePerturbationEntryFor<TestVignette>(
    "test_vignette", "darker corners (tests/bench/vignette_perturbation.cc)", ImageStage::kOptics));

}  // namespace
}  // namespace servobench
