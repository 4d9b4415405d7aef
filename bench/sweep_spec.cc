#include "bench/sweep_spec.h"

#include "bench/default_spec.h"   // generated from specs/default.json

#include <filesystem>

#include "bench/plugins.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>

#include "controllers/external.h"
#include "controllers/registry.h"
#include "harness/errors.h"
#include "harness/scenario.h"

namespace servobench {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw UsageError("sweep spec: " + path + ": " + what);
}

// a ConfigError from the configuration layer, whose message starts with its own path
[[noreturn]] void Refuse(const ConfigError& e) { throw UsageError(std::string("sweep spec: ") + e.what()); }

double Number(const json& j, const std::string& path) {
  if (!j.is_number()) Fail(path, std::string("expected a number, got ") + j.type_name());
  return j.get<double>();
}

int Integer(const json& j, const std::string& path, int lo, int hi) {
  if (!j.is_number_integer()) Fail(path, std::string("expected an integer, got ") + j.type_name());
  // an unsigned number above INT64_MAX read as int64_t would wrap to a negative one
  const bool huge = j.is_number_unsigned() && j.get<uint64_t>() > static_cast<uint64_t>(hi);
  const int64_t v = huge ? 0 : j.get<int64_t>();
  if (huge || v < lo || v > hi) {
    Fail(path, j.dump() + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

// a * b, saturated at INT64_MAX: counts of episodes a spec asks for, compared to a limit
int64_t TimesSaturated(int64_t a, int64_t b) {
  if (a == 0 || b == 0) return 0;
  return a > std::numeric_limits<int64_t>::max() / b ? std::numeric_limits<int64_t>::max() : a * b;
}

// What a spec may expand to: checked before a product is built, so that a spec of 10^8
// episodes is refused in a moment instead of filling the memory
void CheckEpisodeCount(int64_t count, int64_t limit, const std::string& path) {
  if (count <= limit) return;
  const std::string shown = count == std::numeric_limits<int64_t>::max() ? "more than 9.2e18" : std::to_string(count);
  Fail(path, "the spec expands to at least " + shown + " episodes, more than the limit of " + std::to_string(limit) +
                 " (--max-episodes N raises it)");
}

std::string String(const json& j, const std::string& path) {
  if (!j.is_string()) Fail(path, std::string("expected a string, got ") + j.type_name());
  return j.get<std::string>();
}

const json& NonEmptyArray(const json& j, const std::string& path) {
  if (!j.is_array()) Fail(path, std::string("expected a list, got ") + j.type_name());
  if (j.empty()) Fail(path, "empty list: nothing to sweep");
  return j;
}

void OnlyKeys(const json& j, const std::string& path, const std::set<std::string>& allowed) {
  if (!j.is_object()) Fail(path, std::string("expected an object, got ") + j.type_name());
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) {
      std::string known;
      for (const std::string& k : allowed) known += (known.empty() ? "" : ", ") + k;
      Fail(path + "." + it.key(), "unknown key (known here: " + known + ")");
    }
  }
}

bool IsRange(const json& j) { return j.is_object() && j.contains("from"); }

// a range {from, to, count, spacing} of numbers (the range's own checks; the values'
// ranges are their field's Validate's)
std::vector<double> Range(const json& j, const std::string& path) {
  OnlyKeys(j, path, {"from", "to", "count", "spacing"});
  for (const char* k : {"from", "to", "count"}) {
    if (!j.contains(k)) Fail(path, std::string("a range needs '") + k + "'");
  }
  const double from = Number(j["from"], path + ".from");
  const double to = Number(j["to"], path + ".to");
  const int count = Integer(j["count"], path + ".count", 1, 1000);
  const std::string spacing = j.contains("spacing") ? String(j["spacing"], path + ".spacing") : "linear";
  if (spacing != "linear" && spacing != "log") Fail(path + ".spacing", "expected 'linear' or 'log'");
  if (spacing == "log" && !(from > 0 && to > 0)) Fail(path, "a log range needs positive ends");
  std::vector<double> out;
  for (int i = 0; i < count; ++i) {
    const double t = count == 1 ? 0.0 : double(i) / (count - 1);
    out.push_back(spacing == "log" ? from * std::pow(to / from, t) : from + (to - from) * t);
  }
  return out;
}

// a value of a parameter, or the values a sweep gives it: a list (of items of the
// parameter's own type), or a range for a number
std::vector<json> Values(const json& j, const json& default_value, const std::string& path) {
  if (IsRange(j) && default_value.is_number()) {
    std::vector<json> out;
    for (double v : Range(j, path)) out.push_back(v);
    return out;
  }
  const bool list_valued = default_value.is_array();
  if (j.is_array() && (!list_valued || (!j.empty() && j[0].is_array()))) {
    NonEmptyArray(j, path);
    return std::vector<json>(j.begin(), j.end());
  }
  return {j};
}

// gains: a list of numbers (scalar λ) and 6-lists (diagonal Λ), a scalar range, or a
// range of scales of a base 6-vector
std::vector<json> Gains(const json& j, const std::string& path) {
  auto six = [](double g) { return json(std::vector<double>(6, g)); };
  std::vector<json> out;
  if (j.is_object()) {
    if (j.contains("base")) {
      OnlyKeys(j, path, {"base", "scale"});
      if (!j["base"].is_array() || j["base"].size() != 6) Fail(path + ".base", "expected 6 numbers");
      std::vector<double> base;
      for (int i = 0; i < 6; ++i) base.push_back(Number(j["base"][i], path + ".base[" + std::to_string(i) + "]"));
      if (!j.contains("scale")) Fail(path, "a scaled base needs 'scale'");
      for (double s : Range(j["scale"], path + ".scale")) {
        json g = json::array();
        for (double b : base) g.push_back(b * s);
        out.push_back(g);
      }
    } else {
      for (double g : Range(j, path)) out.push_back(six(g));
    }
    return out;
  }
  NonEmptyArray(j, path);
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    if (j[i].is_number()) {
      out.push_back(six(j[i].get<double>()));
    } else if (j[i].is_array() && j[i].size() == 6) {
      for (int k = 0; k < 6; ++k) Number(j[i][k], p + "[" + std::to_string(k) + "]");
      out.push_back(j[i]);
    } else {
      Fail(p, "expected a number or a list of 6 numbers");
    }
  }
  return out;
}

// the Cartesian product of several lists of patches, first list outermost; refused when
// each of its entries makes `episodes_each` episodes and all of them more than limit
std::vector<json> Product(const std::vector<std::vector<json>>& axes, int64_t limit, int64_t episodes_each,
                          const std::string& path) {
  int64_t size = episodes_each;
  for (const std::vector<json>& axis : axes) size = TimesSaturated(size, static_cast<int64_t>(axis.size()));
  CheckEpisodeCount(size, limit, path);
  std::vector<json> out = {json::object()};
  for (const std::vector<json>& axis : axes) {
    std::vector<json> next;
    for (const json& partial : out) {
      for (const json& patch : axis) {
        json merged = partial;
        merged.merge_patch(patch);
        next.push_back(merged);
      }
    }
    out = next;
  }
  return out;
}

// "start": {"poses": [fields…]} or {"sampled": {"count": N, fields…}}: patches of the
// scenario's start parameters; each sampled pose a stream of its own, distinct from every
// seed's calibration draw
std::vector<json> Starts(const json& j, const std::string& path, int seeds) {
  OnlyKeys(j, path, {"poses", "sampled"});
  if (j.contains("poses") == j.contains("sampled")) Fail(path, "give either 'poses' or 'sampled'");
  std::vector<json> out;
  if (j.contains("poses")) {
    const json& poses = NonEmptyArray(j["poses"], path + ".poses");
    for (size_t i = 0; i < poses.size(); ++i) {
      json pose = poses[i];
      if (!pose.is_object()) Fail(path + ".poses[" + std::to_string(i) + "]", "expected an object");
      out.push_back({{"start", pose}});
    }
  } else {
    json d = j["sampled"];
    const std::string p = path + ".sampled";
    if (!d.is_object()) Fail(p, "expected an object");
    if (!d.contains("count")) Fail(p, "needs 'count'");
    const int count = Integer(d["count"], p + ".count", 1, 10000);
    d.erase("count");
    d["sampled"] = true;
    for (int i = 0; i < count; ++i) {
      d["seed"] = 1000003ull * (i + 1) + static_cast<uint64_t>(seeds);
      out.push_back({{"start", d}});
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

// seeds: an explicit list, or repetitions 1..N
std::vector<uint64_t> Seeds(const json& j) {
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
  return seeds;
}

// Every combination of the scenario's parameters the spec asks for, as patches of them:
// the scenario's axes in their declared order, then its parameters swept or set by name,
// then the start poses. A patch is checked where the spec gives it, and a refusal names
// both that place and the field it sets ("$.start.poses[1]:
// $.scenario_params.start.rotation_deg: expected a number").
std::vector<json> ScenarioVariants(const json& j, const ScenarioEntry& scenario, int seed_count, int64_t limit) {
  // each variant runs once per seed
  std::vector<std::vector<json>> axes;
  // the parameters the spec sets to one value (each valid alone), which every patch is
  // checked among, so that a constraint across parameters (the poster's side against its
  // dots' extent) is checked as the episodes will have it, not against the defaults
  json set_once = json::object();
  for (auto it = scenario.defaults.begin(); it != scenario.defaults.end(); ++it) {
    if (!j.contains(it.key()) || it.key() == "start") continue;
    try {
      const std::vector<json> values = Values(j[it.key()], it.value(), "$." + it.key());
      const json alone = {{it.key(), values.at(0)}};
      scenario.resolve(alone, "$.scenario_params");
      if (values.size() == 1) set_once.update(alone);
    } catch (const std::exception&) {
      // reported where that parameter's own values are checked, below
    }
  }
  auto checked = [&](std::vector<json> patches, const json& given, const std::string& path) {
    for (size_t i = 0; i < patches.size(); ++i) {
      const bool per_item = given.is_array() && given.size() == patches.size();
      try {
        json among = set_once;
        among.merge_patch(patches[i]);
        scenario.resolve(among, "$.scenario_params");
      } catch (const ConfigError& e) {
        Fail(per_item ? path + "[" + std::to_string(i) + "]" : path, e.what());
      }
    }
    return patches;
  };
  for (const SpecAxis& a : scenario.axes) {
    if (!j.contains(a.key)) continue;
    try {
      axes.push_back(checked(a.expand(j[a.key], "$." + a.key), j[a.key], "$." + a.key));
    } catch (const ConfigError& e) {
      Refuse(e);
    }
  }
  for (auto it = scenario.defaults.begin(); it != scenario.defaults.end(); ++it) {
    const std::string& key = it.key();
    if (!j.contains(key) || key == "start") continue;
    bool is_axis = false;
    for (const SpecAxis& a : scenario.axes) is_axis |= a.key == key;
    if (is_axis) continue;
    std::vector<json> patches;
    for (const json& v : Values(j[key], it.value(), "$." + key)) patches.push_back({{key, v}});
    axes.push_back(checked(patches, j[key], "$." + key));
  }
  if (j.contains("start")) {
    const json& start = j["start"];
    const bool poses = start.is_object() && start.contains("poses");
    axes.push_back(checked(Starts(start, "$.start", seed_count), poses ? start["poses"] : json(),
                           poses ? "$.start.poses" : "$.start.sampled"));
  }
  return Product(axes, limit, seed_count, "$");
}

// Every law configuration one controller entry asks for: its parameters set or swept
// (the twist laws' gains in their own grammar), each value checked where the spec gives it,
// on the spec's first scenario variant (whether a law can work on a scenario depends on its
// parameters: the moments law on the dots' layout; every variant is checked below).
std::vector<json> ControllerVariants(const json& cj, const std::string& p, const std::string& scenario_name,
                                     const ScenarioEntry& scenario, const json& scenario_params, const json& episode,
                                     int64_t limit, int64_t episodes_each) {
  if (!cj.is_object()) Fail(p, "expected an object {name, parameters…}");
  if (!cj.contains("name")) Fail(p, "missing 'name'");
  const std::string name = String(cj["name"], p + ".name");
  const bool twist = scenario.command == CommandKind::kTwist;
  json defaults;
  try {
    defaults = twist ? Controllers().Find(name).defaults : TcpServoLaws().Find(name).defaults;
  } catch (const ConfigError& e) {
    Fail(p + ".name", e.what());
  }
  if (twist && !cj.contains("gains")) Fail(p, "missing 'gains'");
  // each field's values, and the law with every field at its first value: each value is
  // checked with the others there (fields that constrain each other, e.g. an external
  // law's images and protocol, are checked together)
  std::vector<std::pair<std::string, std::vector<json>>> fields;
  json first = {{"name", name}};
  for (auto it = cj.begin(); it != cj.end(); ++it) {
    if (it.key() == "name") continue;
    const std::string pp = p + "." + it.key();
    if (!defaults.contains(it.key())) {
      std::string known;
      for (auto d = defaults.begin(); d != defaults.end(); ++d) known += ", " + d.key();
      Fail(pp, "unknown key (known here: name" + known + ")");
    }
    fields.emplace_back(it.key(), it.key() == "gains" && twist ? Gains(it.value(), pp)
                                                               : Values(it.value(), defaults[it.key()], pp));
    first[it.key()] = fields.back().second.front();
  }
  auto check = [&](const json& controller) {
    EpisodeConfigFromJson({{"scenario", scenario_name},
                           {"controller", controller},
                           {"episode", episode},
                           {"scenario_params", scenario_params}});
  };
  // the law with every field at its first value: a refusal is the field's whose default
  // instead makes it pass (a bad label is the label's, not the command's beside it)
  try {
    check(first);
  } catch (const ConfigError& e) {
    for (const auto& [key, values] : fields) {
      json without = first;
      without[key] = defaults[key];
      try {
        check(without);
      } catch (const ConfigError&) {
        continue;
      }
      const bool listed = values.size() > 1 || cj[key].is_array();
      Fail(p + "." + key + (listed ? "[0]" : ""), e.what());
    }
    Fail(p, e.what());   // fields that only together are refused
  }
  std::vector<std::vector<json>> params;
  for (const auto& [key, values] : fields) {
    const std::string pp = p + "." + key;
    const bool listed = values.size() > 1 || cj[key].is_array();
    std::vector<json> patches;
    for (size_t i = 0; i < values.size(); ++i) {
      json controller = first;
      controller[key] = values[i];
      try {
        if (i > 0) check(controller);   // the first values were checked together above
      } catch (const ConfigError& e) {
        Fail(listed ? pp + "[" + std::to_string(i) + "]" : pp, e.what());
      }
      patches.push_back({{key, values[i]}});
    }
    params.push_back(patches);
  }
  std::vector<json> out;
  for (json law : Product(params, limit, episodes_each, p)) {
    law["name"] = name;
    out.push_back(law);
  }
  return out;
}

// Every controller entry's law configurations, each making episodes_each episodes: the
// whole count is known (and refused above max_episodes) before any episode is made.
std::vector<std::vector<json>> LawConfigurations(const json& controllers, const std::string& scenario_name,
                                                 const ScenarioEntry& scenario, const json& scenario_params,
                                                 const json& episode, int64_t episodes_each, int64_t max_episodes) {
  CheckEpisodeCount(episodes_each, max_episodes, "$");
  std::vector<std::vector<json>> laws;
  int64_t count = 0;
  for (size_t c = 0; c < controllers.size(); ++c) {
    const std::string p = "$.controllers[" + std::to_string(c) + "]";
    laws.push_back(
        ControllerVariants(controllers[c], p, scenario_name, scenario, scenario_params, episode, max_episodes, episodes_each));
    count = std::min(std::numeric_limits<int64_t>::max() - 1, count) +
            TimesSaturated(episodes_each, static_cast<int64_t>(laws.back().size()));
    CheckEpisodeCount(count, max_episodes, "$");
  }
  return laws;
}

// The "perturbation" axis: each entry a patch of episode.perturbation (fields of
// PerturbationConfig; {} is none), checked here so that a bad one names its entry.
std::vector<json> PerturbationVariants(const json& j, const json& episode) {
  if (!j.contains("perturbation")) return {episode};
  const json& list = NonEmptyArray(j["perturbation"], "$.perturbation");
  std::vector<json> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "$.perturbation[" + std::to_string(i) + "]";
    if (!list[i].is_object()) Fail(p, "expected an object of perturbation fields, e.g. {\"pixel_noise_px\": 1}");
    json e = episode;
    json perturbation = e.value("perturbation", json::object());
    perturbation.update(list[i], true);   // nested objects (image) merged, not replaced
    e["perturbation"] = perturbation;
    PerturbationConfig check;
    try {
      FromJson(perturbation, p, &check);
    } catch (const ConfigError& ex) {
      Refuse(ex);
    }
    out.push_back(e);
  }
  return out;
}

// The episodes of one resolved law × scenario variant, one per seed, the configuration
// patched per seed rather than resolved again (10^5 episodes expand in about a second);
// one that repeats an earlier episode (its seed draws nothing) is collapsed.
void AddSeedEpisodes(const EpisodeConfig& base, size_t variant, const std::vector<uint64_t>& seeds,
                     const ScenarioEntry& scenario, const std::string& code_version, std::set<std::string>* seen,
                     SweepSpec* spec, const EpisodeSink& emit) {
  const std::string group_key = GroupKey(base);
  const json start = base.scenario_params.value("start", json::object());
  const bool sampled = start.value("sampled", false);
  spec->seeds_draw_calibration |= scenario.draws_from_seed(base.scenario_params);
  spec->seeds_draw_perturbation |= base.episode.perturbation.DrawsFromSeed();
  const bool draws_from_seed =
      scenario.draws_from_seed(base.scenario_params) || base.episode.perturbation.DrawsFromSeed();
  // what the episode is: its fields that differ from their defaults (a field added at its
  // default leaves every id as it was)
  json identity = EpisodeIdentity(base);
  for (size_t s = 0; s < seeds.size(); ++s) {
    SweepEpisode e;
    e.index = static_cast<int>(spec->episode_count);
    e.config = base;
    e.config.seed = seeds[s];
    identity["seed"] = seeds[s];
    // a sampled start draws from its own stream and the episode's seed
    if (sampled) {
      const uint64_t start_seed = start["seed"].get<uint64_t>() * 7919 + seeds[s];
      e.config.scenario_params["start"]["seed"] = start_seed;
      identity["scenario_params"]["start"]["seed"] = start_seed;
    }
    const std::string full = identity.dump();
    std::string what_it_runs = full;
    if (!draws_from_seed) {
      identity.erase("seed");
      what_it_runs = identity.dump();
    }
    if (!seen->insert(StableHash(what_it_runs)).second) {
      ++spec->collapsed;
      continue;
    }
    e.id = StableHash(full + "\n" + code_version);
    e.group_key = group_key;
    e.setting = static_cast<int>(variant * seeds.size() + s);
    emit(std::move(e));
    ++spec->episode_count;
  }
}

// What the user should know of an expansion: repeats left out, one noise draw shared by
// every sampled start.
void Warn(const json& j, const std::vector<uint64_t>& seeds, SweepSpec* out) {
  SweepSpec& spec = *out;
  if (spec.collapsed > 0) {
    spec.warnings.push_back(std::to_string(spec.collapsed) + " of the spec's " +
                            std::to_string(spec.collapsed + spec.episode_count) +
                            " episodes repeat another but for a seed that draws nothing (no calibration noise); "
                            "running the " + std::to_string(spec.episode_count) + " distinct ones");
  }
  // sampled starts with one seed: every start shares the one calibration-noise draw
  const json& start = j.contains("start") ? j["start"] : json();
  if (seeds.size() == 1 && start.is_object() && start.contains("sampled") && start["sampled"].value("count", 1) > 1) {
    const bool calibration = spec.seeds_draw_calibration, perturbation = spec.seeds_draw_perturbation;
    if (calibration || perturbation) {
      const std::string what = calibration && perturbation ? "calibration-noise draw and one pixel-noise/dropout sequence"
                               : calibration              ? "calibration-noise draw"
                                                          : "pixel-noise/dropout sequence";
      spec.warnings.push_back("every sampled start shares one " + what + " (seed " + std::to_string(seeds[0]) +
                              "): n counts starts, not noise draws");
    }
  }
}

SweepSpec ParseSingleSpec(const json& j, const std::string& code_version, int64_t max_episodes,
                          const EpisodeSink& emit);

// A spec of parts: each part expanded as a spec of its own with the shared controllers,
// seeds and episode settings, then appended. A part's settings are numbered after the
// previous parts' (a setting pairs episodes of one part across laws), its group keys start
// with its name, and a part's refusal names it ("$.parts[2] (poster/hard): ...").
SweepSpec ParsePartsSpec(const json& j, const std::string& code_version, int64_t max_episodes,
                         const EpisodeSink& emit) {
  // "suite": what a suite's spec says of itself (bench/suite.h), read by its scorecard
  OnlyKeys(j, "$", {"format", "name", "controllers", "parts", "seeds", "repetitions", "episode", "plugins", "suite"});
  SweepSpec spec;
  spec.source = j;
  spec.name = j.contains("name") ? String(j["name"], "$.name") : "sweep";
  if (!j.contains("controllers")) Fail("$", "missing 'controllers'");
  const json& parts = NonEmptyArray(j["parts"], "$.parts");
  std::set<std::string> names;
  int setting_base = 0;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string p = "$.parts[" + std::to_string(i) + "]";
    const json& part = parts[i];
    if (!part.is_object()) Fail(p, std::string("expected an object, got ") + part.type_name());
    if (!part.contains("name")) Fail(p, "missing 'name'");
    const std::string name = String(part["name"], p + ".name");
    if (name.empty() || !names.insert(name).second) Fail(p + ".name", "'" + name + "' is empty or given twice");
    json tags = part.value("tags", json::object());
    if (!tags.is_object()) Fail(p + ".tags", "expected an object of strings");
    for (auto it = tags.begin(); it != tags.end(); ++it) {
      if (!it.value().is_string()) Fail(p + ".tags." + it.key(), "expected a string");
    }
    for (const char* own : {"format", "plugins", "parts", "suite"}) {
      if (part.contains(own)) Fail(p + "." + own, "is the top level's, not a part's");
    }
    json sub = part;
    sub.erase("tags");
    sub["format"] = 1;
    if (!part.contains("controllers")) sub["controllers"] = j["controllers"];   // a part may run fewer laws
    for (const char* shared : {"seeds", "repetitions"}) {
      if (j.contains(shared) && !sub.contains("seeds") && !sub.contains("repetitions")) sub[shared] = j[shared];
    }
    if (j.contains("episode")) {
      json episode = j["episode"];
      if (!episode.is_object()) Fail("$.episode", "expected an object");
      if (sub.contains("episode")) {
        if (!sub["episode"].is_object()) Fail(p + ".episode", "expected an object");
        episode.merge_patch(sub["episode"]);
      }
      sub["episode"] = episode;
    }
    SweepSpec one;
    int settings = 0;
    // each of the part's episodes, numbered after the previous parts', to the spec's sink
    const EpisodeSink into_spec = [&](SweepEpisode&& e) {
      settings = std::max(settings, e.setting + 1);
      e.index = static_cast<int>(spec.episode_count++);
      e.setting += setting_base;
      e.group_key = name + ": " + e.group_key;
      e.part = name;
      e.tags = tags;
      emit(std::move(e));
    };
    try {
      one = ParseSingleSpec(sub, code_version, max_episodes - spec.episode_count, into_spec);
    } catch (const UsageError& e) {
      std::string what = e.what();
      const std::string prefix = "sweep spec: ";
      if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
      Fail(p + " (" + name + ")", what);
    }
    // the workers' first renderer; a part of another size has its own (bench/sweep.cc)
    if (i == 0) spec.width = one.width, spec.height = one.height, spec.multisamples = one.multisamples;
    setting_base += settings;
    spec.collapsed += one.collapsed;
    for (const std::string& w : one.warnings) spec.warnings.push_back(name + ": " + w);
  }
  return spec;
}

}  // namespace

SweepSpec ParseSweepSpec(const json& j, const std::string& code_version, int64_t max_episodes,
                         const EpisodeSink& sink) {
  if (max_episodes < 1) throw UsageError("--max-episodes must be at least 1");
  if (!j.is_object()) Fail("$", std::string("expected an object, got ") + j.type_name());
  if (!j.contains("format")) Fail("$", "missing 'format' (this is format 1)");
  if (Integer(j["format"], "$.format", 0, 1000) != 1) Fail("$.format", "unsupported format (this is format 1)");
  std::vector<SweepEpisode> episodes;
  const EpisodeSink keep = [&](SweepEpisode&& e) { episodes.push_back(std::move(e)); };
  const EpisodeSink& emit = sink ? sink : keep;
  SweepSpec spec = j.contains("parts") ? ParsePartsSpec(j, code_version, max_episodes, emit)
                                       : ParseSingleSpec(j, code_version, max_episodes, emit);
  spec.episodes = std::move(episodes);
  return spec;
}

namespace {

SweepSpec ParseSingleSpec(const json& j, const std::string& code_version, int64_t max_episodes,
                          const EpisodeSink& emit) {
  if (max_episodes < 1) throw UsageError("sweep spec: the parts expand to more episodes than the limit (--max-episodes N raises it)");
  SweepSpec spec;
  spec.source = j;
  if (!j.is_object()) Fail("$", std::string("expected an object, got ") + j.type_name());
  if (!j.contains("format")) Fail("$", "missing 'format' (this is format 1)");
  if (Integer(j["format"], "$.format", 0, 1000) != 1) Fail("$.format", "unsupported format (this is format 1)");
  spec.name = j.contains("name") ? String(j["name"], "$.name") : "sweep";
  const std::string scenario_name = j.contains("scenario") ? String(j["scenario"], "$.scenario") : kDefaultScenario;
  const ScenarioEntry* scenario = nullptr;
  try {
    scenario = &Scenarios().Find(scenario_name);
  } catch (const ConfigError& e) {
    Fail("$.scenario", e.what());
  }
  // the keys: the sweep's own, the scenario's axes, and its parameters by name
  // "plugins" were loaded before (LoadSweepSpec, LoadSpecPlugins): their laws are known here
  std::set<std::string> allowed = {"format", "name",  "scenario", "controllers", "seeds",
                                   "repetitions", "episode", "perturbation", "plugins"};
  for (const SpecAxis& a : scenario->axes) allowed.insert(a.key);
  for (auto it = scenario->defaults.begin(); it != scenario->defaults.end(); ++it) allowed.insert(it.key());
  OnlyKeys(j, "$", allowed);
  const std::vector<uint64_t> seeds = Seeds(j);

  // the loop's settings, shared by every episode (and the workers' renderer)
  const json episode = j.contains("episode") ? j["episode"] : json::object();
  LoopConfig loop;
  scenario->loop_defaults(&loop);
  try {
    FromJson(episode, "$.episode", &loop);
  } catch (const ConfigError& e) {
    Refuse(e);
  }
  if (loop.perception == "ideal" && !scenario->ideal_perception) {
    Fail("$.episode.perception", "scenario " + scenario_name + " has no ideal perception");
  }
  spec.width = loop.width;
  spec.height = loop.height;
  spec.multisamples = loop.multisamples;

  CheckEpisodeCount(static_cast<int64_t>(seeds.size()), max_episodes, "$");
  const std::vector<json> variants = ScenarioVariants(j, *scenario, static_cast<int>(seeds.size()), max_episodes);
  const std::vector<json> episodes = PerturbationVariants(j, episode);
  std::set<std::string> seen;   // hashes of episodes by what they run: the seed left out where it draws nothing
  if (!j.contains("controllers")) Fail("$", "missing 'controllers'");
  const json& controllers = NonEmptyArray(j["controllers"], "$.controllers");
  const int64_t per_law = TimesSaturated(TimesSaturated(static_cast<int64_t>(seeds.size()), episodes.size()),
                                         static_cast<int64_t>(variants.size()));
  const std::vector<std::vector<json>> laws =
      LawConfigurations(controllers, scenario_name, *scenario, variants.empty() ? json::object() : variants.front(),
                        episode, per_law, max_episodes);
  for (size_t c = 0; c < controllers.size(); ++c) {
    const std::string p = "$.controllers[" + std::to_string(c) + "]";
    for (const json& controller : laws[c]) {
      for (size_t e = 0; e < episodes.size(); ++e) {
        for (size_t v = 0; v < variants.size(); ++v) {
          // resolved and validated once; the seeds only patch it
          EpisodeConfig base;
          try {
            base = EpisodeConfigFromJson({{"scenario", scenario_name}, {"controller", controller}, {"seed", seeds[0]},
                                          {"episode", episodes[e]}, {"scenario_params", variants[v]}});
          } catch (const ConfigError& ex) {
            Fail(p, ex.what());
          }
          // the setting pairs episodes across laws: same perturbation, variant and seed
          AddSeedEpisodes(base, e * variants.size() + v, seeds, *scenario, code_version, &seen, &spec, emit);
        }
      }
    }
  }
  Warn(j, seeds, &spec);
  return spec;
}

}  // namespace

SweepSpec LoadSweepSpec(const std::string& path, const std::string& code_version, int64_t max_episodes) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw EnvironmentError("cannot read sweep spec '" + path + "'");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  json j;
  try {
    j = ParseJsonStrict(text);
  } catch (const ConfigError& e) {   // a syntax error, a number out of range, a key twice, too deep
    throw UsageError("sweep spec '" + path + "' is not valid JSON: " + e.what());
  }
  // the plug-ins first (their laws are named below), by absolute path from here on: the
  // sweep folder's copy of the spec lives elsewhere
  const std::string spec_dir = std::filesystem::absolute(path).parent_path().string();
  LoadSpecPlugins(j, spec_dir);
  if (j.is_object() && j.contains("plugins")) j["plugins"] = AbsolutePluginPaths(j["plugins"], spec_dir);
  SweepSpec spec = ParseSweepSpec(j, code_version, max_episodes);
  // an external law's command runs only where the command line allows it
  for (const SweepEpisode& e : spec.episodes) {
    if (e.config.controller.params.contains("command")) {   // a law in another process
      CheckCommandAllowed(e.config.controller.params.value("command", ""), "sweep spec '" + path + "'");
    }
  }
  return spec;
}

const char* DefaultSweepSpec() { return kDefaultSweepSpecJson; }

}  // namespace servobench
