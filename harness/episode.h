#pragma once
// One servoing episode: render → perceive → control → arm → physics, at the control rate
// over 2 ms physics, until it converges, times out, loses its features, hits a joint
// limit or diverges. Returns its metrics and a per-cycle trace.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "controllers/controller.h"
#include "harness/calibration.h"
#include "perception/blobs.h"

namespace servobench {

class Renderer;

/// Where the episode starts, relative to its goal: a rotation about an axis through the
/// target (so the target stays in view), then an offset of the end effector.
struct StartPoseConfig {
  double rotation_deg = 45;
  Eigen::Vector3d axis_T{0.2, -0.15, 1.0};      // rotation axis in the target frame T
  Eigen::Vector3d offset_E{0.02, -0.02, -0.05}; // then a translation in E (m)
  // sampled: angle uniform in rotation_deg ± rotation_spread_deg with a random sign, axis
  // (N(0, axis_tilt), N(0, axis_tilt), 1), offset uniform in ±offset_spread_m per axis
  bool sampled = false;
  uint64_t seed = 1;                            // of the sampled start
  double rotation_spread_deg = 5;
  double axis_tilt = 0.25;
  double offset_spread_m = 0.03;

  void Validate() const;   // throws std::invalid_argument naming the field
};

struct EpisodeConfig {
  std::string scenario = "pliers";
  ControllerConfig controller;                 // name, gains (per cycle), interaction;
                                               // its control_period_s is set by the episode
  std::string calibration = "coarse";          // the preset the noise came from (or "custom")
  CalibrationNoise calibration_noise = CalibrationPreset("coarse");
  uint64_t seed = 1;                           // calibration noise
  StartPoseConfig start;
  double goal_distance_m = 0.30;               // end effector to target centre at the goal
  double control_rate_hz = 30;                 // rounded to whole physics steps
  double timeout_s = 180;                      // simulated
  double converged_px = 0.5;                   // every pixel error below this …
  double converged_deg = 0.5;                  // … and every line angle error below this …
  int converged_cycles = 5;                    // … for this many consecutive cycles
  double diverged_factor = 3;                  // RMS pixel error above factor × initial
  int joint_limit_cycles = 15;                 // cycles pinned by the joint-range guard
  int width = 320, height = 240;
  BlobOptions blobs;
  double max_blob_jump_px = 40;
  // "rendered": images through EGL and blob perception on them. "ideal": no rendering;
  // each handle's blob is the projection of its top face's centre and axis through the
  // true cameras: fast, and the ground truth against which perception can be judged
  std::string perception = "rendered";

  void Validate() const;   // throws std::invalid_argument naming the field
};

struct StageTimes {
  double render_ms = 0, perception_ms = 0, control_ms = 0, physics_ms = 0;
};

struct CycleRecord {
  int k = 0;
  double t_s = 0;
  Eigen::VectorXd image_features;   // (u, v, θ) per camera and blob, as blob2d orders them
  Eigen::VectorXd image_error;      // their error against the goal images (θ wrapped)
  Eigen::VectorXd error;            // the controller's own error s − s*
  Vector6d twist_E;                 // commanded (v, ω)
  Eigen::Vector3d p_WE;             // end-effector position
  Eigen::Vector3d r_WE;             // end-effector orientation (rotation vector)
  int rank = 0;
  double condition = 0;
  double speed_scale = 1;
  bool limit_guard = false;
  StageTimes times;
};

struct EpisodeMetrics {
  bool converged = false;
  std::string reason;               // converged | timeout | features_lost | joint_limit | diverged | unreachable
  std::string reason_detail;
  int iterations = 0;
  double sim_time_s = 0;
  double initial_feature_error_px = 0;
  double final_feature_error_px = 0;    // max |Δu|, |Δv| over cameras and blobs
  double final_feature_error_deg = 0;   // max |Δθ|
  double final_position_error_mm = 0;   // against the true goal pose
  double final_rotation_error_deg = 0;
  double path_length_m = 0;             // of the end effector
  double image_straightness = 0;        // mean chord / path of the image trajectories (1 = straight)
  double image_max_deviation = 0;       // mean max distance from the chord / chord (0 = straight)
  double peak_linear_velocity_mps = 0;  // of the commanded twist
  double peak_angular_velocity_radps = 0;
  double min_rank = 6;
  double max_condition = 0;
  StageTimes mean_times;                // per cycle
  double wall_time_s = 0;
};

struct EpisodeRecord {
  EpisodeMetrics metrics;
  std::vector<CycleRecord> trace;
  Eigen::VectorXd desired_image_features;
  Eigen::VectorXd desired_features;     // s* of the controller
  StereoCalibration true_calibration, believed_calibration;
};

/// What a video recorder is shown each cycle: both views with current and desired blobs.
struct FrameView {
  const cv::Mat* left;
  const cv::Mat* right;
  const std::vector<Blob>* blobs[2];   // current, labelled (may be empty)
  const std::vector<Blob>* desired[2];
  int k;
};
using FrameSink = std::function<void(const FrameView&)>;

/// The control period actually run: the rate rounded to whole physics steps.
double ControlPeriod(const EpisodeConfig& config);

/// Runs one episode. Throws std::invalid_argument for a bad configuration and
/// EnvironmentError for a missing model; every failure of the episode itself ends it
/// with a reason instead. renderer may be null with ideal perception; the sink sees
/// frames only with rendered perception.
EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer* renderer,
                         const FrameSink& sink = {});
inline EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer& renderer,
                                const FrameSink& sink = {}) {
  return RunEpisode(config, &renderer, sink);
}

/// The scenarios RunEpisode knows.
std::vector<std::string> ScenarioNames();

}  // namespace servobench
