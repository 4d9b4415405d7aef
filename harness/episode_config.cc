#include "harness/episode_config.h"

#include <string>

#include "config/json_archive.h"

namespace servobench {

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
