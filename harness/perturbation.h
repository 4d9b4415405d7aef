#pragma once
// The measurement perturbations of PerturbationConfig (episode.h), drawn from the
// episode's seed: noise on image points, quantised line angles, lost frames. The loop's
// latency and dropout policy live in ServoLoop; this draws and corrupts. The images'
// perturbations are registered, one file each (image_perturbation.h).

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "harness/episode_config.h"
#include "perception/blobs.h"

namespace servobench {

class FeaturePerturbation {
 public:
  FeaturePerturbation(const PerturbationConfig& config, uint64_t seed);
  const PerturbationConfig& config() const { return config_; }

  /// One draw of the image noise (px): σ times a standard normal, 0 without noise.
  double PixelNoise();
  /// Noise on an image point (px).
  void PerturbPoint(Eigen::Vector2d* uv);
  /// A line angle (rad) quantised to the configured step, wrapped to (−π/2, π/2].
  double QuantiseLineAngle(double rad) const;
  /// An angle in degrees on the configured steps, not wrapped (unchanged without a step).
  double QuantiseDegrees(double deg) const;
  /// Both, on every blob of one image: centroid, line angle and axis angle.
  void PerturbBlobs(std::vector<Blob>* blobs);
  /// Whether this cycle's frame is lost.
  bool DropFrame();

 private:
  PerturbationConfig config_;
  std::mt19937_64 noise_rng_, dropout_rng_;   // separate streams: one never shifts the other
  std::normal_distribution<double> noise_{0, 1};
  std::uniform_real_distribution<double> uniform_{0, 1};
};

}  // namespace servobench
