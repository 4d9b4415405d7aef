#include "bench/run_command.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "bench/plugins.h"
#include "bench/run_record.h"
#include "bench/video.h"
#include "controllers/external.h"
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

// fails before anything is simulated when the record could not be written
void CheckWritable(const std::string& out) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(out).parent_path().empty() ? fs::path(".") : fs::path(out).parent_path();
  if (!fs::is_directory(dir)) throw EnvironmentError("cannot write '" + out + "': no folder '" + dir.string() + "'");
  if (fs::is_directory(out)) throw EnvironmentError("cannot write '" + out + "': it is a folder");
  if (access(dir.c_str(), W_OK) != 0) throw EnvironmentError("cannot write '" + out + "': the folder is not writable");
}

}  // namespace

std::vector<FlagAlias> RunFlags() {
  std::vector<FlagAlias> all;
  std::map<std::string, std::string> owners;   // a flag's help says whose it is
  auto add = [&](const std::vector<FlagAlias>& flags, const std::string& owner) {
    for (const FlagAlias& f : flags) {
      // laws share a flag by sharing its alias (TwistLawParams' --gain); another flag under
      // a name already taken (a plug-in's --rate) would be lost to the first: refused
      const auto taken = std::find_if(all.begin(), all.end(), [&](const FlagAlias& a) { return a.name == f.name; });
      if (taken != all.end() && (taken->help != f.help || taken->arity != f.arity)) {
        throw UsageError("the flag " + f.name + " of " + (owner.empty() ? "the episode" : owner) +
                         " is taken: it already means \"" + taken->help + "\"");
      }
      if (!owners.count(f.name)) all.push_back(f);
      std::string& of = owners[f.name];
      if (!owner.empty()) of += (of.empty() ? "" : ", ") + owner;
    }
  };
  add(EpisodeFlags(), "");
  for (const auto& law : Controllers().entries()) add(law.flags, law.name);
  for (const auto& law : TcpServoLaws().entries()) add(law.flags, law.name);
  for (const ScenarioEntry& scenario : Scenarios().entries()) add(scenario.flags, scenario.name);
  for (FlagAlias& f : all) {
    if (!owners[f.name].empty()) f.help += " [" + owners[f.name] + "]";
  }
  return all;
}

EpisodeConfig EpisodeConfigFromOptions(const RunCommandOptions& o) {
  Json j = o.from.empty() ? Json::object() : ReadRecordConfig(o.from);
  if (!o.scenario.empty()) j["scenario"] = o.scenario;
  if (!j.contains("scenario")) j["scenario"] = kDefaultScenario;
  const std::string scenario_name = j["scenario"].is_string() ? j["scenario"].get<std::string>() : "";
  const ScenarioEntry* scenario = nullptr;
  try {
    scenario = &Scenarios().Find(scenario_name);
  } catch (const ConfigError& e) {
    throw UsageError(std::string("--scenario: ") + e.what());
  }
  for (const char* part : {"controller", "scenario_params", "episode"}) {
    if (!j[part].is_object()) j[part] = Json::object();
  }
  Json& controller = j["controller"];
  if (!o.controller.empty()) {
    if (controller.value("name", "") != o.controller) controller = Json::object();   // another law: its defaults
    controller["name"] = o.controller;
  }
  if (!o.command.empty()) controller["command"] = o.command;

  // the flags given, each from what it configures: the episode, the law, the scenario
  const std::string law_name =
      controller.contains("name") && controller["name"].is_string() ? controller["name"].get<std::string>()
                                                                     : scenario->default_controller;
  std::vector<FlagAlias> applicable = EpisodeFlags();
  auto add = [&](const std::vector<FlagAlias>& flags) { applicable.insert(applicable.end(), flags.begin(), flags.end()); };
  if (scenario->command == CommandKind::kTwist && Controllers().Has(law_name)) add(Controllers().Find(law_name).flags);
  if (scenario->command == CommandKind::kTcpIncrement && TcpServoLaws().Has(law_name)) {
    add(TcpServoLaws().Find(law_name).flags);
  }
  add(scenario->flags);   // an unknown law is refused by name below, with the others
  std::set<std::string> used;
  for (const FlagAlias& f : applicable) {
    const auto given = o.flags.find(f.name);
    if (given == o.flags.end() || !used.insert(f.name).second) continue;
    try {
      f.apply(given->second, &j);
    } catch (const ConfigError& e) {
      throw UsageError(e.what());
    }
  }
  for (const auto& [name, values] : o.flags) {
    if (!used.count(name)) {
      throw UsageError(name + " does not apply to scenario " + scenario->name + " with law " + law_name +
                       " (servobench describe " + scenario->name + ")");
    }
  }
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
  if (config.controller.params.contains("command")) {   // a law in another process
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
  // the video first: a video that cannot be written whole leaves neither file (exit 3)
  if (video && !video->Finish()) {
    std::fprintf(stderr, "run: warning: the episode ended before its first frame (%s): no video written\n",
                 record.metrics.reason.c_str());
  }
  try {
    WriteFileAtomically(options.out, text);
  } catch (...) {
    if (video) video->Remove();
    throw;
  }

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
