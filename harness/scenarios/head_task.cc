// What the head scenarios share: their parameters, the task context and its servo as a
// phase of the one loop.

#include "harness/scenarios/head_task.h"

#include <sstream>

namespace servobench {

void HeadTaskConfig::Validate() const {
  // each field's own range is checked as it is read (its doc states it); here what ties
  // fields together
  static_assert(StereoHead::kMinZoom == 0.5 && StereoHead::kMaxZoom == 4, "head.zoom's stated range is [0.5, 4]");
  calibration.Validate();
  Require(axis_near_x_m > axis_far_x_m + 0.05, "the optical-axis planes need axis_near_x_m > axis_far_x_m + 0.05");
  Require(axis_start_offset_m.norm() <= 0.2, "axis_start_offset_m must be at most 0.2 m");
  Require(align_height_m < approach_height_m, "align_height_m must be below approach_height_m");
  Require(insert_start_offset_m.norm() <= 0.3 && insert_start_offset_m.z() >= approach_height_m,
          "insert_start_offset_m must be at most 0.3 m and start at least approach_height_m above the board");
}

void HeadScenarioTraits::LoopDefaults(LoopConfig* loop) {
  loop->width = 1280;
  loop->height = 960;
  loop->multisamples = 4;
  loop->timeout_s = 600;
  loop->max_cycles_per_phase = 200;
}

std::string HeadScenarioTraits::GroupLabel(const HeadTaskConfig& p) {
  std::ostringstream key;
  key << "peg=" << p.peg << " head=" << p.head.pan_rad << "," << p.head.tilt_rad << ","
      << p.head.verge_left_rad << "," << p.head.zoom;
  return key.str();
}

std::vector<FlagAlias> HeadScenarioTraits::Flags() {
  FlagAlias head{"--head", "pan tilt verge (rad) zoom (default 0 0.684 0.085 1)", 4, nullptr};
  head.apply = [](const std::vector<std::string>& v, Json* config) {
    double x[4];
    for (int i = 0; i < 4; ++i) x[i] = FlagNumber("--head", v[i]);
    (*config)["scenario_params"]["head"] = {
        {"pan_rad", x[0]}, {"tilt_rad", x[1]}, {"verge_left_rad", x[2]}, {"verge_right_rad", x[2]}, {"zoom", x[3]}};
  };
  std::vector<FlagAlias> flags = {
      PathFlag("--peg", "scenario_params.peg", "cylinder (default) | cuboid"),
      PathFlag("--hole", "scenario_params.hole", "peg_in_hole: circle|square|rectangle|cross (default: inspection chooses)"),
      head,
      PathFlag("--hole-clearance", "scenario_params.hole_clearance_mm", "gap per side between peg and hole (mm, 0.1..2)")};
  for (FlagAlias& f : SampledStartFlags()) flags.push_back(std::move(f));
  return flags;
}

std::vector<SpecAxis> HeadScenarioTraits::SpecAxes() {
  SpecAxis head{"head", [](const Json& list, const std::string& path) {
    if (!list.is_array()) throw ConfigError(path + ": expected a list");
    if (list.empty()) throw ConfigError(path + ": empty list: nothing to sweep");
    std::vector<Json> out;
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      if (!list[i].is_object()) throw ConfigError(p + ": expected an object {pan, tilt, verge, zoom}");
      Json h = Json::object();
      for (auto it = list[i].begin(); it != list[i].end(); ++it) {
        if (!it.value().is_number()) throw ConfigError(p + "." + it.key() + ": expected a number");
        if (it.key() == "pan") h["pan_rad"] = it.value();
        else if (it.key() == "tilt") h["tilt_rad"] = it.value();
        else if (it.key() == "verge") h["verge_left_rad"] = h["verge_right_rad"] = it.value();
        else if (it.key() == "zoom") h["zoom"] = it.value();
        else throw ConfigError(p + "." + it.key() + ": unknown key (known here: pan, tilt, verge, zoom)");
      }
      out.push_back({{"head", h}});
    }
    return out;
  }};
  return {head};
}

namespace head_task {

MaybeEnd HeadTask::Calibrate(const Eigen::Matrix3d& R_WE, const Eigen::Vector3d& centre_W,
                         const Eigen::Vector3d& half_extent_m) {
  HeadCalibrationConfig c = task_.calibration;
  if (!c.centre_W.allFinite()) c.centre_W = centre_W;
  if (!c.half_extent_m.allFinite()) c.half_extent_m = half_extent_m;
  try {
    // the head does not move within an episode: a second calibration looks for the hand
    // where the first says it is
    const HeadCalibration prior = calibration_;
    calibration_ = CalibrateHead(
        world(), arm(), RenderFor(), cv::Size(width(), height()), R_WE, c, prior.positions > 0 ? &prior : nullptr,
        views_);
  } catch (const std::runtime_error& e) {
    return EpisodeEnd{"calibration_failed", e.what()};
  }
  // each head camera's projection matrix, as the DLT estimated it and as it is
  auto matrix = [](const Matrix34d& M) {
    Json rows = Json::array();
    for (int r = 0; r < 3; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
    return rows;
  };
  for (int c = 0; c < 2; ++c) {
    const CameraProjection& p = calibration_.cameras[c];
    loop_.record().details["projection"][kSideNames[c]] = {
        {"estimated", matrix(p.M)}, {"true", matrix(TrueProjectionMatrix(TrueCamera(c)))}};
    Metric(std::string("calibration_pairs_") + kSideNames[c], p.pairs);
    Metric(std::string("calibration_rms_px_") + kSideNames[c], p.rms_reprojection_px);
  }
  return std::nullopt;
}

HeadRender HeadTask::RenderFor() {
  return [this](int c, const cv::Rect& window) {
    if (window != cv::Rect(0, 0, width(), height())) return loop_.RenderWindow(camera_ids_[c], window);
    last_views_[c] = loop_.Render(camera_ids_[c]);   // the video shows it too
    return last_views_[c];
  };
}

HandTip HeadTask::MeasureHandTip(int c) {
  return servobench::MeasureHandTip(RenderFor(), c, world(), calibration_.cameras[c].M, cv::Size(width(), height()),
                                    task_.calibration.hand_tip, views_);
}

void HeadTask::Show(const std::vector<Eigen::Vector2d> points[2], const std::vector<Eigen::Vector2d> goals[2]) {
  if (!loop_.has_sink() || !loop_.rendered()) return;
  static const std::vector<Blob> kNone;
  cv::Mat views[2] = {last_views_[0], last_views_[1]};
  // the views the measurements did not render whole; not counted in views(), so that a
  // record is the same with and without a video
  for (int c = 0; c < 2; ++c) {
    if (views[c].empty()) views[c] = loop_.Render(camera_ids_[c]);
  }
  FrameView frame{&views[0], &views[1], {&kNone, &kNone}, {&kNone, &kNone},
                  static_cast<int>(loop_.record().trace.size()), {}, {}};
  for (int c = 0; c < 2; ++c) {
    frame.points[c] = points[c];
    frame.goals[c] = goals[c];
  }
  loop_.Show(frame);
}

MaybeEnd HeadTask::PlaceTcp(const Eigen::Vector3d& p_W, const Eigen::Matrix3d& R_WE) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_WE;
  X.translation() = p_W;
  Eigen::VectorXd q;
  if (!arm().SolveInverseKinematics(X, arm().JointPositions(), &q)) {
    return EpisodeEnd{"unreachable", "no joint configuration puts the TCP at (" + Format(p_W) + ")"};
  }
  arm().Stop();
  return std::nullopt;
}

ArmCommand HeadTask::Move(const Eigen::Vector3d& p_target, const Eigen::Matrix3d& R_target) {
  constexpr int kChunks = 3;
  const int substeps = loop_.substeps();
  const int settle = substeps / 4, moving = std::max(1, substeps - settle);
  ArmCommand last;
  int done = 0;
  for (int i = 0; i < kChunks; ++i) {
    const int steps = (moving * (i + 1)) / kChunks - done;
    if (steps <= 0) continue;
    const double remaining = (moving - done) * world().timestep();
    const Eigen::Isometry3d X = arm().ToolPose();
    Vector6d V_E;
    V_E.head<3>() = X.linear().transpose() * (p_target - X.translation()) / remaining;
    V_E.tail<3>() = RotationLog(X.linear().transpose() * R_target) / remaining;
    last = arm().CommandTwist(V_E, remaining);
    world().Step(steps);
    done += steps;
    if (last.limit_guard_active) break;
  }
  arm().Stop();
  if (settle > 0) world().Step(settle);
  return last;
}

Next HeadTask::Servo(const std::string& phase, std::function<Outcome<HeadMeasurement>()> measure,
                     std::function<Eigen::VectorXd()> state,
                     std::function<Eigen::MatrixXd(const Eigen::VectorXd&)> jacobian,
                     std::function<ArmCommand(const Eigen::VectorXd&, const Eigen::VectorXd&)> apply,
                     std::vector<bool> rotational, std::function<Next(int cycles)> then,
                     std::function<void()> judge) {
  TcpPhaseHooks hooks;
  hooks.measure = [this, measure = std::move(measure)](Eigen::VectorXd* Q_star) -> Outcome<Measurement> {
    for (cv::Mat& view : last_views_) view = cv::Mat();
    const Outcome<HeadMeasurement> measured = measure();
    if (!measured.ok()) {
      const std::vector<Eigen::Vector2d> none[2];
      Show(none, none);   // the frame that lost them, with nothing drawn
      return measured.end();
    }
    const HeadMeasurement& h = measured.value();
    Show(h.points, h.goals);
    *Q_star = h.Q_star;
    Measurement m;
    m.features = h.Q;
    m.units = h.units.empty() ? std::vector<FeatureUnit>(h.Q.size(), FeatureUnit::kPixel) : h.units;
    return m;
  };
  hooks.state = std::move(state);
  hooks.jacobian = std::move(jacobian);
  hooks.apply = std::move(apply);
  hooks.rotational = std::move(rotational);
  return Then(std::make_unique<TcpIncrementPhase>(phase, loop_, std::move(hooks)), std::move(then), std::move(judge));
}

std::vector<MetricSpec> PerSide(const MetricSpec& metric) {
  std::vector<MetricSpec> both;
  for (const char* side : kSideNames) {
    MetricSpec m = metric;
    m.name += std::string("_") + side;
    m.description += std::string(" (") + side + " camera)";
    both.push_back(std::move(m));
  }
  return both;
}

std::vector<MetricSpec> Concat(std::vector<MetricSpec> a, const std::vector<MetricSpec>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::vector<MetricSpec> HeadCalibrationMetrics() {
  return Concat(PerSide(Measured("calibration_pairs", "pairs", "hand-tip image/world pairs the DLT used")),
                PerSide(LowerIsBetter("calibration_rms_px", "px", "RMS reprojection error of the estimated M")));
}

}  // namespace head_task
}  // namespace servobench
