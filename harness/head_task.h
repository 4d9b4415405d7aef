#pragma once
// What the head scenarios' files share (harness-internal; the public entry is
// head_tasks.h): the task context with its world, arm, head, calibration and servo loop,
// the failure that ends an episode with a reason, and the pieces one scenario takes from
// another (inspection estimates the optical axis first; peg_in_hole inspects first).
//   head_task_optical_axis.cc  §4: the optical axis
//   head_task_inspection.cc    §5: shape inspection
//   head_task_pegs.cc          §6, §7: pegs, grasps, the board, insertion

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "controllers/registry.h"
#include "controllers/tcp_servo.h"
#include "harness/arm.h"
#include "harness/camera.h"
#include "harness/episode.h"
#include "harness/head.h"
#include "harness/head_calibration.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blobs.h"
#include "perception/board.h"

namespace servobench::head_task {

using Clock = std::chrono::steady_clock;
inline double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

inline const char* kCameraNames[2] = {"head_left", "head_right"};
inline const char* kSideNames[2] = {"left", "right"};

// Ends the episode from anywhere inside a task with a reason (episode.h's list).
struct TaskFailure {
  std::string reason, detail;
};

struct Measurement {
  Eigen::VectorXd Q, Q_star;
  std::vector<Eigen::Vector2d> points[2], goals[2];   // what the video draws per camera
};

// What every head task shares: the world, arm, head, calibration and the servo loop.
class HeadTask {
 public:
  HeadTask(const EpisodeConfig& config, Renderer& renderer, const FrameSink& sink)
      : config_(config), task_(config.head_task), renderer_(renderer), sink_(sink) {
    const SceneInfo& scene = FindScene("peg_in_hole");
    world_ = World::Load(ModelPath(scene));
    world_->ResetToKeyframe(scene.keyframe);
    ArmConfig arm_config;
    arm_config.tool_site = "tcp";
    arm_ = std::make_unique<Arm>(*world_, arm_config);
    head_ = std::make_unique<StereoHead>(*world_);
    head_->Set(task_.head);
    world_->Forward();
    for (int c = 0; c < 2; ++c) camera_ids_[c] = world_->CameraId(kCameraNames[c]);
    R_down_ = arm_->ToolPose().linear();   // the keyframe's: fingers down, opening along y
    // pointing at the head (+x), fingers opening along y
    R_forward_ << 0, 0, 1, 0, 1, 0, -1, 0, 0;
    const double period = ControlPeriod(config);
    substeps_ = static_cast<int>(std::lround(period / world_->timestep()));
  }

  World& world() { return *world_; }
  Arm& arm() { return *arm_; }
  const HeadTaskConfig& task() const { return task_; }
  const EpisodeConfig& config() const { return config_; }
  EpisodeRecord& record() { return record_; }
  const HeadCalibration& calibration() const { return calibration_; }
  const Eigen::Matrix3d& R_down() const { return R_down_; }
  const Eigen::Matrix3d& R_forward() const { return R_forward_; }
  int width() const { return renderer_.options().width; }
  int height() const { return renderer_.options().height; }

  CameraModel TrueCamera(int c) const {
    return ReadCamera(*world_, kCameraNames[c], width(), height());
  }

  // Calibrates both head cameras with the hand at R_WE over the task's working volume
  // (unless the configuration gives one).
  void Calibrate(const Eigen::Matrix3d& R_WE, const Eigen::Vector3d& centre_W,
                 const Eigen::Vector3d& half_extent_m) {
    HeadCalibrationConfig c = task_.calibration;
    if (!c.centre_W.allFinite()) c.centre_W = centre_W;
    if (!c.half_extent_m.allFinite()) c.half_extent_m = half_extent_m;
    try {
      calibration_ = CalibrateHead(*world_, *arm_, renderer_, R_WE, c);
    } catch (const std::runtime_error& e) {
      throw TaskFailure{"calibration_failed", e.what()};
    }
    record_.has_head_projection = true;
    for (int c = 0; c < 2; ++c) {
      const CameraProjection& p = calibration_.cameras[c];
      record_.head_projection[c] = p.M;
      record_.true_head_projection[c] = TrueProjectionMatrix(TrueCamera(c));
      Metric(std::string("calibration_pairs_") + kSideNames[c], p.pairs);
      Metric(std::string("calibration_rms_px_") + kSideNames[c], p.rms_reprojection_px);
    }
  }

  cv::Mat Render(int c, StageTimes* times) {
    const auto t0 = Clock::now();
    cv::Mat view = renderer_.Render(*world_, camera_ids_[c]).bgr;
    times->render_ms += MsSince(t0);
    last_views_[c] = view;
    return view;
  }

  // Shows this cycle's images to the video sink (if any), rendering those the task did not
  // need, with the measured points and their goals.
  void Show(const std::vector<Eigen::Vector2d> points[2], const std::vector<Eigen::Vector2d> goals[2]) {
    if (!sink_) return;
    static const std::vector<Blob> kNone;
    StageTimes unused;
    cv::Mat views[2] = {last_views_[0], last_views_[1]};
    for (int c = 0; c < 2; ++c) {
      if (views[c].empty()) views[c] = Render(c, &unused);
    }
    FrameView frame{&views[0], &views[1], {&kNone, &kNone}, {&kNone, &kNone},
                    static_cast<int>(record_.trace.size()), {}, {}};
    for (int c = 0; c < 2; ++c) {
      frame.points[c] = points[c];
      frame.goals[c] = goals[c];
    }
    sink_(frame);
  }

  // Places the arm at a TCP pose at rest (no physics: where an episode or phase starts).
  void PlaceTcp(const Eigen::Vector3d& p_W, const Eigen::Matrix3d& R_WE) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R_WE;
    X.translation() = p_W;
    Eigen::VectorXd q;
    if (!arm_->SolveInverseKinematics(X, arm_->JointPositions(), &q)) {
      throw TaskFailure{"unreachable", "no joint configuration puts the TCP at (" +
                                           Format(p_W) + ")"};
    }
    arm_->Stop();
  }

  // Moves the TCP towards a pose over one control period, in a few re-aimed chunks, then
  // stops and lets the arm settle for the period's last quarter: the paper's stop-and-go
  // cycle of measure, compute, move, so that the next image sees the hand at rest.
  ArmCommand Move(const Eigen::Vector3d& p_target, const Eigen::Matrix3d& R_target) {
    constexpr int kChunks = 3;
    const int settle = substeps_ / 4, moving = std::max(1, substeps_ - settle);
    ArmCommand last;
    int done = 0;
    for (int i = 0; i < kChunks; ++i) {
      const int steps = (moving * (i + 1)) / kChunks - done;
      if (steps <= 0) continue;
      const double remaining = (moving - done) * world_->timestep();
      const Eigen::Isometry3d X = arm_->ToolPose();
      Vector6d V_E;
      V_E.head<3>() = X.linear().transpose() * (p_target - X.translation()) / remaining;
      V_E.tail<3>() = RotationLog(X.linear().transpose() * R_target) / remaining;
      last = arm_->CommandTwist(V_E, remaining);
      world_->Step(steps);
      done += steps;
      if (last.limit_guard_active) break;
    }
    arm_->Stop();
    if (settle > 0) world_->Step(settle);
    return last;
  }

  // One servo of the task: measure Q and Q*, take the Jacobian at the state Sv, step the
  // law, apply C, until ‖Q* − Q‖ ≤ η for converged_cycles cycles. Returns its cycles.
  int Servo(const std::string& phase, const std::function<Measurement(StageTimes*)>& measure,
            const std::function<Eigen::VectorXd()>& state,
            const std::function<Eigen::MatrixXd(const Eigen::VectorXd&)>& jacobian,
            const std::function<ArmCommand(const Eigen::VectorXd&, const Eigen::VectorXd&)>& apply,
            const std::vector<bool>& rotational = {}) {
    const std::unique_ptr<TcpServoLaw> law = TcpServoLaws().Create(task_.servo);
    int streak = 0, guard_streak = 0;
    double initial_error = 0;
    for (int k = 0;; ++k) {
      if (k >= task_.max_cycles_per_phase) {
        throw TaskFailure{"timeout", phase + ": not within eta after " + std::to_string(k) + " cycles"};
      }
      if (world_->time() > config_.timeout_s) {
        throw TaskFailure{"timeout", phase + ": " + std::to_string(config_.timeout_s) + " s simulated"};
      }
      CycleRecord cycle;
      cycle.k = static_cast<int>(record_.trace.size());
      cycle.t_s = world_->time();
      cycle.phase = phase;
      const auto t0 = Clock::now();
      for (cv::Mat& view : last_views_) view = cv::Mat();
      Measurement m;
      try {
        m = measure(&cycle.times);
      } catch (const TaskFailure&) {
        const std::vector<Eigen::Vector2d> none[2];
        Show(none, none);
        throw;
      }
      Show(m.points, m.goals);
      cycle.times.perception_ms = MsSince(t0) - cycle.times.render_ms;

      const auto t1 = Clock::now();
      const Eigen::VectorXd Sv = state();
      TcpServoStep step;
      try {
        step = law->Step(m.Q, m.Q_star, Sv, jacobian(Sv), rotational);
      } catch (const std::domain_error& e) {
        throw TaskFailure{"diverged", phase + ": " + e.what()};
      }
      cycle.times.control_ms = MsSince(t1);
      cycle.image_features = m.Q;
      cycle.image_error = m.Q - m.Q_star;
      cycle.error = step.error;
      cycle.tcp_step = step.C;
      cycle.condition = step.condition;
      cycle.rank = static_cast<int>(Sv.size());
      const Eigen::Isometry3d X_WE = arm_->ToolPose();
      cycle.p_WE = X_WE.translation();
      cycle.r_WE = RotationLog(X_WE.linear());
      RecordErrors(cycle);
      if (k == 0) initial_error = step.error.norm();
      if (!step.C.allFinite() || !m.Q.allFinite()) {
        Push(cycle);
        throw TaskFailure{"diverged", phase + ": NaN in the measurements or the step"};
      }
      if (k > 10 && step.error.norm() > config_.diverged_factor * std::max(initial_error, 10.0)) {
        Push(cycle);
        throw TaskFailure{"diverged", phase + ": error " + std::to_string(step.error.norm()) +
                                          " exceeds " + std::to_string(config_.diverged_factor) +
                                          " x the initial " + std::to_string(initial_error)};
      }
      streak = step.within_eta ? streak + 1 : 0;
      if (streak >= config_.converged_cycles) {
        Push(cycle);
        return k + 1;
      }
      const auto t2 = Clock::now();
      const ArmCommand command = apply(Sv, step.C);
      cycle.times.physics_ms = MsSince(t2);
      cycle.speed_scale = command.speed_scale;
      cycle.limit_guard = command.limit_guard_active;
      Push(cycle);
      guard_streak = command.limit_guard_active ? guard_streak + 1 : 0;
      if (guard_streak >= config_.joint_limit_cycles) {
        throw TaskFailure{"joint_limit", phase + ": the joint-range guard held the arm for " +
                                             std::to_string(guard_streak) + " cycles"};
      }
      if (!world_->Warnings().empty()) {
        throw TaskFailure{"diverged", phase + ": MuJoCo warning: " + world_->Warnings().front()};
      }
    }
  }

  void Metric(const std::string& name, double value) { record_.metrics.task[name] = value; }
  void Label(const std::string& name, const std::string& value) {
    record_.metrics.task_labels[name] = value;
  }

  // uniform in [-1, 1], from the start seed (a stream of its own)
  double StartNoise() {
    if (!rng_) {
      std::seed_seq seq{static_cast<uint32_t>(config_.start.seed),
                        static_cast<uint32_t>(config_.start.seed >> 32), 0x9a01u};
      rng_ = std::make_unique<std::mt19937_64>(seq);
    }
    return std::uniform_real_distribution<double>(-1, 1)(*rng_);
  }

  static std::string Format(const Eigen::Vector3d& p) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "%.3f, %.3f, %.3f", p.x(), p.y(), p.z());
    return buf;
  }

 private:
  void RecordErrors(const CycleRecord& cycle) {
    EpisodeMetrics& m = record_.metrics;
    const double px = cycle.image_error.size() ? cycle.image_error.cwiseAbs().maxCoeff() : 0;
    if (record_.trace.empty()) m.initial_feature_error_px = px;
    m.final_feature_error_px = px;
    m.max_condition = std::max(m.max_condition, cycle.condition);
  }

  void Push(const CycleRecord& cycle) {
    EpisodeMetrics& m = record_.metrics;
    if (!record_.trace.empty()) m.path_length_m += (cycle.p_WE - record_.trace.back().p_WE).norm();
    record_.trace.push_back(cycle);
    sum_.render_ms += cycle.times.render_ms;
    sum_.perception_ms += cycle.times.perception_ms;
    sum_.control_ms += cycle.times.control_ms;
    sum_.physics_ms += cycle.times.physics_ms;
    const double n = static_cast<double>(record_.trace.size());
    m.mean_times = {sum_.render_ms / n, sum_.perception_ms / n, sum_.control_ms / n,
                    sum_.physics_ms / n};
    m.iterations = static_cast<int>(record_.trace.size());
    m.sim_time_s = world_->time();
  }

  const EpisodeConfig& config_;
  const HeadTaskConfig& task_;
  Renderer& renderer_;
  const FrameSink& sink_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Arm> arm_;
  std::unique_ptr<StereoHead> head_;
  int camera_ids_[2];
  Eigen::Matrix3d R_down_, R_forward_;
  int substeps_ = 1;
  HeadCalibration calibration_;
  EpisodeRecord record_;
  StageTimes sum_;
  std::unique_ptr<std::mt19937_64> rng_;
  cv::Mat last_views_[2];   // this cycle's images (the video shows them)
};


// §4 (head_task_optical_axis.cc)
struct AxisEstimate {
  Eigen::Vector3d p_near, p_far;   // hand-tip points at the image centre, world frame
  Eigen::Vector3d direction;       // from near to far, unit
};
/// Servoes the hand tip to camera c's image centre in X = x1, then X = x2.
AxisEstimate EstimateOpticalAxis(HeadTask& t, int c);
double AngleBetweenLinesDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
void RunOpticalAxis(HeadTask& t);

// §5 (head_task_inspection.cc): calibrate, estimate the inspecting camera's axis, inspect;
// returns the chosen hole
std::string RunInspection(HeadTask& t);

// §6, §7 (head_task_pegs.cc)
struct PegInfo {
  std::string name;            // "cylinder" | "cuboid"
  std::string body, weld;      // MJCF names
  ColorThresholds colour;      // its paint, for the region its edges are sought in
  double grasp_half_width;     // half the width the fingers close on (m)
  double half_length;          // along its axis (m)
  std::string hole;            // the hole it fits
};
const PegInfo& FindPeg(const std::string& name);
/// The board's holes from left to right in the head's images (the board's layout).
const std::vector<std::string>& HoleNames();
/// How far the peg's bottom sits below the TCP in the grasp (along the tool's z).
constexpr double kGraspDepth = 0.04;
/// Puts the peg in the hand (see head_task_pegs.cc).
void GraspPeg(HeadTask& t, const PegInfo& peg, double yaw_in_hand_rad = 0);
/// The hand out of the head's view.
void ParkHand(HeadTask& t);
cv::Mat Gray(const cv::Mat& bgr);
/// The board in both cameras with the hand parked, each with its four holes.
struct BoardImages {
  cv::Mat view[2];
  BoardView board[2];
};
BoardImages SeeBoard(HeadTask& t);
void RunPegInHole(HeadTask& t);

}  // namespace servobench::head_task
