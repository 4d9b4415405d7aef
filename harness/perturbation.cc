#include "harness/perturbation.h"

#include <cmath>

#include "config/json_archive.h"
#include "geometry/spatial.h"

namespace servobench {

FeaturePerturbation::FeaturePerturbation(const PerturbationConfig& config, uint64_t seed)
    : config_(config), noise_rng_(EpisodeStream(seed, "nois")), dropout_rng_(EpisodeStream(seed, "drop")) {
  ValidateConfig(config_);
}

double FeaturePerturbation::PixelNoise() {
  return config_.pixel_noise_px > 0 ? config_.pixel_noise_px * noise_(noise_rng_) : 0.0;
}

void FeaturePerturbation::PerturbPoint(Eigen::Vector2d* uv) {
  uv->x() += PixelNoise();
  uv->y() += PixelNoise();
}

double FeaturePerturbation::QuantiseLineAngle(double rad) const {
  if (config_.angle_step_deg <= 0) return rad;
  const double step = config_.angle_step_deg * M_PI / 180;
  return WrapLineAngle(std::round(rad / step) * step);
}

double FeaturePerturbation::QuantiseDegrees(double deg) const {
  return config_.angle_step_deg > 0 ? std::round(deg / config_.angle_step_deg) * config_.angle_step_deg : deg;
}

void FeaturePerturbation::PerturbBlobs(std::vector<Blob>* blobs) {
  for (Blob& b : *blobs) {
    PerturbPoint(&b.centroid);
    if (config_.angle_step_deg > 0) {
      b.theta = QuantiseLineAngle(b.theta);
      b.axis_angle = WrapLineAngle(b.theta + M_PI / 2);   // the axis stays the line's
    }
  }
}

bool FeaturePerturbation::DropFrame() {
  return config_.dropout > 0 && uniform_(dropout_rng_) < config_.dropout;
}

}  // namespace servobench
