#include "harness/servo_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include "controllers/blob2d.h"
#include "controllers/registry.h"
#include "harness/camera.h"
#include "harness/renderer.h"
#include "harness/scenes.h"

namespace servobench {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string Prefix(const ServoPhase& phase) {
  return phase.name().empty() ? std::string() : phase.name() + ": ";
}

// the largest pixel and angle errors of a measurement (negative: it has none of the kind)
void LargestErrors(const Measurement& m, double* px, double* deg) {
  *px = *deg = -1;
  for (int i = 0; i < m.error.size(); ++i) {
    const FeatureUnit unit = i < static_cast<int>(m.units.size()) ? m.units[i] : FeatureUnit::kOther;
    if (unit == FeatureUnit::kPixel) *px = std::max(*px, std::abs(m.error[i]));
    if (unit == FeatureUnit::kDegree) *deg = std::max(*deg, std::abs(m.error[i]));
  }
}

const char* UnitName(FeatureUnit unit) {
  switch (unit) {
    case FeatureUnit::kPixel: return "px";
    case FeatureUnit::kDegree: return "deg";
    case FeatureUnit::kOther: break;
  }
  return "other";
}

// a step that commands no motion (of the same kind and size as s)
LawStep Stopped(const LawStep& s) {
  LawStep stopped = s;
  stopped.twist_E.setZero();
  stopped.tcp_step.setZero();
  return stopped;
}

}  // namespace

ServoLoop::ServoLoop(const EpisodeConfig& config, Renderer* renderer, const FrameSink& sink)
    : config_(config),
      scenario_(Scenarios().Find(config.scenario)),
      renderer_(renderer),
      sink_(sink),
      perturbation_(config.episode.perturbation, config.seed),
      image_effects_(config.episode.perturbation.image.Make(config.seed)),
      wall_start_(Clock::now()) {
  if (scenario_.command == CommandKind::kTwist) {
    needs_ = Controllers().Find(config.controller.name).needs(config.controller.params);
  }
  // what the record is drawn as and what its features are made of, from the scenario's
  // declarations: a figure script reads these, never the scenario's name
  if (!scenario_.figures.empty()) record_.details["figures"] = scenario_.figures;
  if (!scenario_.headline_metrics.empty()) record_.details["headline_metrics"] = scenario_.headline_metrics;
  if (const std::optional<Observables> o = scenario_.observables(config.scenario_params)) {
    record_.details["observed"] = {{"cameras", o->cameras}, {"points", o->points}, {"oriented_blobs", o->oriented_blobs}};
  }
  if (needs_.images || needs_.depth != DepthNeed::kNone || needs_.regions) {
    record_.details["observation"] = {{"images", needs_.images}, {"depth", DepthNeedName(needs_.depth)},
                                      {"regions", needs_.regions},
                                      {"privileged", needs_.depth == DepthNeed::kDense ? Json::array({"depth"})
                                                                                       : Json::array()}};
  }
}

World& ServoLoop::LoadScene(const std::string& scene_name) {
  const SceneInfo& scene = FindScene(scene_name);
  world_ = World::Compiled(ModelPath(scene));
  world_->ResetToKeyframe(scene.keyframe);
  const double period = 1.0 / config_.episode.control_rate_hz, timestep = world_->timestep();
  if (period < timestep * (1 - 1e-9)) {
    throw ConfigError("episode.control_rate_hz " + FormatNumber(config_.episode.control_rate_hz) +
                      ": its period is shorter than scene " + scene_name + "'s timestep of " +
                      FormatNumber(timestep) + " s");
  }
  substeps_ = static_cast<int>(std::lround(period / timestep));
  return *world_;
}

double ServoLoop::control_period() const {
  if (!world_) throw std::logic_error("the control period before a scene is loaded");
  return substeps_ * world_->timestep();
}

const Controller& ServoLoop::law() {
  if (scenario_.command != CommandKind::kTwist) throw std::logic_error("a twist law in a TCP-increment scenario");
  if (!law_) law_ = MakeController(config_.controller.name, config_.controller.params, control_period());
  return *law_;
}

std::unique_ptr<TcpServoLaw> ServoLoop::NewTcpLaw() const {
  if (scenario_.command != CommandKind::kTcpIncrement) {
    throw std::logic_error("a TCP-increment law in a twist scenario");
  }
  return MakeTcpServoLaw(config_.controller.name, config_.controller.params);
}

Arm& ServoLoop::MakeArm(const ArmConfig& arm_config) {
  arm_ = std::make_unique<Arm>(*world_, arm_config);
  tool_pose_ = [arm = arm_.get()] { return arm->ToolPose(); };
  return *arm_;
}

cv::Mat ServoLoop::Render(int camera_id) {
  // the renderer's whole image (its size, which a test's shared renderer may set)
  if (!renderer_) throw std::logic_error("rendering without a renderer (ideal perception renders nothing)");
  return RenderWindow(camera_id, cv::Rect(0, 0, renderer_->options().width, renderer_->options().height));
}

cv::Mat ServoLoop::Render(int camera_id, cv::Mat* depth_m) {
  if (needs_.depth != DepthNeed::kDense) return Render(camera_id);
  if (!renderer_) throw std::logic_error("rendering without a renderer (ideal perception renders nothing)");
  const auto t0 = Clock::now();
  const double raw0 = renderer_->raw_render_ms();
  RenderedView view = renderer_->Render(*world_, camera_id, true);
  if (cycle_times_) {
    cycle_times_->render_ms += MsSince(t0);
    cycle_times_->raw_render_ms += renderer_->raw_render_ms() - raw0;
  }
  *depth_m = view.depth_m;
  return Perturbed(camera_id, view.bgr);
}

cv::Mat ServoLoop::Perturbed(int camera_id, cv::Mat view) {
  if (!cycle_times_ || image_effects_.empty()) return view;
  const auto t0 = Clock::now();
  ImageContext context;
  context.camera_id = camera_id;
  context.motion_px = [this, camera_id](double exposure_s) { return ImageMotion(camera_id, exposure_s); };
  for (const auto& effect : image_effects_) effect->Apply(&view, context);
  cycle_times_->perception_ms += MsSince(t0);   // what a camera's pipeline would cost
  return view;
}

Eigen::Vector2d ServoLoop::ImageMotion(int camera_id, double exposure) const {
  const CameraModel camera = ReadCamera(*world_, world_->CameraName(camera_id), width(), height());
  const Eigen::Isometry3d X_CE = camera.X_WC.inverse() * tool_pose_();
  const Vector6d T_C = TwistTransform(X_CE) * carried_twist_E_;   // the camera's (v, ω) in C
  // the depth of the scene point on the optical axis, from a ray (the far floor when none)
  const double Z = world_->RayDistance(camera.X_WC.translation(), camera.X_WC.linear().col(2), camera_id);
  // the principal point's (x, y) = 0 moves as ẋ = −v_x/Z − ω_y, ẏ = −v_y/Z + ω_x
  const double xdot = -T_C[0] / Z - T_C[4], ydot = -T_C[1] / Z + T_C[3];
  Eigen::Vector2d motion = exposure * Eigen::Vector2d(camera.intrinsics.fu * xdot, camera.intrinsics.fv * ydot);
  // a streak longer than the image's diagonal smears it all alike: capped there
  const double diagonal = std::hypot(width(), height());
  if (motion.norm() > diagonal) motion *= diagonal / motion.norm();
  return motion;
}

cv::Mat ServoLoop::RenderWindow(int camera_id, const cv::Rect& window) {
  if (!renderer_) throw std::logic_error("rendering without a renderer (ideal perception renders nothing)");
  const auto t0 = Clock::now();
  const double raw0 = renderer_->raw_render_ms();
  cv::Mat view = renderer_->RenderWindow(*world_, camera_id, window).bgr;
  if (cycle_times_) {
    cycle_times_->render_ms += MsSince(t0);
    cycle_times_->raw_render_ms += renderer_->raw_render_ms() - raw0;
  }
  return Perturbed(camera_id, view);
}

void ServoLoop::Metric(const std::string& name, double value) {
  if (!LoopMetrics().Has(name)) throw std::logic_error("metric '" + name + "' is not declared (harness/metrics.cc)");
  record_.metrics.values[name] = value;
}

void ServoLoop::TaskMetric(const std::string& name, double value) {
  for (const MetricSpec& m : scenario_.metrics) {
    if (m.name == name) {
      record_.metrics.task[name] = value;
      return;
    }
  }
  throw std::logic_error("metric '" + name + "' is not declared in scenario " + scenario_.name + "'s entry");
}

void ServoLoop::JudgeGoalPose(const Eigen::Isometry3d& X_WE_goal, double target_distance_m) {
  const std::vector<CycleRecord>& trace = record_.trace;
  if (trace.empty()) return;   // it never reached its servo
  // the pose errors (mm, deg) of a tool pose against the goal
  auto errors = [&](const Eigen::Isometry3d& X_WE) {
    const Eigen::Isometry3d X_goal_E = X_WE_goal.inverse() * X_WE;
    return std::pair<double, double>(1e3 * X_goal_E.translation().norm(),
                                     RotationLog(X_goal_E.linear()).norm() * 180 / M_PI);
  };
  const auto [final_mm, final_deg] = errors(last_X_WE_);
  Metric("final_position_error_mm", final_mm);
  Metric("final_rotation_error_deg", final_deg);
  Metric("pose_success_loose", final_mm < 100 * target_distance_m && final_deg < 10 ? 1 : 0);   // 10% of d, in mm
  if (static_cast<int>(trace.size()) < kStrictCycles) return;
  bool held = true;
  for (size_t k = trace.size() - kStrictCycles; k < trace.size(); ++k) {
    Eigen::Isometry3d X_WE = Eigen::Isometry3d::Identity();
    X_WE.linear() = SO3Exp(trace[k].r_WE);
    X_WE.translation() = trace[k].p_WE;
    const auto [mm, deg] = errors(X_WE);
    held &= mm < 1 && deg < 0.1;
  }
  Metric("pose_success_strict", held ? 1 : 0);
}

void ServoLoop::Show(const FrameView& frame) const {
  if (sink_ && rendered()) sink_(frame);
}

void ServoLoop::BeginPhase(ServoPhase& phase) {
  run_ = PhaseRun();
  run_.phase = &phase;
  run_.prefix = Prefix(phase);
}

MaybeEnd ServoLoop::ObserveCycle() {
  PhaseRun& r = run_;
  if (!r.phase || r.observed) throw std::logic_error("ObserveCycle out of turn (BeginPhase, then Observe and Act)");
  cycle_start_ = Clock::now();
  if (MaybeEnd out_of_time = CheckTime(r.prefix, r.k)) return out_of_time;
  r.observed = true;
  CycleRecord& cycle = r.cycle = CycleRecord();
  cycle.k = static_cast<int>(record_.trace.size());
  cycle.t_s = world_->time();
  cycle.phase = r.phase->name();
  for (const auto& effect : image_effects_) effect->BeforeRender(world_->time(), *world_);

  // the first frame of a phase is always seen: there is nothing to hold before it
  r.dropped = r.k > 0 && perturbation_.DropFrame();
  if (r.dropped) {
    cycle.dropped = true;
    cycle.image_features = r.last_seen.features;
    cycle.image_error = r.last_seen.error;
    last_X_WE_ = tool_pose_();
    cycle.p_WE = last_X_WE_.translation();
    cycle.r_WE = RotationLog(last_X_WE_.linear());
    if (!record_.trace.empty()) {   // the law's last L, as for the features
      cycle.rank = record_.trace.back().rank;
      cycle.condition = record_.trace.back().condition;
    }
    record_.metrics.values["dropped_frames"] += 1;
    return std::nullopt;
  }
  const auto t0 = Clock::now();
  {
    // renders inside Observe count as this cycle's, however Observe ends
    struct Counting {
      StageTimes** target;
      ~Counting() { *target = nullptr; }
    } counting{&cycle_times_};
    cycle_times_ = &cycle.times;
    try {
      Outcome<Measurement> observed = r.phase->Observe();
      if (!observed.ok()) return observed.end();   // its detail says where
      r.last_seen = std::move(observed.value());
      // what each phase's trace rows hold (the image features' unit, component by
      // component), once a phase: a figure labels them from this, not from the scenario
      if (r.k == 0) {
        Json units = Json::array();
        for (const FeatureUnit u : r.last_seen.units) units.push_back(UnitName(u));
        record_.details["features"][r.phase->name().empty() ? "servo" : r.phase->name()] = {{"units", units}};
      }
    } catch (const std::domain_error& e) {   // geometry's: e.g. a point projected from behind a camera
      return EpisodeEnd{"features_lost", r.prefix + e.what()};
    }
  }
  cycle.times.perception_ms = MsSince(t0) - cycle.times.render_ms;
  return std::nullopt;
}

bool ServoLoop::law_due() const { return run_.observed && !run_.dropped && run_.phase->asks_law(); }

Outcome<bool> ServoLoop::ActCycle() {
  PhaseRun& r = run_;
  if (!r.observed) throw std::logic_error("ActCycle before ObserveCycle");
  r.observed = false;
  const LoopConfig& L = loop();
  CycleRecord& cycle = r.cycle;
  const int k = r.k++;
  LawStep step;
  if (!r.dropped) {
    Outcome<LawStep> controlled = Control();
    if (!controlled.ok()) return controlled.end();
    step = controlled.value();
    if (!step.twist_E.allFinite() || !step.tcp_step.allFinite() || !r.last_seen.features.allFinite()) {
      Push(cycle);
      return EpisodeEnd{"diverged", r.prefix + "NaN in the features or the command"};
    }
    if (k == 0) r.initial_error = step.error_norm;
    r.streak = step.at_goal ? r.streak + 1 : 0;
    if (r.streak >= r.phase->goal_cycles(L)) {
      Push(cycle);
      return true;
    }
    const double limit = L.diverged_factor * std::max(r.initial_error, r.phase->divergence_floor());
    if (k > 10 && step.error_norm > limit) {
      Push(cycle);
      return EpisodeEnd{"diverged", r.prefix + "error " + std::to_string(step.error_norm) + " exceeds " +
                                       std::to_string(L.diverged_factor) + " x the initial " +
                                       std::to_string(r.initial_error)};
    }
    if (k == 0) r.last_carried = Stopped(step);
  }

  r.last_carried = Command(r.dropped ? nullptr : &step, &r.pending, r.last_carried);
  cycle.twist_E = r.last_carried.twist_E;   // the trace keeps what was carried out
  cycle.tcp_step = r.last_carried.tcp_step;
  const ArmCommand command = Carry(*r.phase, r.last_carried, &cycle);
  carried_twist_E_ = command.speed_scale * r.last_carried.twist_E;
  Push(cycle);
  r.guard_streak = command.limit_guard_active ? r.guard_streak + 1 : 0;
  if (!world_->Warnings().empty()) {
    return EpisodeEnd{"diverged", r.prefix + "MuJoCo warning: " + world_->Warnings().front()};
  }
  if (r.guard_streak >= L.joint_limit_cycles) {
    return EpisodeEnd{"joint_limit", r.prefix + "the joint-range guard held the arm for " +
                                        std::to_string(r.guard_streak) + " cycles"};
  }
  return false;
}

Outcome<LawStep> ServoLoop::Control() {
  PhaseRun& r = run_;
  const auto t0 = Clock::now();
  LawStep step;
  try {
    step = r.phase->Control(r.last_seen);
  } catch (const std::domain_error& e) {   // the law's: a rank-deficient Jacobian
    return EpisodeEnd{"diverged", r.prefix + e.what()};
  } catch (const LawFailure& e) {   // a law's own reason (feature_ibvs: too_few_inliers)
    return EpisodeEnd{e.reason(), r.prefix + e.what()};
  }
  r.cycle.times.control_ms = MsSince(t0);
  Observed(r.last_seen, step, &r.cycle);
  return step;
}

LawStep ServoLoop::Command(const LawStep* computed, std::deque<std::optional<LawStep>>* pending,
                           const LawStep& last_carried) const {
  const PerturbationConfig& p = perturbation_.config();
  // every cycle enters the queue, a lost frame as no command: the delay stays K cycles
  if (computed) pending->push_back(*computed); else pending->push_back(std::nullopt);
  if (static_cast<int>(pending->size()) <= p.latency_cycles) return Stopped(last_carried);   // nothing due yet
  const std::optional<LawStep> due = pending->front();
  pending->pop_front();
  if (due) return *due;
  return p.on_dropout == "hold" ? last_carried : Stopped(last_carried);   // the due frame was lost
}

MaybeEnd ServoLoop::CheckTime(const std::string& prefix, int k) const {
  const LoopConfig& L = loop();
  if (L.max_cycles_per_phase > 0 && k >= L.max_cycles_per_phase) {
    return EpisodeEnd{"timeout", prefix + "goal not reached in " + std::to_string(k) + " cycles"};
  }
  if (world_->time() > L.timeout_s) {
    return EpisodeEnd{"timeout", prefix + "no convergence within " + std::to_string(L.timeout_s) + " s simulated"};
  }
  return std::nullopt;
}

ArmCommand ServoLoop::Carry(ServoPhase& phase, const LawStep& step, CycleRecord* cycle) {
  const auto t0 = Clock::now();
  const ArmCommand command = phase.Apply(step);
  cycle->times.physics_ms = MsSince(t0);
  cycle->speed_scale = command.speed_scale;
  cycle->limit_guard = command.limit_guard_active;
  if (step.tcp_step.size() == 0) {
    // the twist the arm was asked for: the law's, scaled to respect the speed limits
    twist_commands_ = true;
    peak_v_ = std::max(peak_v_, command.speed_scale * step.twist_E.head<3>().norm());
    peak_w_ = std::max(peak_w_, command.speed_scale * step.twist_E.tail<3>().norm());
  }
  return command;
}

void ServoLoop::Observed(const Measurement& m, const LawStep& step, CycleRecord* cycle) {
  cycle->image_features = m.features;
  cycle->image_error = m.error;
  // an image law's error has a component per pixel: the trace keeps a law's error only
  // up to kMaxTracedError components (the measurement's error is always kept)
  if (step.error.size() <= kMaxTracedError) cycle->error = step.error;
  cycle->twist_E = step.twist_E;
  cycle->tcp_step = step.tcp_step;
  cycle->rank = step.rank;
  cycle->condition = step.condition;
  last_X_WE_ = tool_pose_();
  cycle->p_WE = last_X_WE_.translation();
  cycle->r_WE = RotationLog(last_X_WE_.linear());
  // the feature errors by unit: absent where a phase has no feature of the unit
  std::map<std::string, double>& values = record_.metrics.values;
  double px, deg;
  LargestErrors(m, &px, &deg);
  if (px < 0 && deg < 0) return;   // no image features (the insertion): the servos' errors stand
  if (!has_initial_error_ && px >= 0) {
    values["initial_feature_error_px"] = px;
    has_initial_error_ = true;
  }
  if (px >= 0) values["final_feature_error_px"] = px; else values.erase("final_feature_error_px");
  if (deg >= 0) values["final_feature_error_deg"] = deg; else values.erase("final_feature_error_deg");
  if (!step.has_law) return;   // a scripted phase has no matrix to rank
  values["min_rank"] = values.count("min_rank") ? std::min<double>(values["min_rank"], step.rank) : step.rank;
  values["max_condition"] =
      values.count("max_condition") ? std::max(values["max_condition"], step.condition) : step.condition;
}

void ServoLoop::Push(const CycleRecord& cycle) {
  if (!record_.trace.empty()) {
    const double step = (cycle.p_WE - record_.trace.back().p_WE).norm();
    record_.metrics.values["path_length_m"] += step;
  } else {
    record_.metrics.values["path_length_m"] = 0;
  }
  record_.trace.push_back(cycle);
  record_.trace.back().times.cycle_ms = MsSince(cycle_start_);
  sum_.cycle_ms += record_.trace.back().times.cycle_ms;
  sum_.render_ms += cycle.times.render_ms;
  sum_.perception_ms += cycle.times.perception_ms;
  sum_.control_ms += cycle.times.control_ms;
  sum_.physics_ms += cycle.times.physics_ms;
  sum_.raw_render_ms += cycle.times.raw_render_ms;
}

EpisodeRecord ServoLoop::Finish(const std::string& reason, const std::string& detail) {
  EpisodeMetrics& m = record_.metrics;
  m.reason = reason;
  m.reason_detail = detail;
  m.converged = reason == "converged";
  m.iterations = static_cast<int>(record_.trace.size());
  m.sim_time_s = world_ ? world_->time() : 0;
  const double n = std::max<double>(1, record_.trace.size());
  m.mean_times = {sum_.render_ms / n,  sum_.perception_ms / n,   sum_.control_ms / n,
                  sum_.physics_ms / n, sum_.raw_render_ms / n, sum_.cycle_ms / n};
  if (config_.episode.perturbation.dropout > 0) m.values.emplace("dropped_frames", 0);   // measured: none lost
  if (twist_commands_) {
    m.values["peak_linear_velocity_mps"] = peak_v_;
    m.values["peak_angular_velocity_radps"] = peak_w_;
  }
  m.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start_).count();
  return std::move(record_);
}

// ---------------------------------------------------------------------------------------

TwistPhase::TwistPhase(std::string name, ServoLoop& loop, const Controller& law,
                       const StereoBlobObservation& desired, const StereoCalibration& believed)
    : ServoPhase(std::move(name)), loop_(loop), law_(law), desired_(desired), believed_(believed) {}

Outcome<Measurement> TwistPhase::Observe() {
  BlobSight sight;
  if (MaybeEnd lost = SeeBlobs(&sight)) return *lost;
  // what the law sees is perturbed: noise on the points, quantised angles
  for (int c = 0; c < sight.cameras; ++c) loop_.perturbation().PerturbBlobs(&sight.blobs[c]);
  Measurement m;
  current_ = Observation(sight, &m);
  AttachDeclared(loop_, sight, desired_.depth_prior_m, &current_);
  return m;
}

void AttachDeclared(const ServoLoop& loop, const BlobSight& sight, double depth_prior_m, StereoBlobObservation* o) {
  const ObservationNeeds& needs = loop.needs();
  o->images.clear();
  o->depth_m.clear();
  for (int c = 0; c < sight.cameras; ++c) {
    if (needs.images) {
      if (sight.views[c].empty()) throw std::logic_error("a law declares images and the scenario rendered none");
      o->images.push_back(sight.views[c]);
    }
    if (needs.depth == DepthNeed::kDense) {
      if (sight.depth_m[c].empty()) throw std::logic_error("a law declares dense depth and the scenario rendered none");
      o->depth_m.push_back(sight.depth_m[c]);
    }
  }
  o->depth_prior_m = needs.depth == DepthNeed::kScalar ? depth_prior_m : 0;
}

LawStep TwistPhase::Control(const Measurement& m) {
  const ControlStep step = law_.Compute(current_, desired_, believed_);
  LawStep s;
  s.error = step.error;
  s.twist_E = step.twist_E;
  s.rank = step.rank;
  s.condition = step.condition;
  s.has_law = step.has_interaction;
  double px = 0, deg = 0, sq = 0;
  int n = 0;
  for (int i = 0; i < m.error.size(); ++i) {
    if (m.units[i] == FeatureUnit::kDegree) {
      deg = std::max(deg, std::abs(m.error[i]));
    } else if (m.units[i] == FeatureUnit::kPixel) {
      px = std::max(px, std::abs(m.error[i]));
      sq += m.error[i] * m.error[i];
      ++n;
    }
  }
  s.at_goal = px < loop_.loop().converged_px && deg < loop_.loop().converged_deg;
  s.error_norm = n ? std::sqrt(sq / n) : 0;   // RMS pixel error
  return s;
}

ArmCommand TwistPhase::Apply(const LawStep& step) {
  const ArmCommand command = loop_.arm().CommandTwist(step.twist_E, loop_.control_period());
  loop_.world().Step(loop_.substeps());
  return command;
}

Measurement BlobMeasurement(const StereoBlobObservation& current, const Eigen::VectorXd& desired_rad) {
  Measurement m;
  const Eigen::VectorXd s = StackImageFeatures(current);
  m.error = ImageFeatureError(s, desired_rad);
  m.features = s;
  m.units.assign(s.size(), FeatureUnit::kPixel);
  for (int i = 2; i < s.size(); i += 3) {
    m.features[i] *= 180 / M_PI;
    m.error[i] *= 180 / M_PI;
    m.units[i] = FeatureUnit::kDegree;
  }
  return m;
}

// ---------------------------------------------------------------------------------------

TcpIncrementPhase::TcpIncrementPhase(std::string name, ServoLoop& loop, TcpPhaseHooks hooks)
    : ServoPhase(std::move(name)), loop_(loop), hooks_(std::move(hooks)) {
  law_ = loop.NewTcpLaw();
}

Outcome<Measurement> TcpIncrementPhase::Observe() {
  Outcome<Measurement> measured = hooks_.measure(&Q_star_);
  if (!measured.ok()) return measured;
  Measurement& m = measured.value();
  // what the law sees is perturbed: noise on pixel coordinates, quantised angles
  FeaturePerturbation& p = loop_.perturbation();
  for (int i = 0; i < m.features.size(); ++i) {
    const FeatureUnit unit = i < static_cast<int>(m.units.size()) ? m.units[i] : FeatureUnit::kOther;
    if (unit == FeatureUnit::kPixel) m.features[i] += p.PixelNoise();
    // degrees on their steps, not wrapped: a head scenario's angles need not be line angles
    if (unit == FeatureUnit::kDegree) m.features[i] = p.QuantiseDegrees(m.features[i]);
  }
  m.error = m.features - Q_star_;
  // what the law is given, complete with the observation (an environment reads it before
  // it answers): nothing moves between the two halves of a cycle
  Q_ = m.features;
  Sv_ = hooks_.state();
  J_model_ = hooks_.jacobian(Sv_);
  return measured;
}

LawStep TcpIncrementPhase::Control(const Measurement& m) {
  (void)m;   // Q_, kept by Observe
  const TcpServoStep step = law_->Step(Q_, Q_star_, Sv_, J_model_, hooks_.rotational);
  LawStep s;
  s.error = step.error;
  s.tcp_step = step.C;
  s.rank = step.rank;
  s.condition = step.condition;
  s.at_goal = step.within_eta;
  s.error_norm = step.error.norm();
  return s;
}

ArmCommand TcpIncrementPhase::Apply(const LawStep& step) {
  // the state now: a lost frame's cycle ran no Control, and an increment is from where the hand is
  Sv_ = hooks_.state();
  return hooks_.apply(Sv_, step.tcp_step);
}

}  // namespace servobench
