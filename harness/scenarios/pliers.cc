// pliers (Cervera et al.): the eye-in-hand PA-10 servoes onto the two orange handles of a
// pair of pliers on the floor, by any twist law, from a start rotated about an axis
// through the target. The goal is the rig goal_distance_m above the pliers' centre,
// optical axes along the floor normal; s* is perceived there.

#include <cmath>
#include <memory>
#include <random>

#include "controllers/blob2d.h"
#include "geometry/path.h"
#include "harness/arm.h"
#include "harness/blob_observation.h"
#include "harness/calibration.h"
#include "harness/camera.h"
#include "harness/scenario.h"
#include "harness/scenes.h"
#include "harness/servo_loop.h"
#include "perception/blob_tracker.h"
#include "perception/windowed_blobs.h"

namespace servobench {
namespace {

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

  template <typename V>
  void Describe(V& v) {
    v("rotation_deg", rotation_deg, "start rotation about axis_T, deg (sampled: the angle's centre); [0, 90]");
    v.Alias("axis", "axis_T");   // the sweep specs' short names
    v("axis_T", axis_T, "rotation axis in the target frame T (z: the goal's optical axis), normalised; (-inf, inf), not all zero");
    v.Alias("offset", "offset_E");
    v("offset_E", offset_E, "then a translation of the end effector in E, m; [-0.3, 0.3], norm at most 0.3");
    v("sampled", sampled, "draw the start from seed: angle around rotation_deg, axis and offset from the spreads below");
    v("seed", seed, "seed of the sampled start; [0, inf)");
    v("rotation_spread_deg", rotation_spread_deg, "sampled: angle uniform in rotation_deg ± this, random sign, deg; [0, 45]");
    v("axis_tilt", axis_tilt, "sampled: σ of the axis' x and y (its z is 1); [0, 2]");
    v("offset_spread_m", offset_spread_m, "sampled: offset uniform in ± this per axis, m; [0, 0.1]");
  }
  void Validate() const {
    Require(axis_T.norm() > 1e-9, "start axis_T must be a non-zero vector");
    Require(offset_E.norm() <= 0.3, "start offset_E must be at most 0.3 m");
  }
};

// the pliers' target frame T: origin midway between the handle centres, z down (the goal's
// optical axes), y along the pliers' axis towards the handles' ends
Eigen::Isometry3d PliersTargetFrame(const World& world) {
  const Eigen::Vector3d pa = world.GeomPose(world.GeomId("pliers_handle_a")).translation();
  const Eigen::Vector3d pb = world.GeomPose(world.GeomId("pliers_handle_b")).translation();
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
  std::vector<Blob> blobs;
  for (const char* name : {"pliers_handle_a", "pliers_handle_b"}) {
    const int g = world.GeomId(name);
    const Eigen::Isometry3d X_WG = world.GeomPose(g);
    const Eigen::Matrix3d R = X_WG.linear();
    const Eigen::Vector3d size = world.GeomSize(g);
    const Eigen::Vector3d top = X_WG.translation() + R.col(2) * size[2];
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

Json ToJson3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

class PliersScenario : public Scenario {
 public:
  struct Params {
    StartPoseConfig start;
    double goal_distance_m = 0.30;       // end effector to target centre at the goal
    std::string calibration = "coarse";  // the name of the noise (a preset's, or the spec's)
    CalibrationNoise calibration_noise = CalibrationPreset("coarse");
    BlobOptions blobs;
    double max_blob_jump_px = 40;        // the tracker's largest move between cycles

    template <typename V>
    void Describe(V& v) {
      v("start", start);
      v("goal_distance_m", goal_distance_m, "end effector to the target's centre at the goal, m; [0.15, 0.8]");
      v("calibration", calibration, "the name of the calibration noise: a preset's (exact, coarse) or the spec's own");
      v("calibration_noise", calibration_noise);
      v("blobs", blobs);
      v("max_blob_jump_px", max_blob_jump_px, "the blob tracker's largest centroid move between cycles, px; (0, 1000]");
    }
    void Validate() const {
      start.Validate();
      blobs.Validate();
    }
  };
  static constexpr CommandKind kCommand = CommandKind::kTwist;
  static constexpr const char* kDefaultController = "";
  static constexpr bool kIdealPerception = true;
  static void LoopDefaults(LoopConfig*) {}
  // the noise's name, and where the name is a preset's, how the noise differs from it
  static std::string GroupLabel(const Params& p) { return CalibrationLabel(p.calibration, p.calibration_noise); }
  static std::set<std::string> Labelled() { return {"calibration", "calibration_noise"}; }
  static std::vector<SpecAxis> SpecAxes();
  static std::vector<FlagAlias> Flags() {
    std::vector<FlagAlias> flags = SampledStartFlags();
    flags.push_back(CalibrationFlag());
    flags.push_back(PathFlag("--start-rotation", "scenario_params.start.rotation_deg", "start rotation in deg (default 45)"));
    flags.push_back(VectorFlag("--start-axis", "scenario_params.start.axis_T", 3,
                               "rotation axis X Y Z in the target frame (z: the goal's optical axis)"));
    flags.push_back(VectorFlag("--start-offset", "scenario_params.start.offset_E", 3, "offset X Y Z (m) in E after the rotation"));
    return flags;
  }
  // the seed draws the calibration noise, and nothing else (the start has its own)
  static bool DrawsFromSeed(const Params& p) { return !p.calibration_noise.IsZero(); }
  // the stereo rig's two cameras, each seeing the two handles as oriented blobs
  static Observables ObservablesOf(const Params&) { return {2, 2, true, false}; }
  // Cervera et al.'s Fig. 6/7: the blobs' errors, the twist, the image and tool paths
  static std::vector<std::string> Figures() { return {"oriented_blobs"}; }
  // Cervera et al.'s comparison of the 2D and 3D laws: the image paths' straightness
  static std::vector<std::string> HeadlineMetrics() {
    return {"image_straightness", "image_max_deviation", "final_position_error_mm", "final_rotation_error_deg"};
  }

  PliersScenario(const EpisodeConfig& config, const Params& params) : config_(config), params_(params) {}
  Next Initialize(ServoLoop& loop) override;
  void Judge(ServoLoop& loop) override;

 private:
  class Phase;
  Eigen::Isometry3d StartPose(const Eigen::Isometry3d& X_WT) const;
  std::vector<Blob> Perceive(ServoLoop& loop, int c, cv::Mat* view, cv::Mat* depth_m,
                             WindowedBlobDetector* detector = nullptr) const;
  const EpisodeConfig& config_;
  Params params_;
  Eigen::Isometry3d X_WE_goal_ = Eigen::Isometry3d::Identity();
  const RigInfo* rig_ = nullptr;
  int cameras_[2] = {-1, -1};
  // what the servo phase is given: the goal's blobs and features, the believed calibration
  std::vector<Blob> desired_blobs_[2];
  StereoBlobObservation desired_;
  Eigen::VectorXd desired_rad_;
  StereoCalibration believed_;
};

Eigen::Isometry3d PliersScenario::StartPose(const Eigen::Isometry3d& X_WT) const {
  const StartPoseConfig& s = params_.start;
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
  X.translate(Eigen::Vector3d(0, 0, -params_.goal_distance_m));
  X.translate(offset);
  return X;
}

// one camera's blobs in the world's current state (and the view, when rendered, with its
// depth where the law declares it): through
// the detector where one is given (its window around the last frame's blobs gives the same
// blobs as the whole image, faster), else from the whole image
std::vector<Blob> PliersScenario::Perceive(ServoLoop& loop, int c, cv::Mat* view, cv::Mat* depth_m,
                                           WindowedBlobDetector* detector) const {
  const LoopConfig& L = loop.loop();
  if (!loop.rendered()) {
    return IdealBlobs(loop.world(), ReadCamera(loop.world(), c == kLeft ? rig_->left_camera : rig_->right_camera,
                                               L.width, L.height));
  }
  *view = loop.Render(cameras_[c], depth_m);
  return detector ? detector->Detect(*view) : DetectBlobs(*view, params_.blobs);
}

// each cycle: both cameras' blobs, tracked and labelled, as the twist law sees them
class PliersScenario::Phase : public TwistPhase {
 public:
  Phase(PliersScenario& s, ServoLoop& loop, const Controller& law, const StereoBlobObservation& desired,
        const StereoCalibration& believed, const Eigen::VectorXd& desired_rad, const std::vector<Blob> desired_blobs[2])
      : TwistPhase("", loop, law, desired, believed),
        scenario_(s),
        desired_rad_(desired_rad),
        desired_blobs_(desired_blobs),
        detectors_{WindowedBlobDetector(s.params_.blobs), WindowedBlobDetector(s.params_.blobs)},
        trackers_{BlobTracker(2, s.params_.max_blob_jump_px), BlobTracker(2, s.params_.max_blob_jump_px)} {}

  MaybeEnd SeeBlobs(BlobSight* sight) override {
    TrackResult tracked[2];
    for (int c = 0; c < 2; ++c) {
      tracked[c] = trackers_[c].Update(scenario_.Perceive(loop_, c, &sight->views[c], &sight->depth_m[c], &detectors_[c]));
      sight->blobs[c] = tracked[c].blobs;
    }
    loop_.Show({&sight->views[0], &sight->views[1], {&tracked[0].blobs, &tracked[1].blobs},
                {&desired_blobs_[0], &desired_blobs_[1]}, static_cast<int>(loop_.record().trace.size()), {}, {}});
    for (int c = 0; c < 2; ++c) {
      if (tracked[c].status != TrackStatus::kOk) {
        return EpisodeEnd{"features_lost", std::string(c == kLeft ? "left" : "right") + " camera: " +
                                               TrackStatusName(tracked[c].status) + ", " + tracked[c].detail};
      }
    }
    return std::nullopt;
  }

  StereoBlobObservation Observation(const BlobSight& sight, Measurement* m) override {
    StereoBlobObservation o = MakeStereoBlobObservation(sight.blobs[kLeft], sight.blobs[kRight], believed_);
    o.oriented_blobs = true;
    *m = BlobMeasurement(o, desired_rad_);
    return o;
  }

 private:
  PliersScenario& scenario_;
  const Eigen::VectorXd& desired_rad_;
  const std::vector<Blob>* desired_blobs_;
  WindowedBlobDetector detectors_[2];   // each camera's blobs near where they were last cycle
  BlobTracker trackers_[2];
};

// the largest distance of each blob's image trajectory from its start-to-end chord, over
// the chord's length, averaged over cameras and blobs (0 = a straight line); and each
// trajectory's chord over its path length, averaged (1 = straight)
void PliersScenario::Judge(ServoLoop& loop) {
  const std::vector<CycleRecord>& trace = loop.record().trace;
  if (trace.empty()) return;   // it never reached its servo
  loop.JudgeGoalPose(X_WE_goal_, params_.goal_distance_m);
  const int points = static_cast<int>(trace.front().image_features.size() / 3);
  double straightness = 0, deviation = 0;
  for (int j = 0; j < points; ++j) {
    std::vector<Eigen::Vector2d> path;
    for (const CycleRecord& c : trace) path.push_back(c.image_features.segment<2>(3 * j));
    straightness += Straightness(path);
    deviation += MaxDeviationRatio(path);
  }
  loop.Metric("image_straightness", points ? straightness / points : 1);
  loop.Metric("image_max_deviation", points ? deviation / points : 0);
}

Next PliersScenario::Initialize(ServoLoop& loop) {
  const SceneInfo& scene = FindScene("pliers");
  rig_ = &FindRig(scene, "eye_in_hand");
  World& world = loop.LoadScene("pliers");
  const Controller& law = loop.law();
  ArmConfig arm_config;
  arm_config.tool_site = "eye_in_hand_E";
  Arm& arm = loop.MakeArm(arm_config);
  cameras_[kLeft] = world.CameraId(rig_->left_camera);
  cameras_[kRight] = world.CameraId(rig_->right_camera);
  const LoopConfig& L = loop.loop();

  // the goal: the rig above the target centre, optical axes along its normal
  const Eigen::Isometry3d X_WT = PliersTargetFrame(world);
  X_WE_goal_ = X_WT;
  X_WE_goal_.translate(Eigen::Vector3d(0, 0, -params_.goal_distance_m));
  const Eigen::VectorXd q_home = arm.JointPositions();
  Eigen::VectorXd q_goal, q_start;
  if (!arm.SolveInverseKinematics(X_WE_goal_, q_home, &q_goal)) {
    return Stop({"unreachable", "no joint configuration reaches the goal pose"});
  }

  // desired features: perceived at the goal (the arm is there after the IK)
  std::vector<Blob>* desired = desired_blobs_;
  BlobSight goal_sight;
  for (int c = 0; c < 2; ++c) {
    desired[c] = CanonicalOrder(Perceive(loop, c, &goal_sight.views[c], &goal_sight.depth_m[c]));
    if (desired[c].size() != 2) {
      return Stop({"features_lost", std::string(c == kLeft ? "left" : "right") + " camera sees " +
                                        std::to_string(desired[c].size()) + " blobs at the goal, 2 expected"});
    }
  }
  const StereoCalibration truth = TrueCalibration(world, *rig_, arm_config.tool_site, L.width, L.height);
  believed_ = PerturbCalibration(truth, params_.calibration_noise, config_.seed);
  const StereoCalibration& believed = believed_;
  desired_ = MakeStereoBlobObservation(desired[kLeft], desired[kRight], believed);
  StereoBlobObservation& desired_observation = desired_;
  desired_observation.oriented_blobs = true;
  // the depth prior: the goal's distance to the target, along the optical axis
  AttachDeclared(loop, goal_sight, params_.goal_distance_m, &desired_observation);
  const Eigen::VectorXd& desired_rad = desired_rad_ = StackImageFeatures(desired_observation);
  EpisodeRecord& record = loop.record();
  record.details["desired"] = {{"image_features", ToJson(BlobMeasurement(desired_observation, desired_rad).features)},
                               {"features", ToJson(law.Features(desired_observation))}};
  record.details["calibration"] = {{"true", CalibrationToJson(truth)}, {"believed", CalibrationToJson(believed)}};

  // the start, as drawn
  const Eigen::Isometry3d X_WE_start = StartPose(X_WT);
  record.details["start"] = {{"p_WE", ToJson3(X_WE_start.translation())},
                             {"r_WE", ToJson3(RotationLog(X_WE_start.linear()))}};
  if (!arm.SolveInverseKinematics(X_WE_start, q_goal, &q_start)) {
    return Stop({"unreachable", "no joint configuration reaches the start pose"});
  }
  world.ResetToKeyframe(scene.keyframe);
  world.SetJointPositions(arm_config.joints, q_start);
  arm.Stop();

  return Then(std::make_unique<Phase>(*this, loop, law, desired_, believed_, desired_rad_, desired_blobs_),
              [loop = &loop, arm = &arm](int) {
                arm->Stop();
                const LoopConfig& done = loop->loop();
                loop->record().metrics.reason_detail = "image error below " + FormatNumber(done.converged_px) +
                                                      " px and " + FormatNumber(done.converged_deg) + " deg for " +
                                                      std::to_string(done.converged_cycles) + " cycles";
                return Done();
              });
}

std::vector<SpecAxis> PliersScenario::SpecAxes() { return {{"calibration", ExpandCalibrationAxis}}; }

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<PliersScenario>(
      "pliers", "Cervera et al.: the eye-in-hand rig onto the pliers' two handles, twist laws"));

}  // namespace

}  // namespace servobench
