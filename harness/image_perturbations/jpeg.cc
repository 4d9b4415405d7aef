// JPEG compression on the way to the law: a round trip through OpenCV's encoder at a
// quality (perception/image_corruption.h's JpegRoundTrip).

#include "harness/image_perturbation.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

class Jpeg : public ImageEffect {
 public:
  struct Params {
    int jpeg_quality = 0;
    template <typename V>
    void Describe(V& v) {
      v("jpeg_quality", jpeg_quality, "JPEG compression at this quality (0: none); 0 or [1, 100]");
    }
  };
  static bool Active(const Params& p) { return p.jpeg_quality > 0; }

  Jpeg(const Params& p, uint64_t /*seed*/) : quality_(p.jpeg_quality) {}
  void Apply(cv::Mat* bgr, const ImageContext&) override { JpegRoundTrip(bgr, quality_); }

 private:
  int quality_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(
    ImagePerturbationEntryFor<Jpeg>("jpeg", "a JPEG round trip at a quality", ImageStage::kEncoding));

}  // namespace
}  // namespace servobench
