#include "harness/episode_config.h"

#include <string>

#include "config/json_archive.h"

namespace servobench {

void LoopConfig::Validate() const {
  Require(control_rate_hz >= 1 && control_rate_hz <= 500,
          "control_rate_hz " + std::to_string(control_rate_hz) + " is out of range [1, 500]");
  Require(timeout_s > 0 && timeout_s <= 3600, "timeout_s " + std::to_string(timeout_s) + " is out of range (0, 3600]");
  Require(converged_px > 0 && converged_px <= 100, "converged_px " + std::to_string(converged_px) + " is out of range (0, 100]");
  Require(converged_deg > 0 && converged_deg <= 90, "converged_deg " + std::to_string(converged_deg) + " is out of range (0, 90]");
  Require(converged_cycles >= 1 && converged_cycles <= 1000, "converged_cycles is out of range [1, 1000]");
  Require(diverged_factor > 1 && diverged_factor <= 1000, "diverged_factor must be in (1, 1000]");
  Require(joint_limit_cycles >= 1 && joint_limit_cycles <= 100000, "joint_limit_cycles is out of range [1, 100000]");
  Require(max_cycles_per_phase >= 0 && max_cycles_per_phase <= 100000,
          "max_cycles_per_phase is out of range [0, 100000] (0: no limit)");
  Require(width >= 32 && width <= 4096 && height >= 32 && height <= 4096,
          "image size " + std::to_string(width) + "x" + std::to_string(height) + " is out of range (32..4096)");
  Require(multisamples >= 0 && multisamples <= 16,
          "multisamples " + std::to_string(multisamples) + " is out of range [0, 16]");
  Require(perception == "rendered" || perception == "ideal",
          "unknown perception '" + perception + "' (known: rendered, ideal)");
  perturbation.Validate();
}

void ImagePerturbationConfig::Validate() const {
  auto in = [](double x, double lo, double hi) { return x >= lo && x <= hi; };
  const std::string at = "perturbation.image.";
  Require(in(read_noise_dn, 0, 50), at + "read_noise_dn " + FormatNumber(read_noise_dn) + " is out of range [0, 50]");
  Require(shot_noise_gain == 0 || in(shot_noise_gain, 0.001, 10),
          at + "shot_noise_gain " + FormatNumber(shot_noise_gain) + " is out of range: 0 (none) or [0.001, 10]");
  Require(in(defocus_sigma_px, 0, 20), at + "defocus_sigma_px " + FormatNumber(defocus_sigma_px) + " is out of range [0, 20]");
  Require(in(motion_blur_exposure_s, 0, 0.5),
          at + "motion_blur_exposure_s " + FormatNumber(motion_blur_exposure_s) + " is out of range [0, 0.5]");
  Require(in(exposure_gain, 0.05, 20), at + "exposure_gain " + FormatNumber(exposure_gain) + " is out of range [0.05, 20]");
  Require(in(light_change_at_s, 0, 3600),
          at + "light_change_at_s " + FormatNumber(light_change_at_s) + " is out of range [0, 3600]");
  Require(in(light_change_factor, 0, 10),
          at + "light_change_factor " + FormatNumber(light_change_factor) + " is out of range [0, 10]");
  Require(erase_count >= 0 && erase_count <= 100, at + "erase_count " + std::to_string(erase_count) + " is out of range [0, 100]");
  Require(erase_size_px >= 1 && erase_size_px <= 4096,
          at + "erase_size_px " + std::to_string(erase_size_px) + " is out of range [1, 4096]");
  Require(jpeg_quality == 0 || (jpeg_quality >= 1 && jpeg_quality <= 100),
          at + "jpeg_quality " + std::to_string(jpeg_quality) + " is out of range: 0 (none) or [1, 100]");
}

void PerturbationConfig::Validate() const {
  Require(pixel_noise_px >= 0 && pixel_noise_px <= 20,
          "perturbation.pixel_noise_px " + std::to_string(pixel_noise_px) + " is out of range [0, 20]");
  Require(angle_step_deg == 0 || (angle_step_deg >= 0.01 && angle_step_deg <= 45),
          "perturbation.angle_step_deg " + std::to_string(angle_step_deg) + " is out of range: 0 (none) or [0.01, 45]");
  Require(latency_cycles >= 0 && latency_cycles <= 100, "perturbation.latency_cycles is out of range [0, 100]");
  Require(dropout >= 0 && dropout < 1, "perturbation.dropout " + std::to_string(dropout) + " is out of range [0, 1)");
  Require(on_dropout == "hold" || on_dropout == "stop",
          "unknown perturbation.on_dropout '" + on_dropout + "' (known: hold, stop)");
  image.Validate();
}

std::vector<FlagAlias> EpisodeFlags() {
  return {PathFlag("--seed", "seed", "seed of the calibration noise and the perturbations (default 1)"),
          PathFlag("--rate", "episode.control_rate_hz", "control rate in Hz, rounded to whole physics steps (default 30)"),
          PathFlag("--timeout", "episode.timeout_s", "simulated seconds before giving up (default: the scenario's)"),
          PathFlag("--width", "episode.width", "image width (default: the scenario's)"),
          PathFlag("--height", "episode.height", "image height (default: the scenario's)"),
          PathFlag("--multisamples", "episode.multisamples", "MSAA samples (default: the scenario's)"),
          PathFlag("--perception", "episode.perception",
                   "rendered (default): EGL images and perception on them | ideal: projected geometry"),
          PathFlag("--pixel-noise", "episode.perturbation.pixel_noise_px",
                   "σ of Gaussian noise on measured image points (px)"),
          PathFlag("--angle-step", "episode.perturbation.angle_step_deg", "quantise measured line angles to this step (deg)"),
          PathFlag("--latency", "episode.perturbation.latency_cycles", "carry out the command of the image this many cycles old"),
          PathFlag("--dropout", "episode.perturbation.dropout", "probability that a frame is lost"),
          PathFlag("--on-dropout", "episode.perturbation.on_dropout", "a lost frame: hold (default) the last command | stop")};
}

}  // namespace servobench
