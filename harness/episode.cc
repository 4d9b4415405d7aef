#include "harness/episode.h"

#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "controllers/blob2d.h"
#include "controllers/registry.h"
#include "harness/arm.h"
#include "harness/blob_observation.h"
#include "harness/camera.h"
#include "harness/head_tasks.h"
#include "harness/renderer.h"
#include "harness/scenes.h"
#include "harness/world.h"
#include "perception/blob_tracker.h"

namespace servobench {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

// the pliers' target frame T: origin midway between the handle centres, z down (the goal's
// optical axes), y along the pliers' axis towards the handles' ends
Eigen::Isometry3d PliersTargetFrame(const World& world) {
  const mjModel* m = world.model();
  const int a = mj_name2id(m, mjOBJ_GEOM, "pliers_handle_a");
  const int b = mj_name2id(m, mjOBJ_GEOM, "pliers_handle_b");
  if (a < 0 || b < 0) throw std::invalid_argument("scene has no pliers_handle_a/b geoms");
  const Eigen::Map<const Eigen::Vector3d> pa(world.data()->geom_xpos + 3 * a);
  const Eigen::Map<const Eigen::Vector3d> pb(world.data()->geom_xpos + 3 * b);
  const Eigen::Matrix3d R_WB = world.BodyPose(world.BodyId("pliers")).linear();
  const Eigen::Vector3d y = R_WB.col(1), z(0, 0, -1);
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() << y.cross(z), y, z;
  X_WT.translation() = 0.5 * (pa + pb);
  return X_WT;
}

// ideal perception: what a perfect blob detector would report for each handle, from the
// true camera and the handle's geometry (centre of the top face, long axis)
std::vector<Blob> IdealBlobs(const World& world, const CameraModel& camera) {
  const mjModel* m = world.model();
  std::vector<Blob> blobs;
  for (const char* name : {"pliers_handle_a", "pliers_handle_b"}) {
    const int g = mj_name2id(m, mjOBJ_GEOM, name);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(world.data()->geom_xmat + 9 * g);
    const Eigen::Map<const Eigen::Vector3d> p(world.data()->geom_xpos + 3 * g);
    const double* size = m->geom_size + 3 * g;
    const Eigen::Vector3d top = p + R.col(2) * size[2];
    const Eigen::Vector3d end_a = top + R.col(0) * size[0], end_b = top - R.col(0) * size[0];
    Blob b;
    if (camera.ToCamera(end_a).z() <= 0 || camera.ToCamera(end_b).z() <= 0) continue;   // behind
    b.centroid = camera.ProjectWorld(top);
    const Eigen::Vector2d a = camera.ProjectWorld(end_a), e = camera.ProjectWorld(end_b);
    const Eigen::Vector2d d = a - e;
    b.axis_angle = WrapLineAngle(std::atan2(d.y(), d.x()));
    b.theta = WrapLineAngle(b.axis_angle - M_PI / 2);
    b.area_px = d.norm() * 2 * size[1] * camera.intrinsics.fv / camera.ToCamera(top).z();
    b.elongation = size[0] / size[1];
    b.axis_reliable = true;
    const int w = camera.intrinsics.width, h = camera.intrinsics.height;
    for (const Eigen::Vector2d& q : {a, e}) {
      if (q.x() < 0 || q.y() < 0 || q.x() > w - 1 || q.y() > h - 1) b.touches_border = true;
    }
    blobs.push_back(b);
  }
  return blobs;
}

Eigen::Isometry3d StartPose(const EpisodeConfig& config, const Eigen::Isometry3d& X_WT) {
  const StartPoseConfig& s = config.start;
  double angle_deg = s.rotation_deg;
  Eigen::Vector3d axis = s.axis_T, offset = s.offset_E;
  if (s.sampled) {
    // a stream of its own, so the start does not move when the calibration noise changes
    std::seed_seq seq{static_cast<uint32_t>(s.seed), static_cast<uint32_t>(s.seed >> 32), 0x5747u};
    std::mt19937_64 rng(seq);
    std::uniform_real_distribution<double> spread(-1, 1);
    std::normal_distribution<double> tilt(0, s.axis_tilt);
    angle_deg = (s.rotation_deg + s.rotation_spread_deg * spread(rng)) * (spread(rng) < 0 ? -1 : 1);
    axis = Eigen::Vector3d(tilt(rng), tilt(rng), 1);
    offset = s.offset_spread_m * Eigen::Vector3d(spread(rng), spread(rng), spread(rng));
  }
  Eigen::Isometry3d X = X_WT;
  X.rotate(Eigen::AngleAxisd(angle_deg * M_PI / 180, axis.normalized()));
  X.translate(Eigen::Vector3d(0, 0, -config.goal_distance_m));
  X.translate(offset);
  return X;
}

// the largest distance of each blob's image trajectory from its start-to-end chord, over
// the chord's length, averaged over cameras and blobs (0 = a straight line)
double MaxDeviationRatio(const std::vector<CycleRecord>& trace) {
  if (trace.size() < 2) return 0;
  const int points = static_cast<int>(trace.front().image_features.size() / 3);
  double sum = 0;
  for (int j = 0; j < points; ++j) {
    const Eigen::Vector2d a = trace.front().image_features.segment<2>(3 * j);
    const Eigen::Vector2d b = trace.back().image_features.segment<2>(3 * j);
    const double chord = (b - a).norm();
    if (chord < 1e-9) continue;
    const Eigen::Vector2d along = (b - a) / chord;
    double deviation = 0;
    for (const CycleRecord& c : trace) {
      const Eigen::Vector2d d = c.image_features.segment<2>(3 * j) - a;
      deviation = std::max(deviation, std::abs(d.x() * along.y() - d.y() * along.x()));
    }
    sum += deviation / chord;
  }
  return sum / points;
}

// blob trajectories' chord over path length, averaged over cameras and blobs
double Straightness(const std::vector<CycleRecord>& trace) {
  if (trace.size() < 2) return 1;
  const int points = static_cast<int>(trace.front().image_features.size() / 3);
  double sum = 0;
  for (int j = 0; j < points; ++j) {
    double path = 0;
    for (size_t k = 1; k < trace.size(); ++k) {
      path += (trace[k].image_features.segment<2>(3 * j) -
               trace[k - 1].image_features.segment<2>(3 * j)).norm();
    }
    const double chord = (trace.back().image_features.segment<2>(3 * j) -
                          trace.front().image_features.segment<2>(3 * j)).norm();
    sum += path > 1e-9 ? chord / path : 1;
  }
  return sum / points;
}

void MaxImageErrors(const Eigen::VectorXd& e, double* px, double* deg, double* rms_px) {
  *px = *deg = 0;
  double sq = 0;
  int n = 0;
  for (int i = 0; i < e.size(); ++i) {
    if (i % 3 == 2) {
      *deg = std::max(*deg, std::abs(e[i]) * 180 / M_PI);
    } else {
      *px = std::max(*px, std::abs(e[i]));
      sq += e[i] * e[i];
      ++n;
    }
  }
  *rms_px = n ? std::sqrt(sq / n) : 0;
}

}  // namespace

void StartPoseConfig::Validate() const {
  Require(rotation_deg >= 0 && rotation_deg <= 90,
          "start rotation_deg " + std::to_string(rotation_deg) + " is out of range [0, 90]");
  Require(axis_T.allFinite() && axis_T.norm() > 1e-9, "start axis must be a non-zero vector");
  Require(offset_E.allFinite() && offset_E.norm() <= 0.3,
          "start offset must be finite and at most 0.3 m");
  Require(rotation_spread_deg >= 0 && rotation_spread_deg <= 45,
          "start rotation_spread_deg is out of range [0, 45]");
  Require(axis_tilt >= 0 && axis_tilt <= 2, "start axis_tilt is out of range [0, 2]");
  Require(offset_spread_m >= 0 && offset_spread_m <= 0.1,
          "start offset_spread_m is out of range [0, 0.1]");
}

void HeadTaskConfig::Validate() const {
  servo.Validate();
  if (!TcpServoLaws().Has(servo.name)) {
    throw std::invalid_argument("unknown TCP servo law '" + servo.name + "' (known: " +
                                TcpServoLaws().Names() + ")");
  }
  Require(head.zoom >= StereoHead::kMinZoom && head.zoom <= StereoHead::kMaxZoom,
          "head zoom " + std::to_string(head.zoom) + " is out of range [0.5, 4]");
  calibration.Validate();
  Require(axis_near_x_m > axis_far_x_m + 0.05 && axis_near_x_m <= 1.2 && axis_far_x_m >= 0.3,
          "the optical-axis planes need 1.2 >= axis_near_x_m > axis_far_x_m + 0.05 >= 0.35 m");
  Require(axis_start_offset_m.allFinite() && axis_start_offset_m.norm() <= 0.2,
          "axis_start_offset_m must be finite and at most 0.2 m");
  Require(axis_camera == "left" || axis_camera == "right" || axis_camera == "both",
          "unknown axis_camera '" + axis_camera + "' (known: left, right, both)");
  Require(peg == "cylinder" || peg == "cuboid", "unknown peg '" + peg + "' (known: cylinder, cuboid)");
  Require(hole.empty() || hole == "circle" || hole == "square" || hole == "rectangle" || hole == "cross",
          "unknown hole '" + hole + "' (known: circle, square, rectangle, cross, or empty to inspect)");
  Require(approach_height_m >= 0.01 && approach_height_m <= 0.2,
          "approach_height_m " + std::to_string(approach_height_m) + " is out of range [0.01, 0.2]");
  Require(align_height_m >= 0 && align_height_m < approach_height_m,
          "align_height_m must be in [0, approach_height_m)");
  Require(insert_depth_m >= 0.002 && insert_depth_m <= 0.025,
          "insert_depth_m " + std::to_string(insert_depth_m) + " is out of range [0.002, 0.025]");
  Require(insert_start_offset_m.allFinite() && insert_start_offset_m.norm() <= 0.3 &&
              insert_start_offset_m.z() >= approach_height_m,
          "insert_start_offset_m must be finite, at most 0.3 m, and start at least "
          "approach_height_m above the board");
  Require(std::abs(insert_start_yaw_deg) <= 30,
          "insert_start_yaw_deg " + std::to_string(insert_start_yaw_deg) + " is out of range [-30, 30]");
  Require(inspection_camera == "left" || inspection_camera == "right",
          "unknown inspection_camera '" + inspection_camera + "' (known: left, right)");
  Require(inspection_start_distance_m >= 0.3 && inspection_start_distance_m <= 1.2,
          "inspection_start_distance_m is out of range [0.3, 1.2]");
  Require(inspection_finger_width > 0.02 && inspection_finger_width < 0.5,
          "inspection_finger_width (of the image width) is out of range (0.02, 0.5)");
  Require(std::abs(inspection_start_roll_deg) <= 45, "inspection_start_roll_deg is out of range [-45, 45]");
  Require(max_cycles_per_phase >= 1 && max_cycles_per_phase <= 100000,
          "max_cycles_per_phase is out of range [1, 100000]");
}

void EpisodeConfig::Validate() const {
  bool known = false;
  std::string names;
  for (const std::string& s : ScenarioNames()) {
    known |= s == scenario;
    names += (names.empty() ? "" : ", ") + s;
  }
  Require(known, "unknown scenario '" + scenario + "' (known: " + names + ")");
  if (IsHeadScenario(scenario)) {
    head_task.Validate();
    Require(perception == "rendered", "scenario " + scenario +
                                          " needs rendered perception (ideal exists for pliers only)");
  } else {
    controller.Validate();
  }
  calibration_noise.Validate();
  blobs.color.Validate();
  start.Validate();
  Require(goal_distance_m >= 0.15 && goal_distance_m <= 0.8,
          "goal_distance_m " + std::to_string(goal_distance_m) + " is out of range [0.15, 0.8]");
  Require(control_rate_hz >= 1 && control_rate_hz <= 500,
          "control_rate_hz " + std::to_string(control_rate_hz) + " is out of range [1, 500]");
  Require(timeout_s > 0 && timeout_s <= 3600,
          "timeout_s " + std::to_string(timeout_s) + " is out of range (0, 3600]");
  Require(converged_px > 0 && converged_deg > 0 && converged_cycles >= 1,
          "convergence thresholds must be positive");
  Require(diverged_factor > 1, "diverged_factor must exceed 1");
  Require(joint_limit_cycles >= 1, "joint_limit_cycles must be at least 1");
  Require(width >= 32 && width <= 4096 && height >= 32 && height <= 4096,
          "image size " + std::to_string(width) + "x" + std::to_string(height) +
              " is out of range (32..4096)");
  Require(multisamples >= 0 && multisamples <= 16,
          "multisamples " + std::to_string(multisamples) + " is out of range [0, 16]");
  Require(max_blob_jump_px > 0, "max_blob_jump_px must be positive");
  Require(perception == "rendered" || perception == "ideal",
          "unknown perception '" + perception + "' (known: rendered, ideal)");
}

std::vector<std::string> ScenarioNames() {
  return {"pliers", "optical_axis", "inspection", "peg_in_hole"};
}

EpisodeConfig ScenarioDefaults(const std::string& scenario) {
  EpisodeConfig c;
  c.scenario = scenario;
  if (IsHeadScenario(scenario)) {
    c.width = 1280;
    c.height = 960;
    c.multisamples = 4;
    c.timeout_s = 600;
  }
  c.Validate();
  return c;
}

double ControlPeriod(const EpisodeConfig& config) {
  constexpr double kTimestep = 0.002;   // every scene's <option timestep>
  return std::max(1.0, std::round(1.0 / (config.control_rate_hz * kTimestep))) * kTimestep;
}

EpisodeRecord RunEpisode(const EpisodeConfig& config, Renderer* renderer, const FrameSink& sink) {
  config.Validate();
  const auto wall_start = Clock::now();
  const bool rendered = config.perception == "rendered";
  if (rendered && !renderer) throw std::invalid_argument("rendered perception needs a renderer");
  if (rendered && (renderer->options().width != config.width ||
                   renderer->options().height != config.height ||
                   renderer->options().multisamples != config.multisamples)) {
    throw std::invalid_argument("renderer is " + std::to_string(renderer->options().width) + "x" +
                                std::to_string(renderer->options().height) + " with " +
                                std::to_string(renderer->options().multisamples) +
                                " samples but the episode asks for " + std::to_string(config.width) +
                                "x" + std::to_string(config.height) + " with " +
                                std::to_string(config.multisamples));
  }
  if (IsHeadScenario(config.scenario)) return RunHeadTaskEpisode(config, *renderer, sink);
  // the law's Δt is the control period actually run (whole physics steps)
  ControllerConfig controller_config = config.controller;
  controller_config.control_period_s = ControlPeriod(config);
  const std::unique_ptr<Controller> controller = Controllers().Create(controller_config);
  const SceneInfo& scene = FindScene("pliers");
  const RigInfo& rig = FindRig(scene, "eye_in_hand");
  std::unique_ptr<World> world = World::Load(ModelPath(scene));
  world->ResetToKeyframe(scene.keyframe);
  ArmConfig arm_config;
  arm_config.tool_site = "eye_in_hand_E";
  Arm arm(*world, arm_config);
  const int cameras[2] = {world->CameraId(rig.left_camera), world->CameraId(rig.right_camera)};
  // one camera's blobs in the world's current state (and the view, when rendered)
  auto perceive = [&](int c, cv::Mat* view, double* render_ms) {
    if (!rendered) {
      return IdealBlobs(*world, ReadCamera(*world, c == kLeft ? rig.left_camera : rig.right_camera,
                                           config.width, config.height));
    }
    const auto t0 = Clock::now();
    *view = renderer->Render(*world, cameras[c]).bgr;
    *render_ms += MsSince(t0);
    return DetectBlobs(*view, config.blobs);
  };

  EpisodeRecord record;
  EpisodeMetrics& metrics = record.metrics;
  auto finish = [&](const std::string& reason, const std::string& detail) {
    metrics.reason = reason;
    metrics.reason_detail = detail;
    metrics.converged = reason == "converged";
    metrics.image_straightness = Straightness(record.trace);
    metrics.image_max_deviation = MaxDeviationRatio(record.trace);
    metrics.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
    return record;
  };

  // the goal: the rig above the target centre, optical axes along its normal
  const Eigen::Isometry3d X_WT = PliersTargetFrame(*world);
  Eigen::Isometry3d X_WE_goal = X_WT;
  X_WE_goal.translate(Eigen::Vector3d(0, 0, -config.goal_distance_m));
  const Eigen::VectorXd q_home = arm.JointPositions();
  Eigen::VectorXd q_goal, q_start;
  if (!arm.SolveInverseKinematics(X_WE_goal, q_home, &q_goal)) {
    return finish("unreachable", "no joint configuration reaches the goal pose");
  }

  // desired features: rendered and perceived at the goal
  std::vector<Blob> desired[2];
  cv::Mat goal_views[2];
  for (int c = 0; c < 2; ++c) {
    double unused_ms = 0;
    desired[c] = CanonicalOrder(perceive(c, &goal_views[c], &unused_ms));
    if (desired[c].size() != 2) {
      return finish("features_lost", std::string(c == kLeft ? "left" : "right") + " camera sees " +
                                         std::to_string(desired[c].size()) +
                                         " blobs at the goal, 2 expected");
    }
  }
  record.true_calibration = TrueCalibration(*world, rig, arm_config.tool_site, config.width, config.height);
  record.believed_calibration =
      PerturbCalibration(record.true_calibration, config.calibration_noise, config.seed);
  const StereoCalibration& believed = record.believed_calibration;
  const StereoBlobObservation desired_observation =
      MakeStereoBlobObservation(desired[kLeft], desired[kRight], believed);
  record.desired_image_features = StackImageFeatures(desired_observation);
  record.desired_features = controller->Features(desired_observation);

  // the start
  if (!arm.SolveInverseKinematics(StartPose(config, X_WT), q_goal, &q_start)) {
    return finish("unreachable", "no joint configuration reaches the start pose");
  }
  world->ResetToKeyframe(scene.keyframe);
  world->SetJointPositions(arm_config.joints, q_start);
  arm.Stop();

  const double period = ControlPeriod(config);
  const int substeps = static_cast<int>(std::lround(period / world->timestep()));
  BlobTracker trackers[2] = {BlobTracker(2, config.max_blob_jump_px),
                             BlobTracker(2, config.max_blob_jump_px)};
  int converged_streak = 0, guard_streak = 0;
  double initial_rms_px = 0;
  StageTimes sum_times;
  Eigen::Vector3d last_p = arm.ToolPose().translation();

  for (int k = 0;; ++k) {
    metrics.iterations = k;
    metrics.sim_time_s = world->time();
    if (world->time() > config.timeout_s) {
      return finish("timeout", "no convergence within " + std::to_string(config.timeout_s) + " s");
    }
    CycleRecord cycle;
    cycle.k = k;
    cycle.t_s = world->time();

    auto t0 = Clock::now();
    cv::Mat views[2];
    std::vector<Blob> seen[2];
    for (int c = 0; c < 2; ++c) seen[c] = perceive(c, &views[c], &cycle.times.render_ms);
    TrackResult tracked[2];
    for (int c = 0; c < 2; ++c) tracked[c] = trackers[c].Update(seen[c]);
    cycle.times.perception_ms = MsSince(t0) - cycle.times.render_ms;
    if (sink && rendered) {
      sink({&views[0], &views[1], {&tracked[0].blobs, &tracked[1].blobs},
            {&desired[0], &desired[1]}, k, {}, {}});
    }
    for (int c = 0; c < 2; ++c) {
      if (tracked[c].status != TrackStatus::kOk) {
        return finish("features_lost", std::string(c == kLeft ? "left" : "right") + " camera: " +
                                           TrackStatusName(tracked[c].status) + ", " +
                                           tracked[c].detail);
      }
    }

    t0 = Clock::now();
    const StereoBlobObservation observation =
        MakeStereoBlobObservation(tracked[kLeft].blobs, tracked[kRight].blobs, believed);
    const ControlStep step = controller->Compute(observation, desired_observation, believed);
    cycle.times.control_ms = MsSince(t0);

    cycle.image_features = StackImageFeatures(observation);
    cycle.image_error = ImageFeatureError(cycle.image_features, record.desired_image_features);
    cycle.error = step.error;
    cycle.twist_E = step.twist_E;
    cycle.rank = step.rank;
    cycle.condition = step.condition;
    const Eigen::Isometry3d X_WE = arm.ToolPose();
    cycle.p_WE = X_WE.translation();
    cycle.r_WE = RotationLog(X_WE.linear());
    metrics.path_length_m += (cycle.p_WE - last_p).norm();
    last_p = cycle.p_WE;

    double px, deg, rms_px;
    MaxImageErrors(cycle.image_error, &px, &deg, &rms_px);
    if (k == 0) {
      initial_rms_px = rms_px;
      metrics.initial_feature_error_px = px;
    }
    metrics.final_feature_error_px = px;
    metrics.final_feature_error_deg = deg;
    const Eigen::Isometry3d X_goal_E = X_WE_goal.inverse() * X_WE;
    metrics.final_position_error_mm = 1e3 * X_goal_E.translation().norm();
    metrics.final_rotation_error_deg = RotationLog(X_goal_E.linear()).norm() * 180 / M_PI;
    metrics.min_rank = std::min<double>(metrics.min_rank, step.rank);
    metrics.max_condition = std::max(metrics.max_condition, step.condition);

    if (!step.twist_E.allFinite() || !cycle.image_features.allFinite()) {
      record.trace.push_back(cycle);
      return finish("diverged", "NaN in the features or the commanded twist");
    }
    converged_streak = px < config.converged_px && deg < config.converged_deg ? converged_streak + 1 : 0;
    if (converged_streak >= config.converged_cycles) {
      arm.Stop();
      record.trace.push_back(cycle);
      return finish("converged", "image error below " + std::to_string(config.converged_px) +
                                     " px and " + std::to_string(config.converged_deg) + " deg for " +
                                     std::to_string(config.converged_cycles) + " cycles");
    }
    if (k > 10 && rms_px > config.diverged_factor * std::max(initial_rms_px, 1.0)) {
      record.trace.push_back(cycle);
      return finish("diverged", "RMS image error " + std::to_string(rms_px) + " px exceeds " +
                                    std::to_string(config.diverged_factor) + " x the initial " +
                                    std::to_string(initial_rms_px) + " px");
    }

    t0 = Clock::now();
    const ArmCommand command = arm.CommandTwist(step.twist_E, period);
    cycle.speed_scale = command.speed_scale;
    cycle.limit_guard = command.limit_guard_active;
    guard_streak = command.limit_guard_active ? guard_streak + 1 : 0;
    world->Step(substeps);
    cycle.times.physics_ms = MsSince(t0);
    metrics.peak_linear_velocity_mps =
        std::max(metrics.peak_linear_velocity_mps, step.twist_E.head<3>().norm());
    metrics.peak_angular_velocity_radps =
        std::max(metrics.peak_angular_velocity_radps, step.twist_E.tail<3>().norm());
    sum_times.render_ms += cycle.times.render_ms;
    sum_times.perception_ms += cycle.times.perception_ms;
    sum_times.control_ms += cycle.times.control_ms;
    sum_times.physics_ms += cycle.times.physics_ms;
    const double n = k + 1;
    metrics.mean_times = {sum_times.render_ms / n, sum_times.perception_ms / n,
                          sum_times.control_ms / n, sum_times.physics_ms / n};
    record.trace.push_back(cycle);

    if (!world->Warnings().empty()) {
      return finish("diverged", "MuJoCo warning: " + world->Warnings().front());
    }
    if (guard_streak >= config.joint_limit_cycles) {
      return finish("joint_limit", "the joint-range guard held the arm for " +
                                       std::to_string(guard_streak) + " cycles");
    }
  }
}

}  // namespace servobench
