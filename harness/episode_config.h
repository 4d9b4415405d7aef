#pragma once
// What configures an episode, as data: the loop's settings and perturbations
// (LoopConfig, "episode" in specs and records) and the episode itself (EpisodeConfig).
// Low in harness/: scenarios, the loop and the perturbations read these; reading one
// from JSON against the registries, and running it, is episode.h's.

#include <cstdint>
#include <string>
#include <vector>

#include "config/flag_alias.h"
#include "config/json_archive.h"
#include "controllers/registry.h"
#include "harness/image_perturbation.h"

namespace servobench {

/// What corrupts the measurements and the loop ("episode.perturbation"; a sweep axis of
/// its own, "perturbation"). Every draw is seeded by the episode's seed, in streams of
/// its own (noise and dropout), so one perturbation never moves another's draws.
/// The perturbations of the rendered images themselves ("image") are registered, one file
/// each (harness/image_perturbation.h): the loop applies them to every image a servo
/// cycle renders, before any perception or law sees it, in the imaging chain's order.
struct PerturbationConfig {
  double pixel_noise_px = 0;     // σ of zero-mean Gaussian noise on every measured image
                                 // point, per coordinate (before stereo: estimates see it)
  double angle_step_deg = 0;     // measured line angles quantised to this step (0: none;
                                 // Cervera et al.'s vision boards reported "±1°")
  int latency_cycles = 0;        // the command carried out at cycle k was computed from
                                 // the image of cycle k − latency (zero command before)
  double dropout = 0;            // probability that a cycle's frame is lost (never the first)
  std::string on_dropout = "hold";   // a lost frame: "hold" the last command, or "stop"
  ImagePerturbationConfig image;     // of the rendered images (rendered perception only;
                                     // harness/image_perturbations/, one file each)

  template <typename V>
  void Describe(V& v) {
    v("pixel_noise_px", pixel_noise_px, "σ of Gaussian noise on every measured image point, px per coordinate; [0, 20]");
    v("angle_step_deg", angle_step_deg, "measured angles quantised to this step, deg, 0: none; 0 or [0.01, 45]");
    v("latency_cycles", latency_cycles, "the command carried out was computed this many cycles ago; [0, 100]");
    v("dropout", dropout, "probability that a cycle's frame is lost (never the first); [0, 1)");
    v("on_dropout", on_dropout, "a lost frame: hold the last command, or stop; hold | stop");
    v("image", image);
  }
  /// Whether the episode's seed draws anything here (noise, dropout, image noise, erasing).
  bool DrawsFromSeed() const { return pixel_noise_px > 0 || dropout > 0 || image.DrawsFromSeed(); }
};

/// What the one loop needs of every episode ("episode" in specs and records).
struct LoopConfig {
  double control_rate_hz = 30;     // rounded to whole physics steps
  double timeout_s = 180;          // simulated
  // twist laws converge when every pixel error is below converged_px and every angle
  // error below converged_deg for converged_cycles cycles; TCP-increment laws when their
  // own η test holds for converged_cycles cycles
  double converged_px = 0.5;
  double converged_deg = 0.5;
  int converged_cycles = 5;
  double diverged_factor = 3;      // error above factor × the initial one (k > 10)
  int joint_limit_cycles = 15;     // cycles pinned by the joint-range guard
  int max_cycles_per_phase = 0;    // 0: no limit but the timeout
  int width = 320, height = 240;   // of the rendered images
  int multisamples = 0;            // MSAA of the renderer
  // "rendered": images through EGL and perception on them. "ideal" (where the scenario
  // has it): no rendering, features projected from the true geometry — fast, and the
  // ground truth against which perception is judged
  std::string perception = "rendered";
  PerturbationConfig perturbation;

  template <typename V>
  void Describe(V& v) {
    v("control_rate_hz", control_rate_hz, "control rate, Hz, rounded to whole physics steps; [1, 500]");
    v("timeout_s", timeout_s, "simulated seconds before the episode times out; (0, 3600]");
    v("converged_px", converged_px, "twist laws: every pixel error below this, px; (0, 100]");
    v("converged_deg", converged_deg, "twist laws: every angle error below this, deg; (0, 90]");
    v("converged_cycles", converged_cycles, "cycles the goal test must hold; [1, 1000]");
    v("diverged_factor", diverged_factor, "diverged: error above this x the initial one (after 10 cycles); (1, 1000]");
    v("joint_limit_cycles", joint_limit_cycles, "cycles pinned by the joint-range guard that end it; [1, 100000]");
    v("max_cycles_per_phase", max_cycles_per_phase, "cycles a phase may run, 0: no limit but the timeout; [0, 100000]");
    v("width", width, "rendered image width, px; [32, 4096]");
    v("height", height, "rendered image height, px; [32, 4096]");
    v("multisamples", multisamples, "MSAA samples of the renderer; [0, 16]");
    v("perception", perception, "rendered: EGL images and perception on them; ideal: projected geometry; rendered | ideal");
    v("perturbation", perturbation);
  }
};

/// An episode, complete: made only by EpisodeConfigFromJson (or DefaultEpisodeConfig),
/// which resolves the law's and the scenario's parameters against their descriptions.
struct EpisodeConfig {
  std::string scenario = "pliers";
  ControllerConfig controller;   // a twist law or a TCP-increment law, as the scenario takes
  uint64_t seed = 1;             // calibration noise (the start has a seed of its own)
  LoopConfig episode;
  Json scenario_params = Json::object();   // the scenario's Params, every field given

  /// The fields every episode has. controller and scenario_params are the law's and the
  /// scenario's own descriptions, found by name (EpisodeConfigFromJson resolves them;
  /// `servobench describe NAME` lists them).
  template <typename V>
  void Describe(V& v) {
    v("scenario", scenario, "the scenario, by name (servobench describe lists them)");
    v("seed", seed, "seed of the calibration noise and the perturbations; [0, inf)");
    v("episode", episode);
  }
};

/// The flags of every episode (`run`): --seed and the loop's settings and perturbations,
/// each an alias for its path (config/flag_alias.h).
std::vector<FlagAlias> EpisodeFlags();

}  // namespace servobench
