#include "harness/scenarios/dots_task.h"

#include <cmath>
#include <random>

#include "geometry/path.h"
#include "harness/arm.h"
#include "harness/blob_observation.h"
#include "harness/camera.h"
#include "harness/world.h"

namespace servobench::dots_task {
namespace {

// T turned to the floor body's frame B: x kept, y and z flipped (z into the floor)
const Eigen::Matrix3d kR_BT = Eigen::Vector3d(1, -1, -1).asDiagonal();
constexpr double kDotHalfHeight = 0.0005;   // target.xml

Json ToJson3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

void TargetPose::Validate(const std::string& what) const {
  Require(t_m.allFinite() && t_m.z() >= 0.1 && t_m.z() <= 3,
          what + ".t_m: the target must be 0.1 to 3 m ahead of the camera (z), got " + std::to_string(t_m.z()));
  Require(t_m.head<2>().norm() <= 2, what + ".t_m: more than 2 m off the optical axis");
  Require(thetau_deg.allFinite() && thetau_deg.norm() <= 180, what + ".thetau_deg: a rotation of at most 180 degrees");
}

Eigen::Isometry3d TargetPose::X_ET() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = SO3Exp(thetau_deg * M_PI / 180);
  X.translation() = t_m;
  return X;
}

void StartPose::Validate() const {
  TargetPose::Validate("start");
}

Eigen::Isometry3d StartPose::Draw() const {
  Eigen::Isometry3d X_ET = TargetPose::X_ET();
  if (!sampled) return X_ET;
  // a stream of its own: the start does not move when the calibration noise changes
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), 0x646f7473u};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> spread(-1, 1), fraction(0, 1);
  std::normal_distribution<double> normal(0, 1);
  X_ET.translation() += offset_spread_m * Eigen::Vector3d(spread(rng), spread(rng), spread(rng));
  const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
  const double angle = rotation_spread_deg * M_PI / 180 * fraction(rng);
  X_ET.rotate(Eigen::AngleAxisd(angle, axis));   // about the target's origin, in T
  return X_ET;
}

void TargetLayout::Validate() const {
  static_assert(kMaxDots == 6, "target.count's stated range is [3, 6]");
  Require(radius_m <= side_m / 4, "target.radius_m must be at most side_m / 4");
  // the irregular points are 0.64 half-sides apart at the closest: discs of at most a
  // quarter half-side keep a gap between them
  Require(layout == "polygon" || radius_m <= side_m / 8, "target.radius_m: at most side_m / 8 with layout irregular");
}

namespace {
// the irregular layout's points in T, in half-sides: inside the square, no two alike by
// any turn or mirror, and any first three or more of them with distinct second-order
// moments (μ20 ≠ μ02 or μ11 ≠ 0) and non-zero third-order ones
constexpr double kIrregularDots_T[kMaxDots][2] = {{1.0, 0.9},  {-0.9, 0.5},  {-0.6, -0.7},
                                                  {0.7, -0.2}, {0.15, 0.35}, {-0.2, -0.2}};
}  // namespace

std::vector<Eigen::Vector3d> TargetLayout::Points_T() const {
  std::vector<Eigen::Vector3d> points;
  if (layout == "irregular") {
    for (int k = 0; k < count; ++k) {
      points.emplace_back(kIrregularDots_T[k][0] * side_m / 2, kIrregularDots_T[k][1] * side_m / 2, -2 * kDotHalfHeight);
    }
    return points;
  }
  const double r = side_m / std::sqrt(2.0);
  for (int k = 0; k < count; ++k) {
    const double a = M_PI / 4 + 2 * M_PI * k / count;
    points.emplace_back(r * std::cos(a), r * std::sin(a), -2 * kDotHalfHeight);   // the disc's top face
  }
  return points;
}

void CanonicalTask::Validate() const {
  // the stated [-180, 180] and the task's choice are checked as read; the task narrows it
  if (task == "optical_axis_rotation") {
    Require(amount >= -180 && amount <= 180, "canonical.amount: a rotation in [-180, 180] degrees");
  } else if (task == "optical_axis_translation") {
    Require(amount >= -1 && amount <= 2, "canonical.amount: a translation in [-1, 2] m");
  } else if (task == "perpendicular_rotation") {
    Require(amount >= -80 && amount <= 80, "canonical.amount: a rotation in [-80, 80] degrees");
  } else if (task == "general") {
    Require(amount > 0 && amount <= 2, "canonical.amount: a scale in (0, 2]");
  }
}

Eigen::Isometry3d CanonicalTask::Start(const Eigen::Isometry3d& X_ET_goal) const {
  // the camera moved from the goal by X_GS (S: the start frame), so X_ST = X_GS⁻¹ X_GT
  Eigen::Isometry3d X_GS = Eigen::Isometry3d::Identity();
  const double deg = M_PI / 180;
  if (task == "optical_axis_rotation") {
    // about the optical axis through the target's origin (its lateral offset kept)
    const Eigen::Vector3d axis_point(X_ET_goal.translation().x(), X_ET_goal.translation().y(), 0);
    X_GS.translate(axis_point).rotate(Eigen::AngleAxisd(amount * deg, Eigen::Vector3d::UnitZ())).translate(-axis_point);
  } else if (task == "optical_axis_translation") {
    X_GS.translation() = Eigen::Vector3d(0, 0, -amount);
  } else if (task == "perpendicular_rotation") {
    // an orbit: about the axis along the camera's y through the target's origin, so the
    // start still looks at the target and the features leave only on the way
    const Eigen::Vector3d p = X_ET_goal.translation();
    X_GS.translate(p).rotate(Eigen::AngleAxisd(amount * deg, Eigen::Vector3d::UnitY())).translate(-p);
  } else if (task == "general") {
    // turned about the target's origin (so that the start still sees it), then moved
    const Eigen::Vector3d p = X_ET_goal.translation();
    X_GS.translate(p).rotate(SO3Exp(amount * Eigen::Vector3d(15, -10, 45) * M_PI / 180)).translate(-p);
    X_GS.pretranslate(amount * Eigen::Vector3d(0.05, -0.05, -0.15));
  }
  return X_GS.inverse() * X_ET_goal;
}

std::string CanonicalTask::Label() const { return task == "none" ? "none" : task + "(" + FormatNumber(amount) + ")"; }

void DotsParams::Validate() const {
  goal.Validate("goal");
  start.Validate();
  canonical.Validate();
  target.Validate();
}

Eigen::Isometry3d DotsParams::StartX_ET() const {
  if (canonical.task == "none") return start.Draw();
  // the canonical start, with the sampled spread where asked for
  StartPose s = start;
  const Eigen::Isometry3d X = canonical.Start(goal.X_ET());
  s.t_m = X.translation();
  s.thetau_deg = RotationLog(X.linear()) * 180 / M_PI;
  return s.Draw();
}

Eigen::Isometry3d PlaceTarget(World& world, const TargetLayout& layout) {
  const std::vector<Eigen::Vector3d> p_T = layout.Points_T();
  for (int i = 0; i < kMaxDots; ++i) {
    const int g = world.GeomId("dot_" + std::to_string(i));
    // the unused dots under the floor, out of every view
    const Eigen::Vector3d p_BG = i < layout.count
                                     ? Eigen::Vector3d(kR_BT * p_T[i] - Eigen::Vector3d(0, 0, kDotHalfHeight))
                                     : Eigen::Vector3d(0, 0, -1);
    world.SetGeomPlacement(g, p_BG, Eigen::Vector3d(layout.radius_m, kDotHalfHeight, 0));
  }
  world.Forward();
  Eigen::Isometry3d X_WT = world.BodyPose(world.BodyId("dots_target"));
  X_WT.linear() = X_WT.linear() * kR_BT;
  return X_WT;
}

void Lighting::Validate() const {
  Require(direction_W.norm() > 1e-6, "lighting.direction_W must not be zero");
}

void Light(World& world, const Lighting& lighting) {
  world.SetLight(world.LightId("top"), lighting.intensity, lighting.direction_W);
  world.SetHeadlight(lighting.ambient, lighting.headlight);
}

DotsCameras FindDotsCameras(const World& world, const std::string& camera) {
  DotsCameras c;
  if (camera == "mono") {
    if (!world.HasCamera("free_camera_mono")) throw ConfigError("camera mono: this scene has no mono camera (free_camera has)");
    c.rig = {"mono", "free_camera_mono", "free_camera_mono"};
    c.count = 1;
  } else {
    c.rig = {"eye_in_hand", "eye_in_hand_left", "eye_in_hand_right"};
  }
  c.ids[kLeft] = world.CameraId(c.rig.left_camera);
  c.ids[kRight] = world.CameraId(c.rig.right_camera);
  return c;
}

DotsEpisode MakeEpisode(World& world, const DotsParams& params) {
  DotsEpisode e;
  e.params = &params;
  e.cameras = FindDotsCameras(world, params.camera);
  e.X_WT = PlaceTarget(world, params.target);
  e.X_WE_goal = e.X_WT * params.goal.X_ET().inverse();
  return e;
}

MaybeEnd PerceiveGoal(ServoLoop& loop, const EpisodeConfig& config, DotsEpisode* e) {
  const LoopConfig& L = loop.loop();
  e->truth = TrueCalibration(loop.world(), e->cameras.rig, "eye_in_hand_E", L.width, L.height);
  e->believed = PerturbCalibration(e->truth, e->params->calibration_noise, config.seed);
  BlobSight sight;   // the goal's images: unperturbed
  if (MaybeEnd lost = SeeDots(loop, *e, &sight)) return lost;
  e->desired = DotsObservation(loop, *e, sight);
  // the depth prior: the goal's distance to the target along the optical axis
  AttachDeclared(loop, sight, e->params->goal.X_ET().translation().z(), &e->desired);
  for (int c = 0; c < 2; ++c) e->desired_blobs[c] = sight.blobs[c];
  e->desired_features = DotsMeasurement(e->desired, Eigen::VectorXd()).features;
  EpisodeRecord& record = loop.record();
  record.details["desired"] = {{"image_features", ToJson(e->desired_features)}};
  record.details["calibration"] = {{"true", CalibrationToJson(e->truth)}, {"believed", CalibrationToJson(e->believed)}};
  return std::nullopt;
}

MaybeEnd SeeDots(ServoLoop& loop, const DotsEpisode& e, BlobSight* sight, WindowedDotDetector* detectors) {
  const LoopConfig& L = loop.loop();
  const World& world = loop.world();
  const TargetLayout& layout = e.params->target;
  const std::vector<Eigen::Vector3d> p_T = layout.Points_T();
  std::vector<Blob>* blobs = sight->blobs;
  cv::Mat* views = sight->views;
  sight->cameras = e.cameras.count;
  const std::string names[2] = {e.cameras.rig.left_camera, e.cameras.rig.right_camera};
  for (int c = 0; c < e.cameras.count; ++c) {
    const CameraModel camera = ReadCamera(world, names[c], L.width, L.height);
    const std::string which = e.cameras.count == 1 ? "the camera" : c == kLeft ? "the left camera" : "the right camera";
    blobs[c].assign(p_T.size(), Blob{});
    for (size_t i = 0; i < p_T.size(); ++i) {
      const Eigen::Vector3d p_C = camera.ToCamera(e.X_WT * p_T[i]);
      const Eigen::Vector2d uv = p_C.z() > 0 ? camera.intrinsics.Project(p_C) : Eigen::Vector2d(-1, -1);
      if (p_C.z() <= 0 || uv.x() < 0 || uv.y() < 0 || uv.x() > L.width - 1 || uv.y() > L.height - 1) {
        return EpisodeEnd{"features_left_image", "dot " + std::to_string(i) + " (" +
                                                     DotColorName(static_cast<int>(i)) + ") left " + which + "'s image"};
      }
      // ideal perception: the disc's centre projected (its image centroid is within
      // 0.01 px of it at these sizes), and only where a detector could see it: from the
      // target's front, foreshortened to no less than the detector's smallest area
      blobs[c][i].centroid = uv;
      const Eigen::Vector3d n_C = camera.X_WC.linear().transpose() * e.X_WT.linear().col(2);   // into the floor
      const double facing = n_C.dot(p_C.normalized());   // cos of the view's angle to the normal
      blobs[c][i].area_px = M_PI * std::pow(layout.radius_m * camera.intrinsics.fv / p_C.norm(), 2) * facing;
      blobs[c][i].axis_angle = M_PI / 2;   // a disc has no axis: θ = 0 by convention
      if (!loop.rendered() && blobs[c][i].area_px < layout.detection.min_area_px) {
        return EpisodeEnd{"features_lost", which + " sees dot " + std::to_string(i) + " (" +
                                              DotColorName(static_cast<int>(i)) + ") " +
                                              (facing <= 0 ? "from behind the target" : "too small or edge-on") +
                                              " (ideal perception: as a detector would miss it)"};
      }
    }
    if (loop.rendered()) {
      views[c] = loop.Render(e.cameras.ids[c], &sight->depth_m[c]);
      const DotDetection detected =
          detectors ? detectors[c].Detect(views[c]) : DetectDots(views[c], layout.count, layout.detection);
      if (!detected.all_found()) return EpisodeEnd{"features_lost", which + " does not find " + detected.Missing()};
      blobs[c] = detected.dots;
    }
  }
  return std::nullopt;
}

StereoBlobObservation DotsObservation(const ServoLoop& loop, const DotsEpisode& e, const BlobSight& sight) {
  const World& world = loop.world();
  const Eigen::Isometry3d X_WE = world.SitePose(world.SiteId("eye_in_hand_E"));
  const std::vector<Eigen::Vector3d> p_T = e.params->target.Points_T();
  const std::vector<Blob>* blobs = sight.blobs;
  StereoBlobObservation o;
  if (e.cameras.count == 2) {
    o = MakeStereoBlobObservation(blobs[kLeft], blobs[kRight], e.believed);
  } else {
    o.cameras = 1;
    for (const Blob& b : blobs[kLeft]) {
      StereoBlob s;
      s.image[kLeft] = ImageFeatureOf(b);
      o.blobs.push_back(s);
    }
  }
  for (const Eigen::Vector3d& p : p_T) o.true_p_E.push_back(X_WE.inverse() * (e.X_WT * p));
  o.model_T = p_T;
  return o;
}

Measurement DotsMeasurement(const StereoBlobObservation& o, const Eigen::VectorXd& desired_features) {
  const int n = static_cast<int>(o.blobs.size());
  Measurement m;
  m.features.resize(2 * n * o.cameras);
  for (int c = 0; c < o.cameras; ++c) {
    for (int i = 0; i < n; ++i) m.features.segment<2>(2 * (c * n + i)) << o.blobs[i].image[c].u, o.blobs[i].image[c].v;
  }
  m.error = desired_features.size() == m.features.size() ? Eigen::VectorXd(m.features - desired_features)
                                                         : Eigen::VectorXd::Zero(m.features.size());
  m.units.assign(m.features.size(), FeatureUnit::kPixel);
  return m;
}

DotsPhase::DotsPhase(ServoLoop& loop, const Controller& law, const DotsEpisode& episode,
                     std::function<ArmCommand(const Vector6d&)> move)
    : TwistPhase("", loop, law, episode.desired, episode.believed),
      episode_(episode),
      move_(std::move(move)),
      detectors_(2, WindowedDotDetector(episode.params->target.count, episode.params->target.detection)) {}

MaybeEnd DotsPhase::SeeBlobs(BlobSight* sight) { return SeeDots(loop_, episode_, sight, detectors_.data()); }

StereoBlobObservation DotsPhase::Observation(const BlobSight& sight, Measurement* m) {
  const StereoBlobObservation o = DotsObservation(loop_, episode_, sight);
  const int right = episode_.cameras.count == 2 ? kRight : kLeft;
  const cv::Mat* views = sight.views;
  const std::vector<Blob>* blobs = sight.blobs;
  loop_.Show({&views[kLeft], &views[right], {&blobs[kLeft], &blobs[right]},
              {&episode_.desired_blobs[kLeft], &episode_.desired_blobs[right]},
              static_cast<int>(loop_.record().trace.size()), {}, {}});
  *m = DotsMeasurement(o, episode_.desired_features);
  return o;
}

ArmCommand DotsPhase::Apply(const LawStep& step) { return move_(step.twist_E); }

void Judge(ServoLoop& loop, const DotsEpisode& e) {
  const std::vector<CycleRecord>& trace = loop.record().trace;
  if (trace.empty()) return;
  const Eigen::Vector3d p_WT = e.X_WT.translation();
  loop.JudgeGoalPose(e.X_WE_goal, (e.X_WE_goal.inverse() * p_WT).norm());
  const LoopConfig& L = loop.loop();
  const Eigen::Vector2d centre((L.width - 1) / 2.0, (L.height - 1) / 2.0);
  double excursion = 0, deepest = 0;
  std::vector<Eigen::Vector3d> path;
  for (const CycleRecord& c : trace) {
    for (int i = 0; i + 1 < c.image_features.size(); i += 2) {
      excursion = std::max(excursion, (c.image_features.segment<2>(i) - centre).norm());
    }
    // the target's depth along the optical axis: (R_WEᵀ (p_WT − p_WE)).z
    const Eigen::Matrix3d R_WE = SO3Exp(c.r_WE);
    deepest = std::max(deepest, (R_WE.transpose() * (p_WT - c.p_WE)).z());
    path.push_back(c.p_WE);
  }
  const Eigen::Matrix3d R_WE0 = SO3Exp(trace.front().r_WE);
  const double start_depth = (R_WE0.transpose() * (p_WT - trace.front().p_WE)).z();
  const double goal_depth = (e.X_WE_goal.inverse() * p_WT).z();
  loop.Metric("max_feature_excursion_px", excursion);
  loop.Metric("max_camera_retreat_m", std::max(0.0, deepest - std::max(start_depth, goal_depth)));
  // a path's straightness needs a chord: absent where start and end coincide (within
  // 1 mm, e.g. a turn about the optical axis), never a "straight" 1 or 0
  if ((path.back() - path.front()).norm() > 1e-3) {
    loop.Metric("camera_path_straightness", Straightness(path));
    loop.Metric("camera_path_max_deviation", MaxDeviationRatio(path));
  }
}

void RecordStart(ServoLoop& loop, const Eigen::Isometry3d& X_ET_start) {
  loop.record().details["start"] = {{"t_m", ToJson3(X_ET_start.translation())},
                                    {"thetau_deg", ToJson3(RotationLog(X_ET_start.linear()) * 180 / M_PI)}};
}

Next RunFreeCamera(ServoLoop& loop, const EpisodeConfig& config, const DotsParams& params, DotsEpisode* e) {
  World* world = &loop.world();
  const int body = world->BodyId("free_camera");
  *e = MakeEpisode(*world, params);
  loop.UseToolPose([e] { return e->X_WE; });
  auto place = [world, body, e](const Eigen::Isometry3d& X_WE) {
    e->X_WE = X_WE;
    world->SetMocapPose(body, X_WE * Eigen::Translation3d(0, 0, -0.06));
  };
  place(e->X_WE_goal);
  if (MaybeEnd lost = PerceiveGoal(loop, config, e)) return Stop(*lost);

  const Eigen::Isometry3d X_ET_start = params.StartX_ET();
  RecordStart(loop, X_ET_start);
  place(e->X_WT * X_ET_start.inverse());

  const double dt = loop.control_period();
  const int substeps = loop.substeps();
  return Servo(loop, std::make_unique<DotsPhase>(loop, loop.law(), *e, [=](const Vector6d& twist_E) {
    place(e->X_WE * SE3Exp(twist_E * dt));
    world->Step(substeps);   // time goes on; nothing in the scene has dynamics
    return ArmCommand{};
  }));
}

Next RunArm(ServoLoop& loop, const std::string& keyframe, const EpisodeConfig& config, const DotsParams& params,
            DotsEpisode* e) {
  World* world = &loop.world();
  ArmConfig arm_config;
  arm_config.tool_site = "eye_in_hand_E";
  Arm* arm = &loop.MakeArm(arm_config);

  *e = MakeEpisode(*world, params);
  const Eigen::VectorXd q_home = arm->JointPositions();
  Eigen::VectorXd q_goal, q_start;
  if (!arm->SolveInverseKinematics(e->X_WE_goal, q_home, &q_goal)) {
    return Stop({"unreachable", "no joint configuration reaches the goal pose"});
  }
  // the arm is at the goal after the IK
  if (MaybeEnd lost = PerceiveGoal(loop, config, e)) return Stop(*lost);

  const Eigen::Isometry3d X_ET_start = params.StartX_ET();
  RecordStart(loop, X_ET_start);
  if (!arm->SolveInverseKinematics(e->X_WT * X_ET_start.inverse(), q_goal, &q_start)) {
    return Stop({"unreachable", "no joint configuration reaches the start pose"});
  }
  world->ResetToKeyframe(keyframe);
  world->SetJointPositions(arm_config.joints, q_start);
  arm->Stop();

  const double dt = loop.control_period();
  const int substeps = loop.substeps();
  return Servo(loop, std::make_unique<DotsPhase>(loop, loop.law(), *e, [=](const Vector6d& twist_E) {
    const ArmCommand command = arm->CommandTwist(twist_E, dt);
    world->Step(substeps);
    return command;
  }));
}

Next Servo(ServoLoop& loop, std::unique_ptr<DotsPhase> phase) {
  return Then(std::move(phase), [loop = &loop](int cycles) {
    loop->Metric("cycles_to_converge", cycles);
    const std::vector<CycleRecord>& trace = loop->record().trace;
    loop->Metric("time_to_converge_s", trace.back().t_s - trace.front().t_s);   // first to last image
    const LoopConfig& L = loop->loop();
    loop->record().metrics.reason_detail = "every dot within " + FormatNumber(L.converged_px) +
                                           " px of its goal for " + std::to_string(L.converged_cycles) + " cycles";
    return Done();
  });
}

std::vector<FlagAlias> DotsScenarioTraits::Flags() {
  // a pose: t (m) then θu (deg), the target's in the camera frame
  auto pose_flag = [](const std::string& name, const std::string& which) {
    FlagAlias f{name, "the target in the camera frame at the " + which + ": tx ty tz (m) θux θuy θuz (deg)", 6, nullptr};
    f.apply = [name, which](const std::vector<std::string>& v, Json* config) {
      Json& pose = (*config)["scenario_params"][which];
      pose["t_m"] = {FlagNumber(name, v[0]), FlagNumber(name, v[1]), FlagNumber(name, v[2])};
      pose["thetau_deg"] = {FlagNumber(name, v[3]), FlagNumber(name, v[4]), FlagNumber(name, v[5])};
    };
    return f;
  };
  FlagAlias canonical{"--canonical",
                      "a canonical task TASK=AMOUNT (optical_axis_rotation=DEG, optical_axis_translation=M, "
                      "perpendicular_rotation=DEG, general=SCALE)",
                      1, nullptr};
  canonical.apply = [](const std::vector<std::string>& v, Json* config) {
    const size_t eq = v[0].find('=');
    if (eq == std::string::npos) {
      throw ConfigError("--canonical '" + v[0] + "' is not TASK=AMOUNT (e.g. optical_axis_rotation=90)");
    }
    (*config)["scenario_params"]["canonical"] = {{"task", v[0].substr(0, eq)},
                                                 {"amount", FlagNumber("--canonical", v[0].substr(eq + 1))}};
  };
  std::vector<FlagAlias> flags = {pose_flag("--goal-pose", "goal"), pose_flag("--start-pose", "start"), canonical,
                                  PathFlag("--camera", "scenario_params.camera", "mono | stereo (free_camera)"),
                                  CalibrationFlag()};
  for (FlagAlias& f : SampledStartFlags()) flags.push_back(std::move(f));
  return flags;
}

std::string DotsScenarioTraits::GroupLabel(const DotsParams& p) {
  std::string label = "camera=" + p.camera;
  if (p.canonical.task != "none") label += " task=" + p.canonical.Label();
  return label + " " + CalibrationLabel(p.calibration, p.calibration_noise);
}

}  // namespace servobench::dots_task
