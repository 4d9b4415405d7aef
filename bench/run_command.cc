#include "bench/run_command.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "bench/run_record.h"
#include "bench/video.h"
#include "harness/errors.h"
#include "harness/head_tasks.h"
#include "harness/renderer.h"

namespace servobench {

EpisodeConfig EpisodeConfigFromOptions(const RunCommandOptions& o) {
  EpisodeConfig c;
  try {
    c = ScenarioDefaults(o.scenario);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (o.width > 0 || o.height > 0) {
    if (o.width <= 0 || o.height <= 0) throw UsageError("give --width and --height together");
    c.width = o.width;
    c.height = o.height;
  }
  if (o.multisamples >= 0) c.multisamples = o.multisamples;
  if (o.timeout_s > 0) c.timeout_s = o.timeout_s;
  if (IsHeadScenario(o.scenario)) {
    HeadTaskConfig& h = c.head_task;
    if (!o.controller.empty()) h.servo.name = o.controller;
    if (o.servo_factor > 0) h.servo.servo_factor = o.servo_factor;
    if (o.eta_px >= 0) h.servo.eta_px = o.eta_px;
    h.peg = o.peg;
    h.hole = o.hole;
    if (!o.head.empty()) {
      if (o.head.size() != 4) throw UsageError("--head needs 4 numbers: pan tilt verge zoom");
      h.head = {o.head[0], o.head[1], o.head[2], o.head[2], o.head[3]};
    }
    c.seed = o.seed;
    c.start.sampled = o.sampled_start;
    c.start.seed = o.seed;
    c.control_rate_hz = o.rate_hz;
    c.perception = o.perception;
    return c;
  }
  if (o.controller.empty()) throw UsageError("--controller is required for scenario " + o.scenario);
  c.controller.name = o.controller;
  if (o.gain != 0 && !o.gains.empty()) throw UsageError("give --gain or --gains, not both");
  if (o.gain != 0) c.controller.gains = Vector6d::Constant(o.gain);
  if (!o.gains.empty()) {
    std::stringstream in(o.gains);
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
    if (g.size() != 6) {
      throw UsageError("--gains needs 6 comma-separated values, got " + std::to_string(g.size()));
    }
    for (int i = 0; i < 6; ++i) c.controller.gains[i] = g[i];
  }
  c.controller.interaction = ParseInteractionAt(o.interaction);
  c.controller.angle_unit = o.angle_unit;
  c.calibration = o.calibration;
  c.calibration_noise = ParseCalibrationNoise(o.calibration);
  c.seed = o.seed;
  c.start.sampled = o.sampled_start;
  c.start.seed = o.seed;
  c.start.rotation_deg = o.start_rotation_deg;
  if (!o.start_axis.empty()) {
    if (o.start_axis.size() != 3) throw UsageError("--start-axis needs 3 numbers");
    c.start.axis_T = Eigen::Vector3d(o.start_axis[0], o.start_axis[1], o.start_axis[2]);
  }
  if (!o.start_offset.empty()) {
    if (o.start_offset.size() != 3) throw UsageError("--start-offset needs 3 numbers");
    c.start.offset_E = Eigen::Vector3d(o.start_offset[0], o.start_offset[1], o.start_offset[2]);
  }
  c.control_rate_hz = o.rate_hz;
  c.perception = o.perception;
  return c;
}

void RunRunCommand(const RunCommandOptions& options) {
  if (options.out.empty()) throw UsageError("--out is required");
  EpisodeConfig config = EpisodeConfigFromOptions(options);
  config.Validate();
  if (config.perception == "ideal" && !options.video.empty()) {
    throw UsageError("--video needs rendered perception (there are no images with --perception ideal)");
  }
  // the renderer is made even for ideal perception: the record names the GL renderer
  RenderOptions render_options;
  render_options.width = config.width;
  render_options.height = config.height;
  render_options.multisamples = config.multisamples;
  Renderer renderer(render_options);

  std::unique_ptr<VideoRecorder> video;
  if (!options.video.empty()) video = std::make_unique<VideoRecorder>(options.video, config.control_rate_hz);
  const EpisodeRecord record = RunEpisode(config, renderer, video ? video->Sink() : FrameSink{});
  const std::string text = RunRecordJson(config, record, renderer).dump(1) + "\n";
  WriteFileAtomically(options.out, text);
  if (video) video->Finish();

  const EpisodeMetrics& m = record.metrics;
  if (IsHeadScenario(config.scenario)) {
    std::printf("%s %s: %s after %d cycles (%.2f s simulated, %.2f s wall): %s\n",
                config.scenario.c_str(), config.head_task.servo.name.c_str(), m.reason.c_str(),
                m.iterations, m.sim_time_s, m.wall_time_s, m.reason_detail.c_str());
    for (const auto& [k, v] : m.task_labels) std::printf("  %s: %s\n", k.c_str(), v.c_str());
    for (const char* k : {"axis_angle_deg", "axis_distance_mm", "lateral_misalignment_mm",
                          "yaw_misalignment_deg", "insert_depth_mm", "insert_peak_force_n"}) {
      if (m.task.count(k)) std::printf("  %s: %.3f\n", k, m.task.at(k));
    }
    return;
  }
  std::printf("%s %s: %s after %d cycles (%.2f s simulated, %.2f s wall); image error %.2f px, "
              "%.2f deg; pose error %.1f mm, %.2f deg; straightness %.3f, deviation %.3f\n",
              config.scenario.c_str(), config.controller.name.c_str(), m.reason.c_str(),
              m.iterations, m.sim_time_s, m.wall_time_s, m.final_feature_error_px,
              m.final_feature_error_deg, m.final_position_error_mm, m.final_rotation_error_deg,
              m.image_straightness, m.image_max_deviation);
}

}  // namespace servobench
