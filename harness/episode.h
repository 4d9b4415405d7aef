#pragma once
// One servoing episode of any scenario: its configuration, what it records, and
// RunEpisode. The scenario (scenario.h, one file each under harness/scenarios/) sets the
// episode up and says what each servo phase observes and commands; the one servo loop
// (servo_loop.h) runs every phase: render → perceive → control → command → physics at the
// control rate, until the law's goal is reached, it times out, loses its features, hits a
// joint limit or diverges.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "config/flag_alias.h"
#include "config/json_archive.h"
#include "controllers/registry.h"
#include "geometry/calibration.h"
#include "geometry/projection.h"
#include "geometry/spatial.h"
#include "perception/blobs.h"

namespace servobench {

class Renderer;

/// What corrupts the measurements and the loop ("episode.perturbation"; a sweep axis of
/// its own, "perturbation"). Every draw is seeded by the episode's seed, in streams of
/// its own (noise and dropout), so one perturbation never moves another's draws.
struct PerturbationConfig {
  double pixel_noise_px = 0;     // σ of zero-mean Gaussian noise on every measured image
                                 // point, per coordinate (before stereo: estimates see it)
  double angle_step_deg = 0;     // measured line angles quantised to this step (0: none;
                                 // Cervera et al.'s vision boards reported "±1°")
  int latency_cycles = 0;        // the command carried out at cycle k was computed from
                                 // the image of cycle k − latency (zero command before)
  double dropout = 0;            // probability that a cycle's frame is lost (never the first)
  std::string on_dropout = "hold";   // a lost frame: "hold" the last command, or "stop"

  template <typename V>
  void Describe(V& v) {
    v("pixel_noise_px", pixel_noise_px, "σ of Gaussian noise on every measured image point, px per coordinate; [0, 20]");
    v("angle_step_deg", angle_step_deg, "measured angles quantised to this step, deg; 0 (none) or [0.01, 45]");
    v("latency_cycles", latency_cycles, "the command carried out was computed this many cycles ago; [0, 100]");
    v("dropout", dropout, "probability that a cycle's frame is lost (never the first); [0, 1)");
    v("on_dropout", on_dropout, "a lost frame: hold the last command | stop");
  }
  void Validate() const;   // throws ConfigError naming the field
  /// Whether the episode's seed draws anything here (noise or dropout).
  bool DrawsFromSeed() const { return pixel_noise_px > 0 || dropout > 0; }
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
    v("perception", perception, "rendered (EGL images, perception on them) | ideal (projected geometry)");
    v("perturbation", perturbation);
  }
  void Validate() const;   // throws ConfigError naming the field
};

/// An episode, complete: made only by EpisodeConfigFromJson (or DefaultEpisodeConfig),
/// which resolves the law's and the scenario's parameters against their descriptions.
struct EpisodeConfig {
  std::string scenario = "pliers";
  ControllerConfig controller;   // a twist law or a TCP-increment law, as the scenario takes
  uint64_t seed = 1;             // calibration noise (the start has a seed of its own)
  LoopConfig episode;
  Json scenario_params = Json::object();   // the scenario's Params, every field given
};

/// The flags of every episode (`run`): --seed and the loop's settings and perturbations,
/// each an alias for its path (config/flag_alias.h).
std::vector<FlagAlias> EpisodeFlags();

/// Reads an episode configuration in the form records carry it ({scenario, controller:
/// {name, ...parameters}, seed, episode: {...}, scenario_params: {...}}); missing
/// fields take the scenario's and the law's defaults. Throws ConfigError with the JSON
/// path of the first problem.
EpisodeConfig EpisodeConfigFromJson(const Json& j, const std::string& path = "$");
/// The resolved configuration, every field written: the episode's identity.
Json EpisodeConfigToJson(const EpisodeConfig& config);
/// A scenario at its defaults with a law (empty: the scenario's default law).
EpisodeConfig DefaultEpisodeConfig(const std::string& scenario, const std::string& controller = "");

/// The summary group of an episode: the law with its non-default parameters, then what
/// the scenario groups by ("blob2d gains=0.1 calibration=coarse").
std::string GroupKey(const EpisodeConfig& config);

struct StageTimes {
  double render_ms = 0, perception_ms = 0, control_ms = 0, physics_ms = 0;
  double raw_render_ms = 0;   // of render_ms, MuJoCo's own scene update, draw and readback
  double cycle_ms = 0;        // the whole cycle: the stages and the loop's bookkeeping
};

/// One control cycle. Image features and their errors are pixels, except angles, which
/// are degrees (line angles wrapped to ±90°); `error` is the law's own s − s*.
struct CycleRecord {
  int k = 0;
  double t_s = 0;
  std::string phase;                // which servo of a multi-phase scenario (empty: one)
  Eigen::VectorXd image_features;
  Eigen::VectorXd image_error;      // against the goal images
  Eigen::VectorXd error;            // the law's own error
  Vector6d twist_E = Vector6d::Zero();   // twist laws: the commanded (v, ω)
  Eigen::VectorXd tcp_step;         // TCP-increment laws: the increment C
  Eigen::Vector3d p_WE = Eigen::Vector3d::Zero();   // tool position when observed
  Eigen::Vector3d r_WE = Eigen::Vector3d::Zero();   // tool orientation (rotation vector)
  int rank = 0;                     // of the law's L or J
  double condition = 0;
  double speed_scale = 1;
  bool limit_guard = false;
  bool dropped = false;             // the frame was lost: features are the last seen
  StageTimes times;
};

struct EpisodeMetrics {
  bool converged = false;
  // converged | timeout | features_lost | joint_limit | diverged | unreachable | error,
  // and the scenarios' own (head: calibration_failed, wrong_hole, insertion_failed)
  std::string reason;
  std::string reason_detail;
  int iterations = 0;
  double sim_time_s = 0;
  StageTimes mean_times;            // per cycle
  double wall_time_s = 0;
  // what was measured, by name: the loop's (feature errors, path length, peaks, rank,
  // condition) and those a scenario shares with others (final pose errors, image
  // straightness). A metric nobody measured is absent.
  std::map<std::string, double> values;
  // what only one scenario measures (axis angles, the chosen hole, insertion depth …)
  std::map<std::string, double> task;
  std::map<std::string, std::string> task_labels;
};

/// The episode's outcome as records hold it ("metrics": converged, reason, reason_detail,
/// iterations, sim_time_s, each measured value, and task: the scenario's own and its
/// labels; non-finite numbers as null): the same for the same configuration, on any worker.
Json MetricsToJson(const EpisodeMetrics& metrics);

struct EpisodeRecord {
  EpisodeMetrics metrics;
  std::vector<CycleRecord> trace;
  // scenario-specific parts of the record (desired features, calibrations, the start
  // as drawn, projection matrices): written under these names as they are
  Json details = Json::object();
};

/// What a video recorder is shown each cycle: both views with current and desired blobs.
struct FrameView {
  const cv::Mat* left;
  const cv::Mat* right;
  const std::vector<Blob>* blobs[2];   // current, labelled (may be empty)
  const std::vector<Blob>* desired[2];
  int k;
  // measured points and their goals per camera (drawn as circles, crosses)
  std::vector<Eigen::Vector2d> points[2], goals[2];
};
using FrameSink = std::function<void(const FrameView&)>;

/// Runs one episode. Throws ConfigError for a renderer that does not fit the
/// configuration and EnvironmentError for a missing model; every failure of the episode
/// itself ends it with a reason instead. renderer may be null with ideal perception; the
/// sink sees frames only with rendered perception.
EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer* renderer,
                         const FrameSink& sink = {});
inline EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer& renderer,
                                const FrameSink& sink = {}) {
  return RunEpisode(config, &renderer, sink);
}

/// The registered scenarios' names.
std::vector<std::string> ScenarioNames();

}  // namespace servobench
