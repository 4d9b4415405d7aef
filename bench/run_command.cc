#include "bench/run_command.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "bench/run_record.h"
#include "bench/video.h"
#include "harness/errors.h"
#include "harness/renderer.h"

namespace servobench {

EpisodeConfig EpisodeConfigFromOptions(const RunCommandOptions& o) {
  EpisodeConfig c;
  c.scenario = o.scenario;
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
  c.timeout_s = o.timeout_s;
  c.control_rate_hz = o.rate_hz;
  c.perception = o.perception;
  c.width = o.width;
  c.height = o.height;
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
  Renderer renderer(render_options);

  std::unique_ptr<VideoRecorder> video;
  if (!options.video.empty()) video = std::make_unique<VideoRecorder>(options.video, config.control_rate_hz);
  const EpisodeRecord record = RunEpisode(config, renderer, video ? video->Sink() : FrameSink{});
  const std::string text = RunRecordJson(config, record, renderer).dump(1) + "\n";
  WriteFileAtomically(options.out, text);
  if (video) video->Finish();

  const EpisodeMetrics& m = record.metrics;
  std::printf("%s %s: %s after %d cycles (%.2f s simulated, %.2f s wall); image error %.2f px, "
              "%.2f deg; pose error %.1f mm, %.2f deg; straightness %.3f, deviation %.3f\n",
              config.scenario.c_str(), config.controller.name.c_str(), m.reason.c_str(),
              m.iterations, m.sim_time_s, m.wall_time_s, m.final_feature_error_px,
              m.final_feature_error_deg, m.final_position_error_mm, m.final_rotation_error_deg,
              m.image_straightness, m.image_max_deviation);
}

}  // namespace servobench
