// Sensor noise: Gaussian read noise and Poisson shot noise in digital numbers
// (perception/image_corruption.h's AddSensorNoise), from the episode's seed in a stream
// of its own.

#include "harness/image_perturbation.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

class SensorNoise : public ImageEffect {
 public:
  struct Params {
    double read_noise_dn = 0;
    double shot_noise_gain = 0;
    template <typename V>
    void Describe(V& v) {
      v("read_noise_dn", read_noise_dn, "σ of Gaussian read noise on every pixel value, DN; [0, 50]");
      v("shot_noise_gain", shot_noise_gain, "Poisson shot noise: DN per photo-electron, variance gain x mean (0: none); "
                                            "0 or [0.001, 10]");
    }
  };
  static bool Active(const Params& p) { return p.read_noise_dn > 0 || p.shot_noise_gain > 0; }
  static bool DrawsFromSeed(const Params&) { return true; }

  SensorNoise(const Params& p, uint64_t seed) : params_(p), rng_(EpisodeStream(seed, "shot")) {}
  void Apply(cv::Mat* bgr, const ImageContext&) override {
    AddSensorNoise(bgr, params_.read_noise_dn, params_.shot_noise_gain, rng_);
  }

 private:
  Params params_;
  std::mt19937_64 rng_;
};

[[maybe_unused]] const bool kRegistered = ImagePerturbations().Register(ImagePerturbationEntryFor<SensorNoise>(
    "sensor_noise", "Gaussian read noise and Poisson shot noise on every pixel value", ImageStage::kSensor));

}  // namespace
}  // namespace servobench
