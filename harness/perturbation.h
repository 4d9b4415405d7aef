#pragma once
// The measurement perturbations of PerturbationConfig (episode.h), drawn from the
// episode's seed: noise on image points, quantised line angles, lost frames. The loop's
// latency and dropout policy live in ServoLoop::Run; this draws and corrupts.

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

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

/// The image perturbations of ImagePerturbationConfig on one rendered image, drawn from
/// the episode's seed, a stream for the sensor noise and one for the erasing (so that one
/// never shifts the other, nor the feature perturbations). The light change acts on the
/// scene (ServoLoop); the rest here, in the order the config lists.
class ImagePerturbation {
 public:
  ImagePerturbation(const ImagePerturbationConfig& config, uint64_t seed);
  const ImagePerturbationConfig& config() const { return config_; }
  /// Perturbs a BGR image; motion_px is the image's motion during the exposure (the
  /// principal point's, from the camera's velocity), used when motion blur is on.
  void Apply(cv::Mat* bgr, const Eigen::Vector2d& motion_px);

 private:
  ImagePerturbationConfig config_;
  std::mt19937_64 noise_rng_, erase_rng_;
};

}  // namespace servobench
