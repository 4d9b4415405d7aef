#include "harness/perturbation.h"

#include <cmath>

#include "config/json_archive.h"
#include "geometry/spatial.h"
#include "perception/image_corruption.h"

namespace servobench {
namespace {

std::mt19937_64 Stream(uint64_t seed, uint32_t salt) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), salt};
  return std::mt19937_64(seq);
}

}  // namespace

FeaturePerturbation::FeaturePerturbation(const PerturbationConfig& config, uint64_t seed)
    : config_(config), noise_rng_(Stream(seed, 0x6e6f6973u)), dropout_rng_(Stream(seed, 0x64726f70u)) {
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

ImagePerturbation::ImagePerturbation(const ImagePerturbationConfig& config, uint64_t seed)
    : config_(config), noise_rng_(Stream(seed, 0x73686f74u)), erase_rng_(Stream(seed, 0x65726173u)) {
  ValidateConfig(config_);
}

void ImagePerturbation::Apply(cv::Mat* bgr, const Eigen::Vector2d& motion_px) {
  const ImagePerturbationConfig& c = config_;
  if (c.motion_blur_exposure_s > 0) MotionBlur(bgr, motion_px);
  if (c.defocus_sigma_px > 0) DefocusBlur(bgr, c.defocus_sigma_px);
  if (c.exposure_gain != 1) ScaleExposure(bgr, c.exposure_gain);
  if (c.read_noise_dn > 0 || c.shot_noise_gain > 0) AddSensorNoise(bgr, c.read_noise_dn, c.shot_noise_gain, noise_rng_);
  if (c.erase_count > 0) EraseRandomPatches(bgr, c.erase_count, c.erase_size_px, erase_rng_);
  if (c.jpeg_quality > 0) JpegRoundTrip(bgr, c.jpeg_quality);
}

}  // namespace servobench
