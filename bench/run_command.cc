#include "bench/run_command.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "bench/plugins.h"
#include "bench/run_record.h"
#include "bench/video.h"
#include "harness/calibration.h"
#include "harness/errors.h"
#include "harness/metrics.h"
#include "harness/renderer.h"
#include "harness/scenario.h"

namespace servobench {
namespace {

Json ReadRecordConfig(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EnvironmentError("cannot read record '" + path + "'");
  Json j;
  try {
    j = ParseJsonStrict(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  } catch (const ConfigError& e) {
    throw UsageError("--from: '" + path + "' is not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("config") || !j["config"].is_object() || !j["config"].contains("scenario_params")) {
    throw UsageError("--from: '" + path + "' is not a servobench run or episode record (format /2)");
  }
  return j["config"];
}

std::vector<double> ParseGains(const std::string& text) {
  std::stringstream in(text);
  std::string item;
  std::vector<double> g;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      g.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError("--gains: '" + item + "' is not a number");
    }
  }
  if (g.size() != 6) throw UsageError("--gains needs 6 comma-separated values, got " + std::to_string(g.size()));
  return g;
}

// fails before anything is simulated when the record could not be written
void CheckWritable(const std::string& out) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(out).parent_path().empty() ? fs::path(".") : fs::path(out).parent_path();
  if (!fs::is_directory(dir)) throw EnvironmentError("cannot write '" + out + "': no folder '" + dir.string() + "'");
  if (fs::is_directory(out)) throw EnvironmentError("cannot write '" + out + "': it is a folder");
  if (access(dir.c_str(), W_OK) != 0) throw EnvironmentError("cannot write '" + out + "': the folder is not writable");
}

Json Pose(const std::vector<double>& v, const char* flag) {
  if (v.size() != 6) throw UsageError(std::string(flag) + " needs 6 numbers: tx ty tz (m) and θu x y z (deg)");
  return {{"t_m", {v[0], v[1], v[2]}}, {"thetau_deg", {v[3], v[4], v[5]}}};
}

void SetDotsOptions(const RunCommandOptions& o, Json* params) {
  if (!o.goal_pose.empty()) (*params)["goal"] = Pose(o.goal_pose, "--goal-pose");
  if (!o.start_pose.empty()) (*params)["start"].update(Pose(o.start_pose, "--start-pose"));
  if (!o.camera.empty()) (*params)["camera"] = o.camera;
  if (!o.canonical.empty()) {
    const size_t eq = o.canonical.find('=');
    char* end = nullptr;
    const double amount = eq == std::string::npos ? NAN : std::strtod(o.canonical.c_str() + eq + 1, &end);
    if (eq == std::string::npos || end == o.canonical.c_str() + eq + 1 || *end || std::isnan(amount)) {
      throw UsageError("--canonical '" + o.canonical + "' is not TASK=AMOUNT (e.g. optical_axis_rotation=90)");
    }
    (*params)["canonical"] = {{"task", o.canonical.substr(0, eq)}, {"amount", amount}};
  }
}

void SetPerturbationOptions(const RunCommandOptions& o, Json* perturbation) {
  if (!perturbation->is_object()) *perturbation = Json::object();
  constexpr double kNotGiven = RunCommandOptions::kNotGiven;
  // NaN is not JSON: said here, in the flag's words
  for (const auto& [flag, value] : {std::pair<const char*, double>{"--pixel-noise", o.pixel_noise_px},
                                    {"--angle-step", o.angle_step_deg}, {"--dropout", o.dropout}}) {
    if (std::isnan(value)) throw UsageError(std::string(flag) + ": not a number");
  }
  if (o.pixel_noise_px != kNotGiven) (*perturbation)["pixel_noise_px"] = o.pixel_noise_px;
  if (o.angle_step_deg != kNotGiven) (*perturbation)["angle_step_deg"] = o.angle_step_deg;
  if (o.latency_cycles != std::numeric_limits<int>::lowest()) (*perturbation)["latency_cycles"] = o.latency_cycles;
  if (o.dropout != kNotGiven) (*perturbation)["dropout"] = o.dropout;
  if (!o.on_dropout.empty()) (*perturbation)["on_dropout"] = o.on_dropout;
  if (perturbation->empty()) *perturbation = Json::object();
}

}  // namespace

EpisodeConfig EpisodeConfigFromOptions(const RunCommandOptions& o) {
  Json j = o.from.empty() ? Json::object() : ReadRecordConfig(o.from);
  if (!o.scenario.empty()) j["scenario"] = o.scenario;
  if (!j.contains("scenario")) j["scenario"] = "pliers";
  const std::string scenario = j["scenario"].is_string() ? j["scenario"].get<std::string>() : "";
  CommandKind kind = CommandKind::kTwist;
  try {
    kind = Scenarios().Find(scenario).command;
  } catch (const ConfigError& e) {
    throw UsageError(std::string("--scenario: ") + e.what());
  }
  Json& controller = j["controller"];
  if (!controller.is_object()) controller = Json::object();
  Json& params = j["scenario_params"];
  if (!params.is_object()) params = Json::object();
  Json& episode = j["episode"];
  if (!episode.is_object()) episode = Json::object();

  if (!o.controller.empty()) {
    if (controller.value("name", "") != o.controller) controller = Json::object();   // another law: its defaults
    controller["name"] = o.controller;
  }
  if (!o.command.empty()) controller["command"] = o.command;
  if (kind == CommandKind::kTwist) {
    if (o.gain != 0 && !o.gains.empty()) throw UsageError("give --gain or --gains, not both");
    if (o.gain != 0) controller["gains"] = std::vector<double>(6, o.gain);
    if (!o.gains.empty()) controller["gains"] = ParseGains(o.gains);
    if (!o.interaction.empty()) controller["interaction"] = o.interaction;
    if (!o.angle_unit.empty()) controller["angle_unit"] = o.angle_unit;
  } else {
    if (o.servo_factor > 0) controller["servo_factor"] = o.servo_factor;
    if (o.eta_px >= 0) controller["eta_px"] = o.eta_px;
  }
  if (o.seed >= 0) j["seed"] = o.seed;
  if (o.sampled_start || o.start_seed >= 0) {
    params["start"]["sampled"] = true;
    const int64_t seed = o.start_seed >= 0 ? o.start_seed : (o.seed >= 0 ? o.seed : 1);
    params["start"]["seed"] = seed;
  }
  if (!o.calibration.empty()) {
    params["calibration"] = o.calibration;
    params["calibration_noise"] = ToJson(ParseCalibrationNoise(o.calibration));
  }
  if (!std::isnan(o.start_rotation_deg)) params["start"]["rotation_deg"] = o.start_rotation_deg;
  if (!o.start_axis.empty()) params["start"]["axis_T"] = o.start_axis;
  if (!o.start_offset.empty()) params["start"]["offset_E"] = o.start_offset;
  SetDotsOptions(o, &params);
  SetPerturbationOptions(o, &episode["perturbation"]);
  if (!std::isnan(o.hole_clearance_mm)) params["hole_clearance_mm"] = o.hole_clearance_mm;
  if (!o.peg.empty()) params["peg"] = o.peg;
  if (!o.hole.empty()) params["hole"] = o.hole;
  if (!o.head.empty()) {
    if (o.head.size() != 4) throw UsageError("--head needs 4 numbers: pan tilt verge zoom");
    params["head"] = {{"pan_rad", o.head[0]}, {"tilt_rad", o.head[1]}, {"verge_left_rad", o.head[2]},
                      {"verge_right_rad", o.head[2]}, {"zoom", o.head[3]}};
  }
  if (o.width > 0 || o.height > 0) {
    if (o.width <= 0 || o.height <= 0) throw UsageError("give --width and --height together");
    episode["width"] = o.width;
    episode["height"] = o.height;
  }
  if (o.multisamples >= 0) episode["multisamples"] = o.multisamples;
  if (o.timeout_s > 0) episode["timeout_s"] = o.timeout_s;
  if (o.rate_hz > 0) episode["control_rate_hz"] = o.rate_hz;
  if (!o.perception.empty()) episode["perception"] = o.perception;
  for (const std::string& p : o.params) {
    const size_t eq = p.find('=');
    if (eq == std::string::npos || eq == 0) throw UsageError("--param '" + p + "' is not path=value");
    try {
      SetJsonPath(&j, p.substr(0, eq), p.substr(eq + 1));
    } catch (const ConfigError& e) {
      throw UsageError(std::string("--param: ") + e.what());
    }
  }
  return EpisodeConfigFromJson(j, "$");
}

void RunRunCommand(const RunCommandOptions& options) {
  if (options.out.empty()) throw UsageError("--out is required");
  const EpisodeConfig config = EpisodeConfigFromOptions(options);
  if (config.controller.name == "external" || config.controller.params.contains("command")) {
    CheckCommandAllowed(config.controller.params.value("command", ""),
                        options.from.empty() ? "the configuration" : "the record '" + options.from + "'");
  }
  if (config.episode.perception == "ideal" && !options.video.empty()) {
    throw UsageError("--video needs rendered perception (there are no images with --perception ideal)");
  }
  CheckWritable(options.out);
  if (!options.video.empty()) CheckWritable(options.video);
  // the renderer is made even for ideal perception: the record names the GL renderer
  RenderOptions render_options;
  render_options.width = config.episode.width;
  render_options.height = config.episode.height;
  render_options.multisamples = config.episode.multisamples;
  Renderer renderer(render_options);

  std::unique_ptr<VideoRecorder> video;
  if (!options.video.empty()) video = std::make_unique<VideoRecorder>(options.video, config.episode.control_rate_hz);
  const EpisodeRecord record = RunEpisode(config, renderer, video ? video->Sink() : FrameSink{});
  const std::string text = RunRecordJson(config, record, renderer).dump(1) + "\n";
  WriteFileAtomically(options.out, text);
  if (video) video->Finish();

  const EpisodeMetrics& m = record.metrics;
  std::printf("%s %s: %s after %d cycles (%.2f s simulated, %.2f s wall): %s\n", config.scenario.c_str(),
              config.controller.name.c_str(), m.reason.c_str(), m.iterations, m.sim_time_s, m.wall_time_s,
              m.reason_detail.c_str());
  for (const auto& [k, v] : m.task_labels) std::printf("  %s: %s\n", k.c_str(), v.c_str());
  // every metric it measured, with its declared unit (a metric nobody measured is absent)
  std::vector<std::pair<std::string, double>> measured(m.values.begin(), m.values.end());
  for (const auto& [k, v] : m.task) measured.emplace_back(kTaskMetricPrefix + k, v);
  std::string line;
  for (const auto& [name, value] : measured) {
    const std::optional<MetricSpec> spec = FindDeclaredMetric(name);
    const bool unit = spec && spec->unit != "1";   // a ratio or a flag has none
    const std::string item = name + " " + FormatNumber(value) + (unit ? " " + spec->unit : "");
    if (!line.empty() && line.size() + item.size() > 100) {
      std::printf("%s,\n", line.c_str());
      line.clear();
    }
    line += (line.empty() ? "  " : ", ") + item;
  }
  if (!line.empty()) std::printf("%s\n", line.c_str());
}

}  // namespace servobench
