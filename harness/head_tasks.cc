#include "harness/head_tasks.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "harness/arm.h"
#include "harness/camera.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blobs.h"
#include "perception/board.h"
#include "perception/half_ellipse.h"
#include "perception/hand_tip.h"
#include "perception/lines.h"
#include "perception/shape_ar.h"

namespace servobench {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

const char* kCameraNames[2] = {"head_left", "head_right"};
const char* kSideNames[2] = {"left", "right"};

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

// ---------------------------------------------------------------------------------------
// §4: the optical axis

struct AxisEstimate {
  Eigen::Vector3d p_near, p_far;   // hand-tip points at the image centre, world frame
  Eigen::Vector3d direction;       // from near to far, unit
};

// where M says the image point (u, v) is seen in the plane X = x: the two rows of
// (m1 − u m3) · P = 0, (m2 − v m3) · P = 0 solved for Y, Z
Eigen::Vector3d BackProjectToPlaneX(const Matrix34d& M, const Eigen::Vector2d& p, double x) {
  const Eigen::RowVector4d a = M.row(0) - p.x() * M.row(2);
  const Eigen::RowVector4d b = M.row(1) - p.y() * M.row(2);
  Eigen::Matrix2d A;
  A << a[1], a[2], b[1], b[2];
  const Eigen::Vector2d rhs(-(a[0] * x + a[3]), -(b[0] * x + b[3]));
  const Eigen::Vector2d yz = A.lu().solve(rhs);
  return Eigen::Vector3d(x, yz.x(), yz.y());
}

Eigen::Vector2d ImageCentre(int width, int height) {
  return Eigen::Vector2d((width - 1) / 2.0, (height - 1) / 2.0);
}

// Servoes the hand tip to camera c's image centre in X = x1, then X = x2 (2×2 Jacobian:
// the Y and Z columns of eq. 6), and returns the two end points.
AxisEstimate EstimateOpticalAxis(HeadTask& t, int c) {
  const HeadTaskConfig& task = t.task();
  const Matrix34d& M = t.calibration().cameras[c].M;
  const Eigen::Vector2d centre = ImageCentre(t.width(), t.height());
  AxisEstimate estimate;
  const double planes[2] = {task.axis_near_x_m, task.axis_far_x_m};
  for (int plane = 0; plane < 2; ++plane) {
    const double x = planes[plane];
    Eigen::Vector2d offset = task.axis_start_offset_m;
    if (t.config().start.sampled) {
      offset += t.config().start.offset_spread_m * Eigen::Vector2d(t.StartNoise(), t.StartNoise());
    }
    const Eigen::Vector3d tip_start =
        BackProjectToPlaneX(M, centre, x) + Eigen::Vector3d(0, offset.x(), offset.y());
    // the TCP sits a fixed offset from the tip point at this hand orientation
    Eigen::Vector3d tcp_from_tip = t.arm().ToolPose().translation() - HandTipPoint(t.world());
    t.PlaceTcp(tip_start + tcp_from_tip, t.R_forward());
    tcp_from_tip = t.arm().ToolPose().translation() - HandTipPoint(t.world());

    const std::string phase = std::string(kSideNames[c]) + (plane == 0 ? "_near" : "_far");
    const int cycles = t.Servo(
        phase,
        [&](StageTimes* times) {
          const HandTip tip = DetectHandTip(t.Render(c, times));
          if (!tip.found) throw TaskFailure{"features_lost", phase + ": " + tip.detail};
          if (tip.touches_border) throw TaskFailure{"features_lost", phase + ": the hand tip touches the image border"};
          Measurement m{tip.tip, centre, {}, {}};
          m.points[c].push_back(tip.tip);
          m.goals[c].push_back(centre);
          return m;
        },
        [&] { return Eigen::Vector2d(HandTipPoint(t.world()).tail<2>()); },
        [&](const Eigen::VectorXd&) {
          return Eigen::MatrixXd(ProjectionJacobian(M, HandTipPoint(t.world())).rightCols<2>());
        },
        [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
          const Eigen::Vector3d tip_target(x, Sv[0] + C[0], Sv[1] + C[1]);
          return t.Move(tip_target + tcp_from_tip, t.R_forward());
        });
    t.Metric("cycles_" + phase, cycles);
    (plane == 0 ? estimate.p_near : estimate.p_far) = HandTipPoint(t.world());
  }
  estimate.direction = (estimate.p_far - estimate.p_near).normalized();
  return estimate;
}

double AngleBetweenLinesDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return std::acos(c) * 180 / M_PI;
}

void RunOpticalAxis(HeadTask& t) {
  const HeadTaskConfig& task = t.task();
  // the hand as it will be servoed, over the slab between the two planes
  t.Calibrate(t.R_forward(),
              Eigen::Vector3d(0.5 * (task.axis_near_x_m + task.axis_far_x_m), 0, 0.40),
              Eigen::Vector3d(0.5 * (task.axis_near_x_m - task.axis_far_x_m) + 0.02, 0.12, 0.12));
  const std::string which = t.task().axis_camera;
  double worst_angle = 0, worst_distance = 0;
  for (int c = 0; c < 2; ++c) {
    if (which != "both" && which != kSideNames[c]) continue;
    const AxisEstimate e = EstimateOpticalAxis(t, c);
    const CameraModel truth = t.TrueCamera(c);
    const Eigen::Vector3d axis = truth.X_WC.linear().col(2);
    const Eigen::Vector3d centre = truth.X_WC.translation();
    const double angle = AngleBetweenLinesDeg(e.direction, axis);
    const double distance_mm = 1e3 * (centre - e.p_near).cross(e.direction).norm();
    // the axis M itself implies (its third row's normal), for comparison
    const Matrix34d& M = t.calibration().cameras[c].M;
    const double angle_from_M = AngleBetweenLinesDeg(M.block<1, 3>(2, 0).transpose(), axis);
    const std::string side = kSideNames[c];
    t.Metric("axis_angle_deg_" + side, angle);
    t.Metric("axis_distance_mm_" + side, distance_mm);
    t.Metric("axis_angle_from_M_deg_" + side, angle_from_M);
    worst_angle = std::max(worst_angle, angle);
    worst_distance = std::max(worst_distance, distance_mm);
  }
  t.Metric("axis_angle_deg", worst_angle);
  t.Metric("axis_distance_mm", worst_distance);
}


// ---------------------------------------------------------------------------------------
// Pegs, grasps and the board

struct PegInfo {
  std::string name;            // "cylinder" | "cuboid"
  std::string body, weld;      // MJCF names
  ColorThresholds colour;      // its paint, for the region the half ellipse is sought in
  double grasp_half_width;     // half the width the fingers close on (m)
  double half_length;          // along its axis (m)
  std::string hole;            // the hole it fits
};

const PegInfo& FindPeg(const std::string& name) {
  // green: RGB (0.2, 0.7, 0.3) has H = 66; yellow (0.85, 0.75, 0.2) has H = 26
  static const PegInfo kCylinder{"cylinder", "peg_cylinder", "grasp_peg_cylinder",
                                 {55, 78, 100, 255, 40, 255}, 0.015, 0.03, "circle"};
  static const PegInfo kCuboid{"cuboid", "peg_cuboid", "grasp_peg_cuboid",
                               {18, 34, 100, 255, 40, 255}, 0.015, 0.03, "rectangle"};
  if (name == "cylinder") return kCylinder;
  if (name == "cuboid") return kCuboid;
  throw std::invalid_argument("unknown peg '" + name + "'");
}

// the board's holes from left to right in the head's images (the board's layout)
const std::vector<std::string>& HoleNames() {
  static const std::vector<std::string> kNames = {"circle", "square", "rectangle", "cross"};
  return kNames;
}

// how far the peg's bottom sits below the TCP in the grasp (along the tool's z)
constexpr double kGraspDepth = 0.04;

// Puts the peg between the fingers, its bottom kGraspDepth below the TCP and its axis
// along the tool's z, closes the fingers on it and switches its grasp weld on. The grasp
// itself (reaching, closing) is not simulated: the episodes start with the peg in hand.
void GraspPeg(HeadTask& t, const PegInfo& peg, double yaw_in_hand_rad = 0) {
  World& world = t.world();
  mjModel* m = world.mutable_model();
  mjData* d = world.mutable_data();
  const Eigen::Isometry3d X_WE = t.arm().ToolPose();
  // the peg upright when the tool points down, turned about its axis by yaw_in_hand
  const Eigen::Matrix3d R_EP =
      Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal()) *
      Eigen::AngleAxisd(yaw_in_hand_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p_EP(0, 0, kGraspDepth - peg.half_length);
  const Eigen::Vector3d p_WP = X_WE * p_EP;
  const Eigen::Quaterniond q_WP(X_WE.linear() * R_EP);
  const int body = world.BodyId(peg.body);
  const int qadr = m->jnt_qposadr[m->body_jntadr[body]];
  const int vadr = m->jnt_dofadr[m->body_jntadr[body]];
  d->qpos[qadr + 0] = p_WP.x();
  d->qpos[qadr + 1] = p_WP.y();
  d->qpos[qadr + 2] = p_WP.z();
  d->qpos[qadr + 3] = q_WP.w();
  d->qpos[qadr + 4] = q_WP.x();
  d->qpos[qadr + 5] = q_WP.y();
  d->qpos[qadr + 6] = q_WP.z();
  for (int i = 0; i < 6; ++i) d->qvel[vadr + i] = 0;
  // fingers 0.5 mm off the peg's faces: the weld holds it, the fingers frame it
  const double finger = peg.grasp_half_width + 0.0005 - 0.03;
  world.SetJointPositions({"gripper_finger", "gripper_finger_mirror"}, Eigen::Vector2d(finger, finger));
  world.SetControl("gripper_finger", finger);
  // the weld keeps the relative pose the peg has now: relpos, relquat of the peg in the palm
  const int eq = mj_name2id(m, mjOBJ_EQUALITY, peg.weld.c_str());
  if (eq < 0) throw std::invalid_argument("the scene has no equality " + peg.weld);
  const Eigen::Isometry3d X_WPalm = world.BodyPose(world.BodyId("gripper_palm"));
  const Eigen::Isometry3d X_PalmPeg = X_WPalm.inverse() * world.BodyPose(body);
  const Eigen::Quaterniond q(X_PalmPeg.linear());
  double* e = m->eq_data + mjNEQDATA * eq;   // 2.2.2 weld: anchor(3) relpos(3) relquat(4) torquescale
  for (int i = 0; i < 3; ++i) e[i] = 0;
  for (int i = 0; i < 3; ++i) e[3 + i] = X_PalmPeg.translation()[i];
  e[6] = q.w();
  e[7] = q.x();
  e[8] = q.y();
  e[9] = q.z();
  m->eq_active[eq] = 1;
  world.Forward();
}

// the hand where the head sees neither it nor its shadow on the board: behind the arm's
// base, to the side
void ParkHand(HeadTask& t) { t.PlaceTcp(Eigen::Vector3d(0.25, -0.45, 0.45), t.R_down()); }

// The largest region of the peg's paint near where M says its bottom is.
cv::Mat PegMask(const cv::Mat& bgr, const PegInfo& peg, const Eigen::Vector2d& expected,
                std::string* detail) {
  const cv::Mat paint = SegmentColor(bgr, peg.colour);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(paint, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  double best_distance = 1e18;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < 30) continue;
    const Eigen::Vector2d c(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    const double distance = (c - expected).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = i;
    }
  }
  if (best < 0) {
    *detail = "no region of the " + peg.name + "'s colour";
    return cv::Mat();
  }
  return labels == best;
}

cv::Mat Gray(const cv::Mat& bgr) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// The largest normal force between the peg and anything but the gripper, now (N).
double PegContactForce(const World& world, const PegInfo& peg) {
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const int body = mj_name2id(m, mjOBJ_BODY, peg.body.c_str());
  const int palm = mj_name2id(m, mjOBJ_BODY, "gripper_palm");
  double worst = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
    if (b1 != body && b2 != body) continue;
    const int other = b1 == body ? b2 : b1;
    if (other == palm || m->body_parentid[other] == palm) continue;   // the fingers
    mjtNum f[6];
    mj_contactForce(m, d, i, f);
    worst = std::max(worst, std::abs(f[0]));
  }
  return worst;
}

// the hand's turn about the vertical, from its pose (the tool points down)
double HandYaw(const Eigen::Matrix3d& R_WE, const Eigen::Matrix3d& R_down) {
  return RotationLog(R_WE * R_down.transpose()).z();
}

Eigen::Matrix3d RotZ(double rad) { return Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

// Lowers the aligned peg straight down (manipulator frame) until its bottom is
// insert_depth below the board's top face or it jams, and judges the result against the
// scene's truth.
void Insert(HeadTask& t, const PegInfo& peg, const std::string& hole) {
  const HeadTaskConfig& task = t.task();
  World& world = t.world();
  const double board_top = world.SitePose(world.SiteId("hole_" + hole)).translation().z();
  const int bottom_site = world.SiteId(peg.body + "_bottom");
  const Eigen::Vector3d start = t.arm().ToolPose().translation();
  // as aligned: the turn about the vertical kept, fingers straight down
  const Eigen::Matrix3d R_hold =
      RotZ(HandYaw(t.arm().ToolPose().linear(), t.R_down())) * t.R_down();
  const double step_m = 0.002;   // per cycle
  const double travel = task.insert_depth_m + 0.004;   // a little past: the fit is loose
  const int cycles = static_cast<int>(std::ceil(travel / step_m));
  double peak_force = 0;
  int k = 0;
  for (; k < cycles; ++k) {
    const double depth = std::min(travel, (k + 1) * step_m);
    t.Move(start - Eigen::Vector3d(0, 0, depth), R_hold);
    const double force = PegContactForce(world, peg);
    peak_force = std::max(peak_force, force);
    if (!world.Warnings().empty()) throw TaskFailure{"diverged", "insert: MuJoCo warning: " + world.Warnings().front()};
    // a peg that sits on the board's surface stops the hand: the servos push, it stays
    if (force > 40) break;
  }
  t.Metric("cycles_insert", k);
  t.Metric("insert_peak_force_n", peak_force);
  const Eigen::Vector3d bottom = world.SitePose(bottom_site).translation();
  const Eigen::Isometry3d X_WPeg = world.BodyPose(world.BodyId(peg.body));
  // which hole the peg is in: the nearest hole centre
  std::string nearest;
  double nearest_distance = 1e9;
  for (const std::string& h : HoleNames()) {
    const double d = (world.SitePose(world.SiteId("hole_" + h)).translation() - bottom).head<2>().norm();
    if (d < nearest_distance) {
      nearest_distance = d;
      nearest = h;
    }
  }
  const Eigen::Vector3d hole_centre = world.SitePose(world.SiteId("hole_" + hole)).translation();
  const double depth_reached = board_top - bottom.z();
  const double lateral_mm = 1e3 * (X_WPeg.translation() - hole_centre).head<2>().norm();
  const double tilt_deg = std::acos(std::min(1.0, X_WPeg.linear().col(2).z())) * 180 / M_PI;
  t.Metric("insert_depth_mm", 1e3 * depth_reached);
  t.Metric("lateral_misalignment_mm", lateral_mm);
  t.Metric("angular_misalignment_deg", tilt_deg);
  // the turn about the vertical against the board's axes, modulo the shape's symmetry
  const Eigen::Vector3d x_axis = X_WPeg.linear().col(0);
  double yaw_deg = std::atan2(x_axis.y(), x_axis.x()) * 180 / M_PI;
  const double period = peg.name == "cuboid" ? 180 : 360;
  yaw_deg = std::remainder(yaw_deg, period);
  if (peg.name == "cuboid") t.Metric("yaw_misalignment_deg", std::abs(yaw_deg));
  t.Label("peg_in_hole", nearest_distance < 0.02 ? nearest : "none");
  const bool deep = depth_reached >= task.insert_depth_m - 0.001;
  t.Metric("inserted", deep && nearest == hole ? 1 : 0);
  if (!(deep && nearest == hole)) {
    char detail[200];
    std::snprintf(detail, sizeof(detail),
                  "the peg's bottom is %.1f mm below the board's top (%.1f needed), %.1f mm off the "
                  "%s hole's centre; peak contact force %.1f N",
                  1e3 * depth_reached, 1e3 * task.insert_depth_m, lateral_mm, hole.c_str(), peak_force);
    throw TaskFailure{"insertion_failed", detail};
  }
}

// ---------------------------------------------------------------------------------------
// §6: inserting the cylinder

// The board in both cameras with the hand parked out of view, each with its four holes.
struct BoardImages {
  cv::Mat view[2];
  BoardView board[2];
};

BoardImages SeeBoard(HeadTask& t) {
  ParkHand(t);
  StageTimes unused;
  BoardImages b;
  for (int c = 0; c < 2; ++c) {
    b.view[c] = t.Render(c, &unused);
    b.board[c] = FindBoard(b.view[c]);
    const std::string side = kSideNames[c];
    if (!b.board[c].found) throw TaskFailure{"features_lost", side + " camera: " + b.board[c].detail};
    if (b.board[c].holes.size() != HoleNames().size()) {
      throw TaskFailure{"features_lost", side + " camera sees " + std::to_string(b.board[c].holes.size()) +
                                             " holes in the board, " +
                                             std::to_string(HoleNames().size()) + " expected"};
    }
  }
  return b;
}

int HoleIndex(const std::string& hole) {
  return static_cast<int>(std::find(HoleNames().begin(), HoleNames().end(), hole) - HoleNames().begin());
}

struct HoleGoal {
  int index = -1;                       // in the board's holes, left to right
  Eigen::Vector2d normal[2];            // downward normal of each image's bottom boundary
  LowerHalfEllipse rim[2];              // the hole rim's lower half ellipse per image
  Ellipse outline[2];                   // the whole rim, fitted to the hole's full outline
};

// Locates the board and the hole in a clean stereo pair (the hand parked away).
HoleGoal MeasureHole(HeadTask& t, const std::string& hole) {
  HoleGoal goal;
  goal.index = HoleIndex(hole);
  const BoardImages seen = SeeBoard(t);
  for (int c = 0; c < 2; ++c) {
    const cv::Mat& view = seen.view[c];
    const BoardView& board = seen.board[c];
    const std::string side = kSideNames[c];
    goal.normal[c] = DownwardNormal(board.bottom_direction);
    goal.rim[c] = MeasureLowerHalfEllipse(HoleMask(board, goal.index),
                                          Gray(view), goal.normal[c]);
    if (!goal.rim[c].found) {
      throw TaskFailure{"features_lost", side + " camera, " + hole + " hole rim: " + goal.rim[c].detail};
    }
    // with no peg in front, the hole's whole outline is its rim: a half ellipse leaves the
    // centre uncertain (its other half is free), the whole one does not
    std::vector<Eigen::Vector2d> outline;
    for (const cv::Point& p : board.holes[goal.index].contour) outline.emplace_back(p.x, p.y);
    const HalfEllipseFit full = FitHalfEllipse(outline);
    if (!full.found) throw TaskFailure{"features_lost", side + " camera, " + hole + " hole outline: " + full.detail};
    goal.outline[c] = full.ellipse;
    t.Metric("hole_tangent_u_" + side, goal.rim[c].tangent.x());
    t.Metric("hole_tangent_v_" + side, goal.rim[c].tangent.y());
  }
  return goal;
}

// The point the peg's tangent point must reach for a peg centred in the hole: the rim's
// tangent point pulled towards the rim's centre by the ratio of the peg's radius to the
// hole's (as seen: the scale of the peg's ellipse, fitted as the rim's scaled). With no
// clearance it is the rim's tangent point itself, the paper's Q*; with 2 mm a side that
// Q* would press the peg against the hole's near wall.
Eigen::Vector2d CentredGoal(const HoleGoal& goal, int c, const LowerHalfEllipse& peg) {
  const double ratio = std::max(0.5, std::min(1.0, peg.ellipse.a / goal.outline[c].a));
  return goal.outline[c].centre + ratio * (goal.rim[c].tangent - goal.outline[c].centre);
}

// The truth after alignment, for the record: how far the peg's bottom is from the hole's
// axis and above the board, and how far perception was from the projections of the true
// circles (the peg's bottom edge now, and where its tangent point would be if the peg stood
// centred on the hole: the goal the servo was after).
void JudgeAlignment(HeadTask& t, const PegInfo& peg, const std::string& hole, const HoleGoal& goal,
                    const LowerHalfEllipse measured[2]) {
  World& world = t.world();
  const Eigen::Vector3d bottom = world.SitePose(world.SiteId(peg.body + "_bottom")).translation();
  const Eigen::Vector3d centre = world.SitePose(world.SiteId("hole_" + hole)).translation();
  t.Metric("aligned_lateral_mm", 1e3 * (bottom - centre).head<2>().norm());
  t.Metric("aligned_height_mm", 1e3 * (bottom.z() - centre.z()));
  for (int c = 0; c < 2; ++c) {
    const CameraModel camera = t.TrueCamera(c);
    auto tangent = [&](const Eigen::Vector3d& p) {
      Eigen::Vector2d best = Eigen::Vector2d::Zero();
      double best_value = -1e18;
      for (int i = 0; i < 720; ++i) {
        const double a = M_PI * i / 360;
        const Eigen::Vector2d q =
            camera.ProjectWorld(p + peg.grasp_half_width * Eigen::Vector3d(std::cos(a), std::sin(a), 0));
        if (goal.normal[c].dot(q) > best_value) {
          best_value = goal.normal[c].dot(q);
          best = q;
        }
      }
      return best;
    };
    const std::string side = kSideNames[c];
    t.Metric("peg_tangent_error_px_" + side, (measured[c].tangent - tangent(bottom)).norm());
    t.Metric("goal_error_px_" + side, (CentredGoal(goal, c, measured[c]) - tangent(centre)).norm());
  }
}

void RunCylinderInsertion(HeadTask& t, const std::string& hole) {
  const HeadTaskConfig& task = t.task();
  const PegInfo& peg = FindPeg("cylinder");
  World& world = t.world();
  const HoleGoal goal = MeasureHole(t, hole);
  const Matrix34d* M[2] = {&t.calibration().cameras[0].M, &t.calibration().cameras[1].M};

  // the start: the hand above the hole (the scene's truth places it; perception never
  // sees that), the peg in hand
  const Eigen::Isometry3d X_WH = world.SitePose(world.SiteId("hole_" + hole));
  Eigen::Vector3d offset = task.insert_start_offset_m;
  if (t.config().start.sampled) {
    const double s = t.config().start.offset_spread_m;
    offset += Eigen::Vector3d(s * t.StartNoise(), s * t.StartNoise(), 0.5 * s * t.StartNoise());
  }
  const Eigen::Vector3d p_start = X_WH.translation() + offset + Eigen::Vector3d(0, 0, kGraspDepth);
  t.PlaceTcp(p_start, t.R_down());
  GraspPeg(t, peg);
  world.Step(25);   // let the weld and the fingers settle

  // the peg's bottom point, from the TCP: what the Jacobian is evaluated at
  const Eigen::Vector3d bottom_from_tcp(0, 0, -kGraspDepth);
  auto bottom_point = [&] { return Eigen::Vector3d(t.arm().ToolPose().translation() + bottom_from_tcp); };

  LowerHalfEllipse last_peg[2];
  auto measure_peg = [&](const std::string& phase, StageTimes* times, cv::Mat views[2]) {
    for (int c = 0; c < 2; ++c) views[c] = t.Render(c, times);
    for (int c = 0; c < 2; ++c) {
      std::string detail;
      const Eigen::Vector2d expected = ProjectWithMatrix(*M[c], bottom_point());
      const cv::Mat mask = PegMask(views[c], peg, expected, &detail);
      if (mask.empty()) throw TaskFailure{"features_lost", phase + ", " + kSideNames[c] + " camera: " + detail};
      // the peg's face is the rim's shape, scaled: fit that, not a free ellipse; its edge
      // is sharpest in saturation (the peg is coloured, the board and table are not)
      last_peg[c] = MeasureLowerHalfEllipse(mask, Saturation(views[c]), goal.normal[c], {}, goal.outline[c]);
      if (!last_peg[c].found) {
        throw TaskFailure{"features_lost", phase + ", " + kSideNames[c] + " camera, peg bottom: " +
                                               last_peg[c].detail};
      }
    }
  };
  auto stacked = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    Eigen::VectorXd v(4);
    v << a, b;
    return v;
  };
  auto servo_to = [&](const std::string& phase, double height) {
    return t.Servo(
        phase,
        [&](StageTimes* times) {
          cv::Mat views[2];
          measure_peg(phase, times, views);
          Eigen::Vector2d q_star[2];
          for (int c = 0; c < 2; ++c) q_star[c] = CentredGoal(goal, c, last_peg[c]);
          if (height > 0) {
            // the goal raised by height: its 3D point from both views, lifted, reprojected
            const Eigen::Vector3d P = TriangulateWithMatrices(*M[0], *M[1], q_star[0], q_star[1]) +
                                      Eigen::Vector3d(0, 0, height);
            for (int c = 0; c < 2; ++c) q_star[c] = ProjectWithMatrix(*M[c], P);
          }
          Measurement m{stacked(last_peg[0].tangent, last_peg[1].tangent),
                        stacked(q_star[0], q_star[1]), {}, {}};
          for (int c = 0; c < 2; ++c) {
            m.points[c].push_back(last_peg[c].tangent);
            m.goals[c].push_back(q_star[c]);
          }
          return m;
        },
        [&] { return Eigen::VectorXd(t.arm().ToolPose().translation()); },
        [&](const Eigen::VectorXd&) {
          return Eigen::MatrixXd(StereoProjectionJacobian(*M[0], *M[1], bottom_point()));
        },
        [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
          return t.Move(Sv.head<3>() + C.head<3>(), t.R_down());
        });
  };
  t.Metric("cycles_approach", servo_to("approach", task.approach_height_m));
  t.Metric("cycles_align", servo_to("align", task.align_height_m));
  JudgeAlignment(t, peg, hole, goal, last_peg);
  Insert(t, peg, hole);
}

// ---------------------------------------------------------------------------------------
// §7: inserting the cuboid

struct RectangleGoal {
  Eigen::Vector2d corners[2][4];  // per image: near left, near right, far left, far right
};

RectangleGoal MeasureRectangleHole(HeadTask& t, const std::string& hole) {
  const int index = HoleIndex(hole);
  const BoardImages seen = SeeBoard(t);
  RectangleGoal goal;
  for (int c = 0; c < 2; ++c) {
    const cv::Mat& view = seen.view[c];
    const BoardView& board = seen.board[c];
    const std::string side = kSideNames[c];
    const cv::Mat mask = HoleMask(board, index);
    const Quadrilateral q = FindMaskQuadrilateral(mask, Gray(view));
    if (!q.found) throw TaskFailure{"features_lost", side + " camera, " + hole + " hole: " + q.detail};
    for (int i = 0; i < 4; ++i) goal.corners[c][i] = q.corners[i];
  }
  return goal;
}

double WrapDeg180(double deg) { return std::remainder(deg, 180.0); }

void RunCuboidInsertion(HeadTask& t, const std::string& hole) {
  const HeadTaskConfig& task = t.task();
  const PegInfo& peg = FindPeg("cuboid");
  World& world = t.world();
  const RectangleGoal goal = MeasureRectangleHole(t, hole);
  const Matrix34d* M[2] = {&t.calibration().cameras[0].M, &t.calibration().cameras[1].M};

  const Eigen::Isometry3d X_WH = world.SitePose(world.SiteId("hole_" + hole));
  Eigen::Vector3d offset = task.insert_start_offset_m;
  double yaw = task.insert_start_yaw_deg * M_PI / 180;
  if (t.config().start.sampled) {
    const double s = t.config().start.offset_spread_m;
    offset += Eigen::Vector3d(s * t.StartNoise(), s * t.StartNoise(), 0.5 * s * t.StartNoise());
    yaw += 0.5 * yaw * t.StartNoise();
  }
  t.PlaceTcp(X_WH.translation() + offset + Eigen::Vector3d(0, 0, kGraspDepth), RotZ(yaw) * t.R_down());
  GraspPeg(t, peg);
  world.Step(25);

  // per image: the hole rim's centre (the mean of its corners) and near edge
  Eigen::Vector2d hole_centre[2], hole_near[2][2];
  for (int c = 0; c < 2; ++c) {
    hole_centre[c] = Eigen::Vector2d::Zero();
    for (int i = 0; i < 4; ++i) hole_centre[c] += goal.corners[c][i] / 4;
    hole_near[c][0] = goal.corners[c][0];
    hole_near[c][1] = goal.corners[c][1];
  }

  // this cycle's peg edge corners, 3D, relative to the TCP (for the model Jacobian)
  Eigen::Vector3d corner_from_tcp[2];
  auto measure_edges = [&](const std::string& phase, StageTimes* times, BottomEdge edges[2]) {
    for (int c = 0; c < 2; ++c) {
      const cv::Mat view = t.Render(c, times);
      std::string detail;
      const Eigen::Vector2d expected =
          ProjectWithMatrix(*M[c], t.arm().ToolPose().translation() - Eigen::Vector3d(0, 0, kGraspDepth));
      const cv::Mat mask = PegMask(view, peg, expected, &detail);
      if (mask.empty()) throw TaskFailure{"features_lost", phase + ", " + kSideNames[c] + " camera: " + detail};
      edges[c] = FindMaskBottomEdge(mask, Gray(view));
      if (!edges[c].found) {
        throw TaskFailure{"features_lost", phase + ", " + kSideNames[c] + " camera, peg bottom edge: " +
                                               edges[c].detail};
      }
    }
    const Eigen::Vector3d tcp = t.arm().ToolPose().translation();
    for (int i = 0; i < 2; ++i) {
      corner_from_tcp[i] =
          TriangulateWithMatrices(*M[0], *M[1], edges[0].corners[i], edges[1].corners[i]) - tcp;
    }
  };
  // image midpoint and angle (deg) of the 3D segment a–b in camera c
  auto project_edge = [&](int c, const Eigen::Vector3d& a, const Eigen::Vector3d& b, Eigen::Vector3d* out) {
    const Eigen::Vector2d pa = ProjectWithMatrix(*M[c], a), pb = ProjectWithMatrix(*M[c], b);
    const Eigen::Vector2d d = pb - pa;
    double angle = std::atan2(d.y(), d.x()) * 180 / M_PI;
    *out << 0.5 * (pa + pb), WrapDeg180(angle);
  };
  auto servo_to = [&](const std::string& phase, double height, Measurement* last = nullptr) {
    return t.Servo(
        phase,
        [&, last](StageTimes* times) {
          BottomEdge edges[2];
          measure_edges(phase, times, edges);
          // the goal for the peg's near bottom edge: the hole's near edge scaled about the
          // rim's centre by the ratio of the edges' lengths (the peg's face is taken as the
          // hole's shape scaled, as for the cylinder, so it sits centred), lifted by height
          // through both projection matrices
          Eigen::Vector2d goal_ends[2][2];
          for (int c = 0; c < 2; ++c) {
            const double ratio = std::max(0.5, std::min(1.0, (edges[c].corners[1] - edges[c].corners[0]).norm() /
                                                                 (hole_near[c][1] - hole_near[c][0]).norm()));
            for (int i = 0; i < 2; ++i) goal_ends[c][i] = hole_centre[c] + ratio * (hole_near[c][i] - hole_centre[c]);
          }
          if (height > 0) {
            for (int i = 0; i < 2; ++i) {
              const Eigen::Vector3d P = TriangulateWithMatrices(*M[0], *M[1], goal_ends[0][i], goal_ends[1][i]) +
                                        Eigen::Vector3d(0, 0, height);
              for (int c = 0; c < 2; ++c) goal_ends[c][i] = ProjectWithMatrix(*M[c], P);
            }
          }
          Measurement m;
          m.Q.resize(6);
          m.Q_star.resize(6);
          for (int c = 0; c < 2; ++c) {
            const Eigen::Vector2d d = goal_ends[c][1] - goal_ends[c][0];
            const double goal_angle = WrapDeg180(std::atan2(d.y(), d.x()) * 180 / M_PI);
            m.Q.segment<3>(3 * c) << edges[c].midpoint, edges[c].angle_deg;
            m.Q_star.segment<2>(3 * c) = 0.5 * (goal_ends[c][0] + goal_ends[c][1]);
            // the angle's error, wrapped: the goal expressed next to the measurement
            m.Q_star[3 * c + 2] = edges[c].angle_deg + WrapDeg180(goal_angle - edges[c].angle_deg);
            m.points[c] = {edges[c].corners[0], edges[c].corners[1]};
            m.goals[c] = {m.Q_star.segment<2>(3 * c)};
          }
          if (last) *last = m;
          return m;
        },
        [&] {
          const Eigen::Isometry3d X = t.arm().ToolPose();
          Eigen::Vector4d Sv;
          Sv << X.translation(), HandYaw(X.linear(), t.R_down());
          return Eigen::VectorXd(Sv);
        },
        [&](const Eigen::VectorXd& Sv) {
          // the measurement model from M: the peg's edge corners carried by the hand
          auto model = [&](const Eigen::Vector4d& s) {
            const Eigen::Matrix3d R = RotZ(s[3] - Sv[3]);
            const Eigen::Vector3d a = s.head<3>() + R * corner_from_tcp[0];
            const Eigen::Vector3d b = s.head<3>() + R * corner_from_tcp[1];
            Eigen::Matrix<double, 6, 1> h;
            for (int c = 0; c < 2; ++c) {
              Eigen::Vector3d e;
              project_edge(c, a, b, &e);
              h.segment<3>(3 * c) = e;
            }
            return h;
          };
          Eigen::MatrixXd J(6, 4);
          const double step[4] = {1e-3, 1e-3, 1e-3, 1e-3};
          for (int j = 0; j < 4; ++j) {
            Eigen::Vector4d plus = Sv.head<4>(), minus = Sv.head<4>();
            plus[j] += step[j];
            minus[j] -= step[j];
            Eigen::Matrix<double, 6, 1> d = model(plus) - model(minus);
            for (int c = 0; c < 2; ++c) d[3 * c + 2] = WrapDeg180(d[3 * c + 2]);
            J.col(j) = d / (2 * step[j]);
          }
          return J;
        },
        [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
          // the commanded turn on the fingers-down pose: no tilt creeps in
          return t.Move(Sv.head<3>() + C.head<3>(), RotZ(Sv[3] + C[3]) * t.R_down());
        },
        {false, false, false, true});
  };
  t.Metric("cycles_approach", servo_to("approach", task.approach_height_m));
  Measurement last;
  t.Metric("cycles_align", servo_to("align", task.align_height_m, &last));
  // the truth after alignment: where the peg is, and how far perception was from the
  // projections of its true near bottom edge and of that edge centred over the hole
  const Eigen::Vector3d bottom = world.SitePose(world.SiteId(peg.body + "_bottom")).translation();
  t.Metric("aligned_lateral_mm", 1e3 * (bottom - X_WH.translation()).head<2>().norm());
  t.Metric("aligned_height_mm", 1e3 * (bottom.z() - X_WH.translation().z()));
  const Eigen::Isometry3d X_WPeg = world.BodyPose(world.BodyId(peg.body));
  // the near one of the two 30 mm bottom edges (the peg may sit turned by 180°)
  Eigen::Vector3d edge_mid = X_WPeg * Eigen::Vector3d(0.01, 0, -0.03);
  const Eigen::Vector3d other = X_WPeg * Eigen::Vector3d(-0.01, 0, -0.03);
  if (other.x() > edge_mid.x()) edge_mid = other;
  const Eigen::Vector3d centred = X_WH.translation() + Eigen::Vector3d(0.01, 0, task.align_height_m);
  for (int c = 0; c < 2; ++c) {
    const CameraModel camera = t.TrueCamera(c);
    const std::string side = kSideNames[c];
    t.Metric("peg_edge_error_px_" + side, (last.Q.segment<2>(3 * c) - camera.ProjectWorld(edge_mid)).norm());
    t.Metric("goal_error_px_" + side, (last.Q_star.segment<2>(3 * c) - camera.ProjectWorld(centred)).norm());
  }
  Insert(t, peg, hole);
}

// ---------------------------------------------------------------------------------------
// §5: shape inspection

// The hand pointing along -axis (at the camera), fingers opening horizontally, turned
// about the axis by roll.
Eigen::Matrix3d FacingCamera(const Eigen::Vector3d& axis, double roll_rad) {
  const Eigen::Vector3d z = -axis.normalized();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(z).normalized();
  Eigen::Matrix3d R;
  R << y.cross(z), y, z;
  return Eigen::AngleAxisd(roll_rad, axis.normalized()).toRotationMatrix() * R;
}

// Pixels that differ from a reference image by more than threshold in any channel.
cv::Mat Difference(const cv::Mat& a, const cv::Mat& b, int threshold = 30) {
  cv::Mat diff, channels[3];
  cv::absdiff(a, b, diff);
  cv::split(diff, channels);
  return (channels[0] > threshold) | (channels[1] > threshold) | (channels[2] > threshold);
}

// Every hole of the board seen by camera c (hand parked), described in the board's plane:
// its outline mapped through the plane's homography from M (z of the board from the holes'
// centroids triangulated in both views), so the description sees the hole's true shape
// rather than its foreshortened image.
std::vector<ArShapeDescriptor> DescribeHoles(HeadTask& t, int c) {
  const BoardImages seen = SeeBoard(t);
  const BoardView* boards = seen.board;
  const Matrix34d& M0 = t.calibration().cameras[0].M;
  const Matrix34d& M1 = t.calibration().cameras[1].M;
  double z = 0;
  for (size_t i = 0; i < HoleNames().size(); ++i) {
    z += TriangulateWithMatrices(M0, M1, boards[0].holes[i].centroid, boards[1].holes[i].centroid).z();
  }
  z /= HoleNames().size();
  const Matrix34d& M = t.calibration().cameras[c].M;
  Eigen::Matrix3d H;   // plane (X, Y) at height z → pixels
  H << M.col(0), M.col(1), z * M.col(2) + M.col(3);
  const Eigen::Matrix3d H_inv = H.inverse();
  std::vector<ArShapeDescriptor> descriptors;
  for (const BoardHole& hole : boards[c].holes) {
    std::vector<cv::Point> plane;   // in 0.1 mm
    for (const cv::Point& p : hole.contour) {
      const Eigen::Vector3d X = H_inv * Eigen::Vector3d(p.x, p.y, 1);
      plane.emplace_back(static_cast<int>(std::lround(1e4 * X.x() / X.z())),
                         static_cast<int>(std::lround(1e4 * X.y() / X.z())));
    }
    descriptors.push_back(DescribeContour(plane));
  }
  return descriptors;
}

// Carries the peg onto camera c's estimated axis, approaches and turns it by servoing the
// finger width and tilt, segments its face and picks the hole whose descriptor is nearest.
std::string InspectPeg(HeadTask& t, const PegInfo& peg, const AxisEstimate& axis, int c) {
  const HeadTaskConfig& task = t.task();
  World& world = t.world();
  // the axis as estimated: through p_near, towards the scene along direction
  const Eigen::Vector3d d = axis.direction;
  // where on it the camera is: the estimated line passes the camera near M's centre;
  // distances along the axis are taken from the near end point, the camera lies beyond it
  const Eigen::Matrix<double, 4, 1> centre_h = [&] {
    const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(t.calibration().cameras[c].M, Eigen::ComputeFullV);
    return Eigen::Matrix<double, 4, 1>(svd.matrixV().col(3));
  }();
  const Eigen::Vector3d camera_centre = centre_h.head<3>() / centre_h[3];
  // the camera centre projected onto the estimated line
  const Eigen::Vector3d origin = axis.p_near + d * d.dot(camera_centre - axis.p_near);
  double roll = task.inspection_start_roll_deg * M_PI / 180;
  double start = task.inspection_start_distance_m;
  if (t.config().start.sampled) {
    roll += 0.5 * roll * t.StartNoise();
    start += 0.05 * t.StartNoise();
  }
  // the peg's bottom centre on the axis: kGraspDepth in front of the TCP along the tool's z
  auto tcp_for = [&](double distance, const Eigen::Matrix3d& R) {
    return Eigen::Vector3d(origin + distance * d - kGraspDepth * R.col(2));
  };
  Eigen::Matrix3d R = FacingCamera(d, roll);
  t.PlaceTcp(tcp_for(start, R), R);
  GraspPeg(t, peg);
  world.Step(25);

  // approach along the axis: finger width (px) against distance, J = 1 px per mm
  const double width_goal = task.inspection_finger_width * t.width();
  double distance = start;
  HandTip last_tip;
  auto measure_tip = [&](const std::string& phase, StageTimes* times) {
    const HandTip tip = DetectHandTip(t.Render(c, times));
    if (!tip.found) throw TaskFailure{"features_lost", phase + ": " + tip.detail};
    last_tip = tip;
    return tip;
  };
  t.Metric("cycles_inspect_approach", t.Servo(
      "inspect_approach",
      [&](StageTimes* times) {
        const HandTip tip = measure_tip("inspect_approach", times);
        Measurement m{Eigen::VectorXd::Constant(1, tip.width_px), Eigen::VectorXd::Constant(1, width_goal), {}, {}};
        m.points[c] = {tip.markers[0], tip.markers[1]};
        return m;
      },
      [&] { return Eigen::VectorXd::Constant(1, distance); },
      [&](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, -1000.0); },   // nearer: wider
      [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the commanded pose, not the measured one: holding whatever the arm reached would
        // let its tracking errors add up (they turned the hand 6° off the axis)
        distance = Sv[0] + C[0];
        return t.Move(tcp_for(distance, R), R);
      }));
  // turn about the axis until the line between the finger tips is level: J = 1 deg per deg
  double turned = 0;
  t.Metric("cycles_inspect_turn", t.Servo(
      "inspect_turn",
      [&](StageTimes* times) {
        const HandTip tip = measure_tip("inspect_turn", times);
        Measurement m{Eigen::VectorXd::Constant(1, tip.tilt_rad * 180 / M_PI), Eigen::VectorXd::Zero(1), {}, {}};
        m.points[c] = {tip.markers[0], tip.markers[1]};
        return m;
      },
      [&] { return Eigen::VectorXd::Constant(1, turned); },
      [&](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, 180 / M_PI); },
      [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the image's tilt (v down) grows with a turn about the axis into the scene (+d)
        turned = Sv[0] + C[0];
        R = FacingCamera(d, roll + turned);
        return t.Move(tcp_for(distance, R), R);
      },
      {true}));
  t.Metric("inspection_distance_m", distance);
  // how squarely the camera sees the peg's face: its axis against the true optical axis
  t.Metric("peg_in_hand_tilt_deg", AngleBetweenLinesDeg(world.BodyPose(world.BodyId(peg.body)).linear().col(2),
                                                        t.arm().ToolPose().linear().col(2)));
  t.Metric("hand_axis_deg", AngleBetweenLinesDeg(t.arm().ToolPose().linear().col(2), d));
  t.Metric("face_tilt_deg", AngleBetweenLinesDeg(world.BodyPose(world.BodyId(peg.body)).linear().col(2),
                                                 t.TrueCamera(c).X_WC.linear().col(2)));
  t.Metric("inspection_tilt_deg", last_tip.tilt_rad * 180 / M_PI);

  // the three images: object in hand; the hand alone at the same pose (the finger template,
  // recorded in a phase of its own: here, by taking the peg out of the hand); background
  StageTimes unused;
  const cv::Mat object = t.Render(c, &unused).clone();
  const int body = world.BodyId(peg.body);
  mjModel* m = world.mutable_model();
  mjData* dd = world.mutable_data();
  const int qadr = m->jnt_qposadr[m->body_jntadr[body]];
  const int eq = mj_name2id(m, mjOBJ_EQUALITY, peg.weld.c_str());
  m->eq_active[eq] = 0;
  const Eigen::Vector3d away(-0.5, -0.8, 0.03);   // on the floor behind the arm, out of view
  dd->qpos[qadr] = away.x();
  dd->qpos[qadr + 1] = away.y();
  dd->qpos[qadr + 2] = away.z();
  dd->qpos[qadr + 3] = 1;
  dd->qpos[qadr + 4] = dd->qpos[qadr + 5] = dd->qpos[qadr + 6] = 0;
  world.Forward();
  const cv::Mat hand = t.Render(c, &unused).clone();
  ParkHand(t);
  const cv::Mat background = t.Render(c, &unused).clone();

  // object and hand against the background; minus what matches the hand's template
  cv::Mat region = Difference(object, background);
  const cv::Mat hand_region = Difference(hand, background);
  // the template may sit a little off (a real hand does not return to a pose exactly):
  // find it by normalised cross-correlation of the hand's gray patch around its region
  const cv::Rect box = cv::boundingRect(hand_region);
  cv::Mat shifted_hand = hand.clone();
  if (box.area() > 0) {
    const int margin = 8;
    const cv::Rect search = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
                            cv::Rect(0, 0, object.cols, object.rows);
    cv::Mat score;
    cv::matchTemplate(Gray(object)(search), Gray(hand)(box), score, cv::TM_CCORR_NORMED);
    cv::Point best;
    cv::minMaxLoc(score, nullptr, nullptr, nullptr, &best);
    const cv::Point offset = search.tl() + best - box.tl();
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, offset.x, 0, 1, offset.y);
    cv::warpAffine(hand, shifted_hand, shift, hand.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
    t.Metric("template_offset_px", std::hypot(offset.x, offset.y));
  }
  region &= Difference(object, shifted_hand);
  cv::morphologyEx(region, region, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));
  cv::morphologyEx(region, region, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8U));
  if (cv::countNonZero(region) < 50) throw TaskFailure{"features_lost", "inspection: no object left after removing the hand"};
  const ArShapeDescriptor face = DescribeRegion(region);
  t.Metric("face_area_px", cv::countNonZero(region));

  const std::vector<ArShapeDescriptor> holes = DescribeHoles(t, c);
  std::string chosen;
  double best = 1e18;
  for (size_t i = 0; i < holes.size(); ++i) {
    const double distance_i = ShapeDistance(face, holes[i]);
    t.Metric("shape_distance_" + HoleNames()[i], distance_i);
    if (distance_i < best) {
      best = distance_i;
      chosen = HoleNames()[i];
    }
  }
  t.Label("chosen_hole", chosen);
  t.Label("true_hole", peg.hole);
  t.Metric("chose_right_hole", chosen == peg.hole ? 1 : 0);
  return chosen;
}

// The whole inspection phase: calibrate for the hand facing the head, estimate the axis
// of the inspecting camera (§4), inspect (§5).
std::string RunInspection(HeadTask& t) {
  const HeadTaskConfig& task = t.task();
  t.Calibrate(t.R_forward(),
              Eigen::Vector3d(0.5 * (task.axis_near_x_m + task.axis_far_x_m), 0, 0.40),
              Eigen::Vector3d(0.5 * (task.axis_near_x_m - task.axis_far_x_m) + 0.02, 0.12, 0.12));
  const int c = task.inspection_camera == "left" ? 0 : 1;
  const AxisEstimate axis = EstimateOpticalAxis(t, c);
  const CameraModel truth = t.TrueCamera(c);
  t.Metric("axis_angle_deg", AngleBetweenLinesDeg(axis.direction, truth.X_WC.linear().col(2)));
  return InspectPeg(t, FindPeg(task.peg), axis, c);
}

void RunPegInHole(HeadTask& t) {
  const HeadTaskConfig& task = t.task();
  // the hole: given, or chosen by inspecting the peg
  const std::string hole = task.hole.empty() ? RunInspection(t) : task.hole;
  t.Label("hole", hole);
  // the hand as it will be servoed, fingers down, over the board
  t.Calibrate(t.R_down(), Eigen::Vector3d(0.62, 0, 0.34), Eigen::Vector3d(0.07, 0.17, 0.07));
  if (task.peg == "cylinder") {
    RunCylinderInsertion(t, hole);
  } else {
    RunCuboidInsertion(t, hole);
  }
}

}  // namespace

bool IsHeadScenario(const std::string& scenario) {
  return scenario == "optical_axis" || scenario == "inspection" || scenario == "peg_in_hole";
}

EpisodeRecord RunHeadTaskEpisode(const EpisodeConfig& config, Renderer& renderer,
                                 const FrameSink& sink) {
  const auto wall_start = Clock::now();
  HeadTask t(config, renderer, sink);
  std::string reason = "converged", detail;
  try {
    if (config.scenario == "optical_axis") {
      RunOpticalAxis(t);
      detail = "the hand tip reached the image centre in every plane";
    } else if (config.scenario == "inspection") {
      const std::string chosen = RunInspection(t);
      if (chosen != FindPeg(config.head_task.peg).hole) {
        throw TaskFailure{"wrong_hole", "inspection chose the " + chosen + " hole for the " +
                                            config.head_task.peg + " (its hole: " +
                                            FindPeg(config.head_task.peg).hole + ")"};
      }
      detail = "inspection chose the " + chosen + " hole";
    } else if (config.scenario == "peg_in_hole") {
      RunPegInHole(t);
      detail = "the peg is in its hole";
    } else {
      throw std::invalid_argument("unknown head scenario '" + config.scenario + "'");
    }
  } catch (const TaskFailure& f) {
    reason = f.reason;
    detail = f.detail;
  }
  EpisodeRecord& record = t.record();
  record.metrics.reason = reason;
  record.metrics.reason_detail = detail;
  record.metrics.converged = reason == "converged";
  record.metrics.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  return std::move(record);
}

}  // namespace servobench
