#include "bench/run_record.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#include "harness/errors.h"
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

nlohmann::json EpisodeConfigToJson(const EpisodeConfig& c) {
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
  return {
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
    rows.push_back({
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
    });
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
