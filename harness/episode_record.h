#pragma once
// What an episode records: each cycle's row of the trace, the metrics, the scenario's
// details, and what a video is shown each cycle. Low in harness/: the loop writes it,
// bench/ reads it.

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "config/json_archive.h"
#include "geometry/spatial.h"
#include "perception/blobs.h"

namespace servobench {

struct StageTimes {
  double render_ms = 0, perception_ms = 0, control_ms = 0, physics_ms = 0;
  double raw_render_ms = 0;   // of render_ms, MuJoCo's own scene update, draw and readback
  double cycle_ms = 0;        // the whole cycle: the stages and the loop's bookkeeping
};

/// The most components of the law's own error a trace row keeps: an image law's error
/// (a component per pixel) is left out, the measurement's image_error kept.
constexpr int kMaxTracedError = 256;

/// One control cycle. Image features and their errors are pixels, except angles, which
/// are degrees (line angles wrapped to ±90°); `error` is the law's own s − s*.
struct CycleRecord {
  int k = 0;
  double t_s = 0;
  std::string phase;                // which servo of a multi-phase scenario (empty: one)
  Eigen::VectorXd image_features;
  Eigen::VectorXd image_error;      // against the goal images
  Eigen::VectorXd error;            // the law's own error (empty above kMaxTracedError components)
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
  // how the episode ran, beside the run's own metadata (build, renderer, machine): the
  // containment of an external law's processes ({"law_process": {"containment": ...}})
  Json metadata = Json::object();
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

}  // namespace servobench
