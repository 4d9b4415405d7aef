#include "bench/sweep_spec.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "bench/run_record.h"
#include "controllers/registry.h"
#include "harness/errors.h"
#include "harness/head_tasks.h"

namespace servobench {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw UsageError("sweep spec: " + path + ": " + what);
}

std::string TypeName(const json& j) { return j.type_name(); }

void OnlyKeys(const json& j, const std::string& path, const std::set<std::string>& allowed) {
  if (!j.is_object()) Fail(path, "expected an object, got " + TypeName(j));
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) {
      std::string known;
      for (const std::string& k : allowed) known += (known.empty() ? "" : ", ") + k;
      Fail(path + "." + it.key(), "unknown key (known here: " + known + ")");
    }
  }
}

double Number(const json& j, const std::string& path, double lo, double hi) {
  if (!j.is_number()) Fail(path, "expected a number, got " + TypeName(j));
  const double v = j.get<double>();
  if (!(v >= lo && v <= hi)) {
    std::ostringstream s;
    s << v << " is out of range [" << lo << ", " << hi << "]";
    Fail(path, s.str());
  }
  return v;
}

int Integer(const json& j, const std::string& path, int lo, int hi) {
  if (!j.is_number_integer()) Fail(path, "expected an integer, got " + TypeName(j));
  return static_cast<int>(Number(j, path, lo, hi));
}

std::string String(const json& j, const std::string& path) {
  if (!j.is_string()) Fail(path, "expected a string, got " + TypeName(j));
  return j.get<std::string>();
}

const json& NonEmptyArray(const json& j, const std::string& path) {
  if (!j.is_array()) Fail(path, "expected a list, got " + TypeName(j));
  if (j.empty()) Fail(path, "empty list: nothing to sweep");
  return j;
}

Eigen::Vector3d Vector3(const json& j, const std::string& path, double bound) {
  if (!j.is_array() || j.size() != 3) Fail(path, "expected a list of 3 numbers");
  return {Number(j[0], path + "[0]", -bound, bound), Number(j[1], path + "[1]", -bound, bound),
          Number(j[2], path + "[2]", -bound, bound)};
}

// a range {from, to, count, spacing} of numbers
std::vector<double> Range(const json& j, const std::string& path, double lo, double hi) {
  OnlyKeys(j, path, {"from", "to", "count", "spacing"});
  for (const char* k : {"from", "to", "count"}) {
    if (!j.contains(k)) Fail(path, std::string("a range needs '") + k + "'");
  }
  const double from = Number(j["from"], path + ".from", lo, hi);
  const double to = Number(j["to"], path + ".to", lo, hi);
  const int count = Integer(j["count"], path + ".count", 1, 1000);
  const std::string spacing = j.contains("spacing") ? String(j["spacing"], path + ".spacing") : "linear";
  if (spacing != "linear" && spacing != "log") Fail(path + ".spacing", "expected 'linear' or 'log'");
  std::vector<double> out;
  for (int i = 0; i < count; ++i) {
    const double t = count == 1 ? 0.0 : double(i) / (count - 1);
    out.push_back(spacing == "log" ? from * std::pow(to / from, t) : from + (to - from) * t);
  }
  return out;
}

// gains: a list of numbers (scalar λ) and 6-lists (diagonal Λ), a scalar range, or a
// range of scales of a base 6-vector
std::vector<Vector6d> Gains(const json& j, const std::string& path) {
  std::vector<Vector6d> out;
  if (j.is_object()) {
    if (j.contains("base")) {
      OnlyKeys(j, path, {"base", "scale"});
      if (!j["base"].is_array() || j["base"].size() != 6) Fail(path + ".base", "expected 6 numbers");
      Vector6d base;
      for (int i = 0; i < 6; ++i) base[i] = Number(j["base"][i], path + ".base[" + std::to_string(i) + "]", 1e-6, 2);
      if (!j.contains("scale")) Fail(path, "a scaled base needs 'scale'");
      for (double s : Range(j["scale"], path + ".scale", 1e-6, 1000)) out.push_back(base * s);
    } else {
      for (double g : Range(j, path, 1e-6, 1.999)) out.push_back(Vector6d::Constant(g));
    }
  } else {
    NonEmptyArray(j, path);
    for (size_t i = 0; i < j.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      if (j[i].is_number()) {
        out.push_back(Vector6d::Constant(Number(j[i], p, 1e-6, 1.999)));
      } else if (j[i].is_array() && j[i].size() == 6) {
        Vector6d g;
        for (int k = 0; k < 6; ++k) g[k] = Number(j[i][k], p + "[" + std::to_string(k) + "]", 1e-6, 1.999);
        out.push_back(g);
      } else {
        Fail(p, "expected a number or a list of 6 numbers");
      }
    }
  }
  for (size_t i = 0; i < out.size(); ++i) {
    for (int k = 0; k < 6; ++k) {
      if (!(out[i][k] > 0 && out[i][k] < 2)) Fail(path, "gains must lie in (0, 2) (per control cycle)");
    }
  }
  return out;
}

struct NamedNoise {
  std::string name;
  CalibrationNoise noise;
};

std::vector<NamedNoise> Calibrations(const json& j, const std::string& path) {
  std::vector<NamedNoise> out;
  NonEmptyArray(j, path);
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    try {
      if (j[i].is_string()) {
        out.push_back({j[i].get<std::string>(), CalibrationPreset(j[i].get<std::string>())});
        continue;
      }
      OnlyKeys(j[i], p, {"name", "preset", "focal_rel", "principal_px", "baseline_rel",
                         "rotation_deg", "translation_mm", "rig_rotation_deg", "rig_translation_mm"});
      NamedNoise n{"custom", {}};
      if (j[i].contains("preset")) {
        n.name = String(j[i]["preset"], p + ".preset");
        n.noise = CalibrationPreset(n.name);
      }
      auto field = [&](const char* key, double* v) {
        if (j[i].contains(key)) *v = Number(j[i][key], p + "." + key, 0, 100);
      };
      field("focal_rel", &n.noise.focal_rel);
      field("principal_px", &n.noise.principal_px);
      field("baseline_rel", &n.noise.baseline_rel);
      field("rotation_deg", &n.noise.rotation_deg);
      field("translation_mm", &n.noise.translation_mm);
      field("rig_rotation_deg", &n.noise.rig_rotation_deg);
      field("rig_translation_mm", &n.noise.rig_translation_mm);
      if (j[i].contains("name")) n.name = String(j[i]["name"], p + ".name");
      n.noise.Validate();
      out.push_back(n);
    } catch (const std::invalid_argument& e) {
      Fail(p, e.what());
    }
  }
  return out;
}

std::vector<StartPoseConfig> Starts(const json& j, const std::string& path, int seeds) {
  std::vector<StartPoseConfig> out;
  OnlyKeys(j, path, {"poses", "sampled"});
  if (j.contains("poses") == j.contains("sampled")) Fail(path, "give either 'poses' or 'sampled'");
  if (j.contains("poses")) {
    const json& poses = NonEmptyArray(j["poses"], path + ".poses");
    for (size_t i = 0; i < poses.size(); ++i) {
      const std::string p = path + ".poses[" + std::to_string(i) + "]";
      OnlyKeys(poses[i], p, {"rotation_deg", "axis", "offset"});
      StartPoseConfig s;
      if (poses[i].contains("rotation_deg")) s.rotation_deg = Number(poses[i]["rotation_deg"], p + ".rotation_deg", 0, 90);
      if (poses[i].contains("axis")) s.axis_T = Vector3(poses[i]["axis"], p + ".axis", 10);
      if (poses[i].contains("offset")) s.offset_E = Vector3(poses[i]["offset"], p + ".offset", 0.3);
      if (s.axis_T.norm() < 1e-9) Fail(p + ".axis", "must not be zero");
      out.push_back(s);
    }
  } else {
    const json& d = j["sampled"];
    const std::string p = path + ".sampled";
    OnlyKeys(d, p, {"count", "rotation_deg", "rotation_spread_deg", "axis_tilt", "offset_spread_m"});
    if (!d.contains("count")) Fail(p, "needs 'count'");
    const int count = Integer(d["count"], p + ".count", 1, 10000);
    StartPoseConfig s;
    s.sampled = true;
    if (d.contains("rotation_deg")) s.rotation_deg = Number(d["rotation_deg"], p + ".rotation_deg", 0, 90);
    if (d.contains("rotation_spread_deg")) s.rotation_spread_deg = Number(d["rotation_spread_deg"], p + ".rotation_spread_deg", 0, 45);
    if (d.contains("axis_tilt")) s.axis_tilt = Number(d["axis_tilt"], p + ".axis_tilt", 0, 2);
    if (d.contains("offset_spread_m")) s.offset_spread_m = Number(d["offset_spread_m"], p + ".offset_spread_m", 0, 0.1);
    // each sampled pose its own stream, distinct from every seed's calibration draw
    for (int i = 0; i < count; ++i) {
      s.seed = 1000003ull * (i + 1) + static_cast<uint64_t>(seeds);
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace

std::string StableHash(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

// The head scenarios' expansion: controllers (TCP laws with servo factors) x head
// settings x pegs x start poses x seeds.
void ExpandHeadSpec(const json& j, const EpisodeConfig& base, const std::vector<uint64_t>& seeds,
                    const std::string& code_version, SweepSpec* spec) {
  std::vector<HeadState> heads;
  if (j.contains("head")) {
    const json& list = NonEmptyArray(j["head"], "$.head");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string p = "$.head[" + std::to_string(i) + "]";
      OnlyKeys(list[i], p, {"pan", "tilt", "verge", "zoom"});
      HeadState h = base.head_task.head;
      if (list[i].contains("pan")) h.pan_rad = Number(list[i]["pan"], p + ".pan", -2.6, 2.6);
      if (list[i].contains("tilt")) h.tilt_rad = Number(list[i]["tilt"], p + ".tilt", -1.0, 1.2);
      if (list[i].contains("verge")) {
        h.verge_left_rad = h.verge_right_rad = Number(list[i]["verge"], p + ".verge", -0.2, 0.6);
      }
      if (list[i].contains("zoom")) h.zoom = Number(list[i]["zoom"], p + ".zoom", 0.5, 4);
      heads.push_back(h);
    }
  } else {
    heads.push_back(base.head_task.head);
  }
  std::vector<std::string> pegs = {base.head_task.peg};
  if (j.contains("pegs")) {
    pegs.clear();
    const json& list = NonEmptyArray(j["pegs"], "$.pegs");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string name = String(list[i], "$.pegs[" + std::to_string(i) + "]");
      if (name != "cylinder" && name != "cuboid") Fail("$.pegs[" + std::to_string(i) + "]", "unknown peg '" + name + "' (known: cylinder, cuboid)");
      pegs.push_back(name);
    }
  }
  const std::string hole = j.contains("hole") ? String(j["hole"], "$.hole") : "";
  const std::vector<StartPoseConfig> starts =
      j.contains("start") ? Starts(j["start"], "$.start", static_cast<int>(seeds.size()))
                          : std::vector<StartPoseConfig>{StartPoseConfig()};
  if (!j.contains("controllers")) Fail("$", "missing 'controllers'");
  const json& controllers = NonEmptyArray(j["controllers"], "$.controllers");
  for (size_t c = 0; c < controllers.size(); ++c) {
    const std::string p = "$.controllers[" + std::to_string(c) + "]";
    const json& cj = controllers[c];
    OnlyKeys(cj, p, {"name", "servo_factor", "eta_px"});
    if (!cj.contains("name")) Fail(p, "missing 'name'");
    TcpServoConfig servo;
    servo.name = String(cj["name"], p + ".name");
    if (!TcpServoLaws().Has(servo.name)) {
      Fail(p + ".name", "unknown TCP servo law '" + servo.name + "' (known: " + TcpServoLaws().Names() + ")");
    }
    if (cj.contains("eta_px")) servo.eta_px = Number(cj["eta_px"], p + ".eta_px", 0, 50);
    // servo factors: a number, a list of numbers, or a range
    std::vector<double> factors = {servo.servo_factor};
    if (cj.contains("servo_factor")) {
      const json& f = cj["servo_factor"];
      const std::string fp = p + ".servo_factor";
      if (f.is_number()) {
        factors = {Number(f, fp, 1e-3, 2)};
      } else if (f.is_array()) {
        factors.clear();
        NonEmptyArray(f, fp);
        for (size_t i = 0; i < f.size(); ++i) factors.push_back(Number(f[i], fp + "[" + std::to_string(i) + "]", 1e-3, 2));
      } else {
        factors = Range(f, fp, 1e-3, 2);
      }
    }
    for (double factor : factors) {
      for (const HeadState& head : heads) {
        for (const std::string& peg : pegs) {
          for (const StartPoseConfig& start : starts) {
            for (uint64_t seed : seeds) {
              SweepEpisode e;
              e.index = static_cast<int>(spec->episodes.size());
              e.config = base;
              e.config.head_task.servo = servo;
              e.config.head_task.servo.servo_factor = factor;
              e.config.head_task.head = head;
              e.config.head_task.peg = peg;
              e.config.head_task.hole = hole;
              e.config.start = start;
              e.config.seed = seed;
              e.config.start.seed = start.sampled ? start.seed * 7919 + seed : seed;
              try {
                e.config.Validate();
              } catch (const std::invalid_argument& ex) {
                Fail(p, ex.what());
              }
              e.id = StableHash(EpisodeConfigToJson(e.config).dump() + "\n" + code_version);
              spec->episodes.push_back(e);
            }
          }
        }
      }
    }
  }
}

}  // namespace

SweepSpec ParseSweepSpec(const json& j, const std::string& code_version) {
  SweepSpec spec;
  spec.source = j;
  OnlyKeys(j, "$", {"format", "name", "scenario", "controllers", "calibration", "start", "seeds",
                    "repetitions", "episode", "head", "pegs", "hole"});
  if (!j.contains("format")) Fail("$", "missing 'format' (this is format 1)");
  if (Integer(j["format"], "$.format", 0, 1000) != 1) Fail("$.format", "unsupported format (this is format 1)");
  spec.name = j.contains("name") ? String(j["name"], "$.name") : "sweep";
  const std::string scenario = j.contains("scenario") ? String(j["scenario"], "$.scenario") : "pliers";
  bool known = false;
  for (const std::string& s : ScenarioNames()) known |= s == scenario;
  if (!known) Fail("$.scenario", "unknown scenario '" + scenario + "'");

  // seeds: an explicit list, or repetitions 1..N
  std::vector<uint64_t> seeds;
  if (j.contains("seeds") && j.contains("repetitions")) Fail("$", "give 'seeds' or 'repetitions', not both");
  if (j.contains("seeds")) {
    const json& s = NonEmptyArray(j["seeds"], "$.seeds");
    for (size_t i = 0; i < s.size(); ++i) {
      seeds.push_back(static_cast<uint64_t>(Integer(s[i], "$.seeds[" + std::to_string(i) + "]", 0, 2000000000)));
    }
  } else {
    const int n = j.contains("repetitions") ? Integer(j["repetitions"], "$.repetitions", 1, 10000) : 1;
    for (int i = 1; i <= n; ++i) seeds.push_back(i);
  }

  const bool head_scenario = IsHeadScenario(scenario);
  if (head_scenario && j.contains("calibration")) {
    Fail("$.calibration", "the head scenarios estimate their calibration (a DLT per camera); "
                          "there is no noise to give");
  }
  if (!head_scenario) {
    for (const char* key : {"head", "pegs", "hole"}) {
      if (j.contains(key)) Fail(std::string("$.") + key, std::string("only the head scenarios take '") + key + "'");
    }
  }

  // episode limits shared by every episode
  EpisodeConfig base = ScenarioDefaults(scenario);
  if (j.contains("episode")) {
    const json& e = j["episode"];
    OnlyKeys(e, "$.episode", {"timeout_s", "control_rate_hz", "width", "height", "multisamples",
                              "converged_px", "converged_deg", "converged_cycles", "goal_distance_m",
                              "diverged_factor", "joint_limit_cycles", "perception",
                              "max_cycles_per_phase"});
    if (e.contains("multisamples")) base.multisamples = Integer(e["multisamples"], "$.episode.multisamples", 0, 16);
    if (e.contains("max_cycles_per_phase")) {
      base.head_task.max_cycles_per_phase = Integer(e["max_cycles_per_phase"], "$.episode.max_cycles_per_phase", 1, 100000);
    }
    if (e.contains("timeout_s")) base.timeout_s = Number(e["timeout_s"], "$.episode.timeout_s", 0.01, 3600);
    if (e.contains("control_rate_hz")) base.control_rate_hz = Number(e["control_rate_hz"], "$.episode.control_rate_hz", 1, 500);
    if (e.contains("width")) base.width = Integer(e["width"], "$.episode.width", 32, 4096);
    if (e.contains("height")) base.height = Integer(e["height"], "$.episode.height", 32, 4096);
    if (e.contains("converged_px")) base.converged_px = Number(e["converged_px"], "$.episode.converged_px", 1e-3, 100);
    if (e.contains("converged_deg")) base.converged_deg = Number(e["converged_deg"], "$.episode.converged_deg", 1e-3, 90);
    if (e.contains("converged_cycles")) base.converged_cycles = Integer(e["converged_cycles"], "$.episode.converged_cycles", 1, 1000);
    if (e.contains("goal_distance_m")) base.goal_distance_m = Number(e["goal_distance_m"], "$.episode.goal_distance_m", 0.15, 0.8);
    if (e.contains("diverged_factor")) base.diverged_factor = Number(e["diverged_factor"], "$.episode.diverged_factor", 1.01, 1000);
    if (e.contains("perception")) {
      base.perception = String(e["perception"], "$.episode.perception");
      if (base.perception != "rendered" && base.perception != "ideal") {
        Fail("$.episode.perception", "expected 'rendered' or 'ideal'");
      }
    }
    if (e.contains("joint_limit_cycles")) base.joint_limit_cycles = Integer(e["joint_limit_cycles"], "$.episode.joint_limit_cycles", 1, 100000);
  }
  spec.width = base.width;
  spec.height = base.height;
  spec.multisamples = base.multisamples;
  if (head_scenario) {
    ExpandHeadSpec(j, base, seeds, code_version, &spec);
    return spec;
  }

  const std::vector<NamedNoise> calibrations =
      j.contains("calibration") ? Calibrations(j["calibration"], "$.calibration")
                                : std::vector<NamedNoise>{{"coarse", CalibrationPreset("coarse")}};
  const std::vector<StartPoseConfig> starts =
      j.contains("start") ? Starts(j["start"], "$.start", static_cast<int>(seeds.size()))
                          : std::vector<StartPoseConfig>{StartPoseConfig()};

  if (!j.contains("controllers")) Fail("$", "missing 'controllers'");
  const json& controllers = NonEmptyArray(j["controllers"], "$.controllers");
  for (size_t c = 0; c < controllers.size(); ++c) {
    const std::string p = "$.controllers[" + std::to_string(c) + "]";
    const json& cj = controllers[c];
    OnlyKeys(cj, p, {"name", "gains", "interaction", "angle_unit"});
    if (!cj.contains("name")) Fail(p, "missing 'name'");
    if (!cj.contains("gains")) Fail(p, "missing 'gains'");
    ControllerConfig controller;
    controller.name = String(cj["name"], p + ".name");
    try {
      if (cj.contains("interaction")) controller.interaction = ParseInteractionAt(String(cj["interaction"], p + ".interaction"));
      if (cj.contains("angle_unit")) controller.angle_unit = String(cj["angle_unit"], p + ".angle_unit");
      controller.Validate();
      Controllers().Create(controller);   // a known name
    } catch (const std::invalid_argument& e) {
      Fail(p, e.what());
    }
    for (const Vector6d& gains : Gains(cj["gains"], p + ".gains")) {
      for (const NamedNoise& calibration : calibrations) {
        for (const StartPoseConfig& start : starts) {
          for (uint64_t seed : seeds) {
            SweepEpisode e;
            e.index = static_cast<int>(spec.episodes.size());
            e.config = base;
            e.config.controller = controller;
            e.config.controller.gains = gains;
            e.config.calibration = calibration.name;
            e.config.calibration_noise = calibration.noise;
            e.config.start = start;
            e.config.seed = seed;
            if (start.sampled) e.config.start.seed = start.seed * 7919 + seed;
            e.config.Validate();
            e.id = StableHash(EpisodeConfigToJson(e.config).dump() + "\n" + code_version);
            spec.episodes.push_back(e);
          }
        }
      }
    }
  }
  return spec;
}

SweepSpec LoadSweepSpec(const std::string& path, const std::string& code_version) {
  std::ifstream in(path);
  if (!in) throw EnvironmentError("cannot read sweep spec '" + path + "'");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    throw UsageError("sweep spec '" + path + "' is not valid JSON: " + what.substr(what.find(' ') + 1));
  }
  return ParseSweepSpec(j, code_version);
}

const char* DefaultSweepSpec() {
  return R"({
  "format": 1,
  "name": "cervera-2d-vs-3d",
  "scenario": "pliers",
  "controllers": [
    {"name": "blob2d", "gains": [0.05, 0.1, 0.2, 0.4, 0.8, 1.2]},
    {"name": "blob3d", "gains": {"base": [0.025, 0.025, 0.025, 0.0025, 0.0025, 0.0025],
                                 "scale": {"from": 1, "to": 32, "count": 6, "spacing": "log"}}}
  ],
  "calibration": [
    "exact",
    "coarse",
    {"name": "coarse-x2", "focal_rel": 0.04, "principal_px": 4, "baseline_rel": 0.04,
     "rotation_deg": 0.6, "translation_mm": 2, "rig_rotation_deg": 3, "rig_translation_mm": 6}
  ],
  "start": {"poses": [{"rotation_deg": 45}]},
  "repetitions": 3,
  "episode": {"timeout_s": 90}
})";
}

}  // namespace servobench
