#include "bench/run_record.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#include "harness/errors.h"
#include "harness/head_tasks.h"
#include "harness/renderer.h"
#include "harness/world.h"

namespace servobench {
namespace {

nlohmann::json Vector(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

// JSON has no infinity: an unbounded condition number is written as null
nlohmann::json Finite(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

std::string Command(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[256];
  while (std::fgets(buffer, sizeof(buffer), pipe)) out += buffer;
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace

namespace {

// the head scenarios' configuration (replaces the pliers' controller, calibration noise,
// start pose and blob settings, which they do not use)
nlohmann::json HeadTaskToJson(const EpisodeConfig& c) {
  const HeadTaskConfig& h = c.head_task;
  const HeadCalibrationConfig& k = h.calibration;
  auto maybe = [](const Eigen::Vector3d& v) {
    return v.allFinite() ? Vector(v) : nlohmann::json("task default");
  };
  return {
      {"scenario", c.scenario},
      {"controller",
       {{"name", h.servo.name},
        {"servo_factor", h.servo.servo_factor},
        {"eta_px", h.servo.eta_px},
        {"max_step_m", h.servo.max_step_m},
        {"max_step_rad", h.servo.max_step_rad}}},
      {"head",
       {{"pan_rad", h.head.pan_rad},
        {"tilt_rad", h.head.tilt_rad},
        {"verge_left_rad", h.head.verge_left_rad},
        {"verge_right_rad", h.head.verge_right_rad},
        {"zoom", h.head.zoom}}},
      {"head_calibration",
       {{"centre_W", maybe(k.centre_W)},
        {"half_extent_m", maybe(k.half_extent_m)},
        {"points_per_axis", k.points_per_axis}}},
      {"optical_axis",
       {{"near_x_m", h.axis_near_x_m},
        {"far_x_m", h.axis_far_x_m},
        {"start_offset_m", Vector(h.axis_start_offset_m)},
        {"camera", h.axis_camera}}},
      {"peg", h.peg},
      {"hole", h.hole.empty() ? nlohmann::json("inspected") : nlohmann::json(h.hole)},
      {"insertion",
       {{"approach_height_m", h.approach_height_m},
        {"align_height_m", h.align_height_m},
        {"insert_depth_m", h.insert_depth_m},
        {"start_offset_m", Vector(h.insert_start_offset_m)},
        {"start_yaw_deg", h.insert_start_yaw_deg}}},
      {"inspection",
       {{"camera", h.inspection_camera},
        {"start_distance_m", h.inspection_start_distance_m},
        {"finger_width", h.inspection_finger_width},
        {"start_roll_deg", h.inspection_start_roll_deg}}},
      {"max_cycles_per_phase", h.max_cycles_per_phase},
      {"start", {{"sampled", c.start.sampled}, {"seed", c.start.seed},
                 {"offset_spread_m", c.start.offset_spread_m}}},
      {"control_rate_hz", c.control_rate_hz},
      {"timeout_s", c.timeout_s},
      {"converged_cycles", c.converged_cycles},
      {"diverged_factor", c.diverged_factor},
      {"joint_limit_cycles", c.joint_limit_cycles},
      {"width", c.width},
      {"height", c.height},
      {"multisamples", c.multisamples},
      {"perception", c.perception},
  };
}

}  // namespace

nlohmann::json EpisodeConfigToJson(const EpisodeConfig& c) {
  if (IsHeadScenario(c.scenario)) return HeadTaskToJson(c);
  const CalibrationNoise& n = c.calibration_noise;
  const ColorThresholds& t = c.blobs.color;
  return {
      {"scenario", c.scenario},
      {"controller",
       {{"name", c.controller.name},
        {"gains", Vector(c.controller.gains)},
        {"interaction", InteractionAtName(c.controller.interaction)},
        {"angle_unit", c.controller.angle_unit}}},
      {"calibration",
       {{"preset", c.calibration},
        {"focal_rel", n.focal_rel},
        {"principal_px", n.principal_px},
        {"baseline_rel", n.baseline_rel},
        {"rotation_deg", n.rotation_deg},
        {"translation_mm", n.translation_mm},
        {"rig_rotation_deg", n.rig_rotation_deg},
        {"rig_translation_mm", n.rig_translation_mm}}},
      {"seed", c.seed},
      {"start",
       {{"rotation_deg", c.start.rotation_deg},
        {"axis_T", Vector(c.start.axis_T)},
        {"offset_E", Vector(c.start.offset_E)},
        {"sampled", c.start.sampled},
        {"seed", c.start.seed},
        {"rotation_spread_deg", c.start.rotation_spread_deg},
        {"axis_tilt", c.start.axis_tilt},
        {"offset_spread_m", c.start.offset_spread_m}}},
      {"goal_distance_m", c.goal_distance_m},
      {"control_rate_hz", c.control_rate_hz},
      {"timeout_s", c.timeout_s},
      {"converged_px", c.converged_px},
      {"converged_deg", c.converged_deg},
      {"converged_cycles", c.converged_cycles},
      {"diverged_factor", c.diverged_factor},
      {"joint_limit_cycles", c.joint_limit_cycles},
      {"width", c.width},
      {"height", c.height},
      {"multisamples", c.multisamples},
      {"perception", c.perception},
      {"blobs",
       {{"hue", {t.hue_min, t.hue_max}},
        {"saturation", {t.saturation_min, t.saturation_max}},
        {"value", {t.value_min, t.value_max}},
        {"min_area_px", c.blobs.min_area_px},
        {"min_elongation", c.blobs.min_elongation},
        {"max_jump_px", c.max_blob_jump_px}}},
  };
}

nlohmann::json MetricsToJson(const EpisodeMetrics& m) {
  nlohmann::json j = {
      {"converged", m.converged},
      {"reason", m.reason},
      {"reason_detail", m.reason_detail},
      {"iterations", m.iterations},
      {"sim_time_s", m.sim_time_s},
      {"initial_feature_error_px", m.initial_feature_error_px},
      {"final_feature_error_px", m.final_feature_error_px},
      {"final_feature_error_deg", m.final_feature_error_deg},
      {"final_position_error_mm", m.final_position_error_mm},
      {"final_rotation_error_deg", m.final_rotation_error_deg},
      {"path_length_m", m.path_length_m},
      {"image_straightness", m.image_straightness},
      {"image_max_deviation", m.image_max_deviation},
      {"peak_linear_velocity_mps", m.peak_linear_velocity_mps},
      {"peak_angular_velocity_radps", m.peak_angular_velocity_radps},
      {"min_rank", m.min_rank},
      {"max_condition", Finite(m.max_condition)},
  };
  if (!m.task.empty() || !m.task_labels.empty()) {
    nlohmann::json task = nlohmann::json::object();
    for (const auto& [k, v] : m.task) task[k] = Finite(v);
    for (const auto& [k, v] : m.task_labels) task[k] = v;
    j["task"] = task;
  }
  return j;
}

nlohmann::json TimingsToJson(const EpisodeMetrics& m) {
  return {
      {"mean_cycle_ms",
       {{"render", m.mean_times.render_ms},
        {"perception", m.mean_times.perception_ms},
        {"control", m.mean_times.control_ms},
        {"physics", m.mean_times.physics_ms}}},
      {"wall_time_s", m.wall_time_s},
  };
}

nlohmann::json TraceToJson(const std::vector<CycleRecord>& trace) {
  nlohmann::json rows = nlohmann::json::array();
  for (const CycleRecord& c : trace) {
    nlohmann::json row = {
        {"k", c.k},
        {"t_s", c.t_s},
        {"image_features", Vector(c.image_features)},
        {"image_error", Vector(c.image_error)},
        {"error", Vector(c.error)},
        {"twist_E", Vector(c.twist_E)},
        {"p_WE", Vector(c.p_WE)},
        {"r_WE", Vector(c.r_WE)},
        {"rank", c.rank},
        {"condition", Finite(c.condition)},
        {"speed_scale", c.speed_scale},
        {"limit_guard", c.limit_guard},
        {"ms",
         {{"render", c.times.render_ms},
          {"perception", c.times.perception_ms},
          {"control", c.times.control_ms},
          {"physics", c.times.physics_ms}}},
    };
    if (!c.phase.empty()) row["phase"] = c.phase;
    if (c.tcp_step.size()) row["tcp_step"] = Vector(c.tcp_step);
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json CalibrationToJson(const StereoCalibration& cal) {
  nlohmann::json out;
  const char* names[2] = {"left", "right"};
  for (int c = 0; c < 2; ++c) {
    const PinholeIntrinsics& k = cal.camera[c].intrinsics;
    const Eigen::Isometry3d& X = cal.camera[c].X_EC;
    out[names[c]] = {{"fu", k.fu}, {"fv", k.fv}, {"u0", k.u0}, {"v0", k.v0},
                     {"p_EC", Vector(X.translation())},
                     {"r_EC", Vector(Eigen::AngleAxisd(X.linear()).axis() *
                                     Eigen::AngleAxisd(X.linear()).angle())}};
  }
  out["baseline_m"] = cal.baseline();
  return out;
}

namespace {

// asked of git once per process: sweeps write many records
const std::string& GitCommit() {
  static const std::string commit = [] {
    const std::string source = SERVOBENCH_SOURCE_DIR;
    std::string c = Command("git -C '" + source + "' rev-parse HEAD 2>/dev/null");
    if (c.empty()) return std::string("unknown");
    if (!Command("git -C '" + source + "' status --porcelain --untracked-files=no 2>/dev/null").empty()) {
      c += "-dirty";
    }
    return c;
  }();
  return commit;
}

}  // namespace

nlohmann::json RunMetadata(const Renderer& renderer) {
  const std::string& commit = GitCommit();
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  char started[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(started, sizeof(started), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {
      {"git_commit", commit},
      {"servobench_version", SERVOBENCH_VERSION},
      {"mujoco_version", MujocoVersion()},
      {"gl",
       {{"egl_platform", renderer.egl_platform()},
        {"vendor", renderer.gl_vendor()},
        {"renderer", renderer.gl_renderer()},
        {"version", renderer.gl_version()}}},
      {"machine",
       {{"hostname", host}, {"cpu", CpuModel()}, {"cores", std::thread::hardware_concurrency()}}},
      {"started_utc", started},
  };
}

nlohmann::json RunRecordJson(const EpisodeConfig& config, const EpisodeRecord& record,
                             const Renderer& renderer, bool with_trace) {
  nlohmann::json j = {
      {"schema", "servobench.run/1"},
      {"config", EpisodeConfigToJson(config)},
      {"metadata", RunMetadata(renderer)},
      {"metrics", MetricsToJson(record.metrics)},
      {"timings", TimingsToJson(record.metrics)},
      {"desired", {{"image_features", Vector(record.desired_image_features)},
                   {"features", Vector(record.desired_features)}}},
      {"calibration", {{"true", CalibrationToJson(record.true_calibration)},
                       {"believed", CalibrationToJson(record.believed_calibration)}}},
  };
  if (record.has_head_projection) {
    // each head camera's projection matrix, as the DLT estimated it and as it is
    auto matrix = [](const Matrix34d& M) {
      nlohmann::json rows = nlohmann::json::array();
      for (int r = 0; r < 3; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
      return rows;
    };
    j.erase("calibration");
    for (int c = 0; c < 2; ++c) {
      j["projection"][c == 0 ? "left" : "right"] = {{"estimated", matrix(record.head_projection[c])},
                                                    {"true", matrix(record.true_head_projection[c])}};
    }
  }
  if (with_trace) j["trace"] = TraceToJson(record.trace);
  return j;
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / (".tmp-" + target.filename().string() + "-" +
                                               std::to_string(getpid()));
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw EnvironmentError("cannot write '" + tmp.string() + "'");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw EnvironmentError("cannot write '" + tmp.string() + "'");
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw EnvironmentError("cannot rename '" + tmp.string() + "' to '" + path + "': " + ec.message());
  }
}

}  // namespace servobench
