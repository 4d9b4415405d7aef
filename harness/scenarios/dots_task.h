#pragma once
// What the two planar-target scenarios share (free_camera.cc: a kinematic camera, no arm;
// dots.cc: the eye-in-hand arm): the target of coloured dots (models/scenes/dots/
// target.xml) laid out from the parameters, start and goal as the target's pose in the
// camera frame (translation in metres and θu in degrees, as ViSP and Corke write them),
// perception of the dots (rendered or ideal), the phase the twist laws run in, and the
// metrics of Gans, Corke & Hutchinson's performance tests.
//
// Frames: W the world; T the target, at the dots' centre with z into the floor (the
// goal's optical axis), x and y along the square's sides; E the rig (or the mono camera):
// z along the optical axis, x to the right, y down.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "config/json_archive.h"
#include "harness/calibration.h"
#include "harness/scenario.h"
#include "harness/scenes.h"
#include "harness/servo_loop.h"
#include "perception/dots.h"

namespace servobench::dots_task {

/// The target's pose in the camera frame E: X_ET.
struct TargetPose {
  Eigen::Vector3d t_m = Eigen::Vector3d(0, 0, 0.5);   // p_ET, metres
  Eigen::Vector3d thetau_deg = Eigen::Vector3d::Zero();   // θu of R_ET, degrees

  template <typename V>
  void Describe(V& v) {
    v("t_m", t_m, "the target's origin in the camera frame E, m; [-2, 3], z in [0.1, 3], (x, y) at most 2 off the axis");
    v("thetau_deg", thetau_deg, "θu of the target's rotation in E, deg; [-180, 180], norm at most 180");
  }
  void Validate(const std::string& what) const;   // throws ConfigError
  Eigen::Isometry3d X_ET() const;
};

/// The start: a given pose, or one drawn around it (a translation uniform in
/// ±offset_spread_m per axis, then a rotation about a uniformly random axis through the
/// target's origin by an angle uniform in [0, rotation_spread_deg]).
struct StartPose : TargetPose {
  bool sampled = false;
  uint64_t seed = 1;   // of the sampled start
  double offset_spread_m = 0.05;
  double rotation_spread_deg = 20;

  template <typename V>
  void Describe(V& v) {
    TargetPose::Describe(v);
    v("sampled", sampled, "draw the start around the pose from seed, by the spreads below");
    v("seed", seed, "seed of the sampled start; [0, inf)");
    v("offset_spread_m", offset_spread_m, "sampled: translation uniform in ± this per axis, m; [0, 0.5]");
    v("rotation_spread_deg", rotation_spread_deg, "sampled: then a turn about a random axis by up to this, deg; [0, 180]");
  }
  void Validate() const;
  /// X_ET at the start, as drawn.
  Eigen::Isometry3d Draw() const;
};

/// The dots, colours in label order (perception/dots.h). "polygon": `count` of them on a
/// regular polygon inscribed in the circle through the corners of a square of side side_m
/// (count 4: that square), the first at the corner (+x, +y) of T. "irregular": the first
/// `count` of six fixed points inside that square, with no symmetry (kIrregularDots_T,
/// in half-sides), for the image-moment laws, whose orientation and out-of-plane
/// invariants a regular polygon leaves undefined.
struct TargetLayout {
  std::string layout = "polygon";
  int count = 4;
  double side_m = 0.1;
  double radius_m = 0.008;
  DotOptions detection;

  template <typename V>
  void Describe(V& v) {
    v("layout", layout, "the dots on a regular polygon, or at fixed points with no symmetry; polygon | irregular");
    v("count", count, "how many dots, on a regular polygon; [3, 6]");
    v("side_m", side_m, "side of the square whose circumcircle the dots lie on, m; [0.02, 0.5], at least 4 radius_m");
    v("radius_m", radius_m, "each dot's radius, m; [0.002, 0.125], at most side_m / 4 (irregular: side_m / 8)");
    v("detection", detection);
  }
  void Validate() const;
  /// The dots' centres on the target's face, in T.
  std::vector<Eigen::Vector3d> Points_T() const;
};

/// The four canonical tasks of Gans, Corke & Hutchinson ("Performance tests for visual
/// servo control systems", IJRR 2003), each a start made from the goal X_ET*:
///   optical_axis_rotation     the camera turned by `amount` degrees about its optical axis
///                             (through the target's origin when the goal centres it);
///   optical_axis_translation  moved back by `amount` metres along its optical axis;
///   perpendicular_rotation    orbited by `amount` degrees about the axis along its y
///                             through the target's origin (it still looks at the target;
///                             the laws' paths back may take the features out of view);
///   general                   `amount` times a turn θu = (15°, −10°, 45°) about the
///                             target's origin, then a move by (0.05, −0.05, −0.15) m (in
///                             the goal's camera frame: back and to the side).
/// "none": the start is `start` as given. A sampled start's spread applies on top.
struct CanonicalTask {
  std::string task = "none";
  double amount = 0;

  template <typename V>
  void Describe(V& v) {
    v("task", task, "a canonical start made from the goal, none: start as given; "
                    "none | optical_axis_rotation | optical_axis_translation | perpendicular_rotation | general, "
                    "with an amount in its range");
    v("amount", amount, "the task's amount: deg for the rotations, m for the translation, a scale for general; "
                        "[-180, 180], narrowed by the task: optical_axis_rotation [-180, 180], "
                        "optical_axis_translation [-1, 2], perpendicular_rotation [-80, 80], general (0, 2]");
  }
  void Validate() const;
  /// X_ET at the start, from the goal's.
  Eigen::Isometry3d Start(const Eigen::Isometry3d& X_ET_goal) const;
  std::string Label() const;   // "optical_axis_rotation(90)"
};

/// Both scenarios' parameters; `camera` "mono" only where there is a mono camera.
struct DotsParams {
  std::string camera = "stereo";   // "stereo": the eye-in-hand rig; "mono": one camera at E
  TargetPose goal;
  StartPose start;
  CanonicalTask canonical;
  TargetLayout target;
  std::string calibration = "exact";
  CalibrationNoise calibration_noise;

  template <typename V>
  void Describe(V& v) {
    v("camera", camera, "the eye-in-hand stereo rig, or one camera at E; stereo | mono, mono only where there is one");
    v("goal", goal);
    v("start", start);
    v("canonical", canonical);
    v("target", target);
    v("calibration", calibration, "the name of the calibration noise: a preset's (exact, coarse) or the spec's own");
    v("calibration_noise", calibration_noise);
  }
  void Validate() const;
  /// X_ET at the start: the canonical task's, or the start's, drawn where sampled.
  Eigen::Isometry3d StartX_ET() const;
};

/// Lays the target out in a loaded dots scene (the unused dots put out of sight) and
/// returns X_WT.
Eigen::Isometry3d PlaceTarget(World& world, const TargetLayout& layout);

/// The textured scenes' lighting (poster, clutter): the scene's light "top" (a directional
/// light) and the headlight that moves with the viewer, as OpenGL's fixed pipeline mixes
/// them (MuJoCo's renderer).
struct Lighting {
  double intensity = 0.6;    // the top light's diffuse intensity
  Eigen::Vector3d direction_W = Eigen::Vector3d(0, 0, -1);   // where it shines, in W
  double ambient = 0.3;      // the headlight's ambient intensity
  double headlight = 0.4;    // the headlight's diffuse intensity

  template <typename V>
  void Describe(V& v) {
    v("intensity", intensity, "the top light's diffuse intensity (grey); [0, 2]");
    v("direction_W", direction_W, "where the top light shines, in W (normalised); [-1, 1], not zero");
    v("ambient", ambient, "the headlight's ambient intensity; [0, 1]");
    v("headlight", headlight, "the headlight's diffuse intensity; [0, 1]");
  }
  void Validate() const;
};
/// Sets a loaded textured scene's lighting.
void Light(World& world, const Lighting& lighting);

/// The cameras a scenario observes through: the rig's two, or the mono camera.
struct DotsCameras {
  RigInfo rig;        // for the true calibration (mono: the one camera twice)
  int count = 2;      // 1 or 2
  int ids[2] = {-1, -1};
};
DotsCameras FindDotsCameras(const World& world, const std::string& camera);

/// The scenario's episode set-up that both share, once the camera is at the goal: the
/// calibration (true, believed), the desired observation perceived there, written into
/// the record's details.
struct DotsEpisode {
  const DotsParams* params = nullptr;
  DotsCameras cameras;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WE_goal = Eigen::Isometry3d::Identity();
  StereoCalibration truth, believed;
  StereoBlobObservation desired;
  Eigen::VectorXd desired_features;   // the image features (px) at the goal
  std::vector<Blob> desired_blobs[2];
  Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();   // the free camera now (RunFreeCamera)
};
/// The episode in a loaded dots scene: the target laid out, the cameras, the goal pose.
DotsEpisode MakeEpisode(World& world, const DotsParams& params);
MaybeEnd PerceiveGoal(ServoLoop& loop, const EpisodeConfig& config, DotsEpisode* episode);

/// One cycle's dots as perception finds them: rendered and detected (or projected, with
/// ideal perception). A dot whose true centre is outside an image ends the episode as
/// features_left_image; one the detector misses, features_lost. detectors: one per
/// camera, each searching near the dots of its last frame; null: the whole images.
MaybeEnd SeeDots(ServoLoop& loop, const DotsEpisode& episode, BlobSight* sight, WindowedDotDetector* detectors = nullptr);
/// The laws' observation of the dots seen: the stereo estimates of the believed
/// calibration, the true points and the target's model.
StereoBlobObservation DotsObservation(const ServoLoop& loop, const DotsEpisode& episode, const BlobSight& sight);

/// (u, v) per dot of each camera, left then right, and their error against the goal's.
Measurement DotsMeasurement(const StereoBlobObservation& o, const Eigen::VectorXd& desired_features);

/// The twist phase of both: the scenario says how a twist is carried out.
class DotsPhase : public TwistPhase {
 public:
  DotsPhase(ServoLoop& loop, const Controller& law, const DotsEpisode& episode,
            std::function<ArmCommand(const Vector6d& twist_E)> move);
  MaybeEnd SeeBlobs(BlobSight* sight) override;
  StereoBlobObservation Observation(const BlobSight& sight, Measurement* m) override;
  ArmCommand Apply(const LawStep& step) override;

 private:
  const DotsEpisode& episode_;
  std::function<ArmCommand(const Vector6d&)> move_;
  std::vector<WindowedDotDetector> detectors_;   // each camera's dots near where they were last cycle
};

/// The metrics of the performance tests, from the trace: the final pose error, the
/// largest feature excursion from the image centre, the largest camera retreat along the
/// optical axis (the target's depth in E beyond both its start and goal depths), the
/// camera path's straightness and largest deviation from its chord.
void Judge(ServoLoop& loop, const DotsEpisode& episode);

/// What the two scenarios' entries share (scenario.h's ScenarioEntryFor reads these);
/// each adds its Params and LoopDefaults.
struct DotsScenarioTraits {
  static constexpr CommandKind kCommand = CommandKind::kTwist;
  static constexpr const char* kDefaultController = "point_ibvs";
  static constexpr bool kIdealPerception = true;
  static std::string GroupLabel(const DotsParams& p);   // camera, canonical task, calibration
  static std::set<std::string> Labelled() { return {"camera", "canonical", "calibration", "calibration_noise"}; }
  static std::vector<SpecAxis> SpecAxes() { return {{"calibration", ExpandCalibrationAxis}}; }
  /// each point's image course per camera, the camera's path
  static std::vector<std::string> Figures() { return {"points"}; }
  // how a point law's path went (Chaumette's canonical tasks: does the camera retreat, do
  // the points leave the view, are the paths straight)
  static std::vector<std::string> HeadlineMetrics() {
    return {"max_camera_retreat_m", "max_feature_excursion_px", "camera_path_straightness"};
  }
  /// --goal-pose, --start-pose, --canonical, --camera, --calibration, the sampled start's.
  static std::vector<FlagAlias> Flags();
  // the seed draws the calibration noise, and nothing else (the start has its own)
  static bool DrawsFromSeed(const DotsParams& p) { return !p.calibration_noise.IsZero(); }
  // the dots, one point each, in one or two cameras; the target's model and true points known
  static Observables ObservablesOf(const DotsParams& p) {
    Observables o{p.camera == "mono" ? 1 : 2, p.target.count, false, true};
    o.regular_polygon = p.target.layout == "polygon";
    return o;
  }
};

/// The free camera's episode in a loaded scene with the mocap body "free_camera" (the
/// flange, E 0.06 m along its z): the camera at the goal, the goal perceived, then at the
/// start, servoing by X_WE ← X_WE · exp(T Δt) each period.
Next RunFreeCamera(ServoLoop& loop, const EpisodeConfig& config, const DotsParams& params, DotsEpisode* episode);
/// The eye-in-hand arm's episode in a loaded scene with the PA-10 (at `keyframe`): goal and
/// start reached by inverse kinematics, the twist carried out by the arm.
Next RunArm(ServoLoop& loop, const std::string& keyframe, const EpisodeConfig& config, const DotsParams& params,
            DotsEpisode* episode);

/// Writes the start as drawn (the target's pose in E) into the record.
void RecordStart(ServoLoop& loop, const Eigen::Isometry3d& X_ET_start);
/// The phase, then, converged, its cycles and time to converge (Judge, from the
/// scenario's Judge, measures the rest however it ended).
Next Servo(ServoLoop& loop, std::unique_ptr<DotsPhase> phase);

}  // namespace servobench::dots_task
