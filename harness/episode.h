#pragma once
// One servoing episode: render → perceive → control → arm → physics, at the control rate
// over 2 ms physics, until it converges, times out, loses its features, hits a joint
// limit or diverges. Returns its metrics and a per-cycle trace.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "controllers/controller.h"
#include "controllers/tcp_servo.h"
#include "harness/calibration.h"
#include "harness/head.h"
#include "harness/head_calibration.h"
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

/// The scenarios of Pauli et al. (optical_axis, inspection, peg_in_hole): the arm with the
/// gripper under the external head, moved by TCP increments.
struct HeadTaskConfig {
  TcpServoConfig servo;                        // the law (registry name), s, η
  HeadState head{0, 0.684, 0.085, 0.085, 1};   // the keyframe's: fixating the board
  HeadCalibrationConfig calibration;           // the hand-tip grid for the projection matrices
  // optical axis: the planes X = X1 (near the head) and X = X2 the tip is servoed in, and
  // where in each plane it starts, relative to where M says the axis crosses it (Y, Z)
  double axis_near_x_m = 0.90, axis_far_x_m = 0.68;
  Eigen::Vector2d axis_start_offset_m{0.10, -0.06};
  // which camera's axis: "left", "right" or "both"
  std::string axis_camera = "both";
  // the peg ("cylinder" or "cuboid") and its hole; an empty hole lets inspection choose
  std::string peg = "cylinder";
  std::string hole;
  // insertion: how high above the board the peg is aligned before it descends, how deep
  // it must go (its bottom below the board's top face), and where the hand starts
  // relative to the hole (sampled around this with the start seed when start.sampled)
  double approach_height_m = 0.04;
  // then aligned hovering this high (at 0 the peg's bottom would touch the board wherever
  // it is off, and friction would hold a cuboid against turning)
  double align_height_m = 0.003;
  double insert_depth_m = 0.015;
  Eigen::Vector3d insert_start_offset_m{0.05, -0.06, 0.12};
  double insert_start_yaw_deg = 10;            // cuboid: the hand's turn about the vertical
  // inspection: the camera whose axis the peg is carried along, where on the axis it starts
  // (distance from the camera), the finger width (fraction of the image width) the approach
  // servoes to, and the hand's roll about the axis at the start
  std::string inspection_camera = "left";
  double inspection_start_distance_m = 0.70;
  double inspection_finger_width = 0.10;
  double inspection_start_roll_deg = 15;
  int max_cycles_per_phase = 200;

  void Validate() const;   // throws std::invalid_argument naming the field
};

struct EpisodeConfig {
  std::string scenario = "pliers";
  HeadTaskConfig head_task;                    // used by the head scenarios only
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
  int multisamples = 0;                        // MSAA of the renderer (the head scenarios: 4)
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
  std::string phase;                // head scenarios: which servo of the task (empty: pliers)
  Eigen::VectorXd image_features;   // (u, v, θ) per camera and blob, as blob2d orders them
  Eigen::VectorXd image_error;      // their error against the goal images (θ wrapped)
  Eigen::VectorXd error;            // the controller's own error s − s*
  Vector6d twist_E = Vector6d::Zero();   // commanded (v, ω)
  Eigen::VectorXd tcp_step;         // head scenarios: the law's increment C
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
                                    // | calibration_failed | wrong_hole | insertion_failed
                                    //   (head scenarios)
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
  // what only some scenarios measure (the head scenarios' axis angles, chosen hole,
  // insertion depth, contact forces …), by name
  std::map<std::string, double> task;
  std::map<std::string, std::string> task_labels;
};

struct EpisodeRecord {
  EpisodeMetrics metrics;
  std::vector<CycleRecord> trace;
  Eigen::VectorXd desired_image_features;
  Eigen::VectorXd desired_features;     // s* of the controller
  StereoCalibration true_calibration, believed_calibration;
  // head scenarios: each head camera's projection matrix as estimated and as true
  bool has_head_projection = false;
  Matrix34d head_projection[2], true_head_projection[2];
};

/// What a video recorder is shown each cycle: both views with current and desired blobs.
struct FrameView {
  const cv::Mat* left;
  const cv::Mat* right;
  const std::vector<Blob>* blobs[2];   // current, labelled (may be empty)
  const std::vector<Blob>* desired[2];
  int k;
  // head scenarios: measured points and their goals per camera (drawn as circles, crosses)
  std::vector<Eigen::Vector2d> points[2], goals[2];
};
using FrameSink = std::function<void(const FrameView&)>;

/// An episode configuration with the scenario's defaults: the pliers' 320 x 240 crisp
/// images; for the head scenarios 1280 x 960 with 4x MSAA (their servos need sub-pixel
/// edges: stereo depth at 0.85 m with the head's 0.16 m baseline turns one pixel of
/// disparity at 640 x 480 into ~5 mm) and 600 s of simulated time. Throws
/// std::invalid_argument for an unknown scenario.
EpisodeConfig ScenarioDefaults(const std::string& scenario);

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
