#include "bench/compare.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "harness/errors.h"

namespace servobench {

// success rate in its own unit (a fraction), the others in theirs; on the same kind of
// machine a build's summaries are bit-identical, and these allow well under what a real
// regression moves (a final pose 1.5x worse, an axis estimate 70% further off)
std::vector<Tolerance> DefaultTolerances() {
  return {{"success_rate", true, 0.10, 0},
          {"iterations", false, 2, 0.10},
          {"final_position_error_mm", false, 0.2, 0.2},
          {"final_rotation_error_deg", false, 0.05, 0.2},
          {"path_length_m", false, 0.01, 0.2},
          {"image_straightness", true, 0.05, 0},
          // the head scenarios' own (metrics.task): how well the axis and the peg end up
          {"task.axis_angle_deg", false, 0.02, 0.3},
          {"task.lateral_misalignment_mm", false, 0.2, 0.3},
          {"task.yaw_misalignment_deg", false, 0.1, 0.3},
          {"task.chose_right_hole", true, 0, 0}};
}

namespace {

using nlohmann::json;

// the settings the two specs give differently, one line each ("peg: [..] -> [..]")
std::vector<std::string> SpecDifferences(const json& a, const json& b) {
  std::vector<std::string> out;
  json keys = a;
  keys.update(b);
  for (auto it = keys.begin(); it != keys.end(); ++it) {
    const std::string& k = it.key();
    const std::string va = a.contains(k) ? a[k].dump() : "(none)";
    const std::string vb = b.contains(k) ? b[k].dump() : "(none)";
    if (va == vb) continue;
    auto cut = [](const std::string& t) { return t.size() > 60 ? t.substr(0, 57) + "..." : t; };
    out.push_back(k + ": " + cut(va) + " -> " + cut(vb));
  }
  return out;
}

json Load(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw EnvironmentError(std::string("cannot read ") + what + " '" + path + "'");
  try {
    return json::parse(in);
  } catch (const std::exception&) {
    throw UsageError(std::string(what) + " '" + path + "' is not valid JSON");
  }
}

// the value compared: success rate itself, medians of the others ("task.NAME": of the
// scenario's own metric NAME)
const json* Value(const json& group, const char* metric) {
  const std::string name = metric;
  const json* holder = &group;
  std::string key = name;
  if (name.rfind("task.", 0) == 0) {
    if (!group.contains("task")) return nullptr;
    holder = &group["task"];
    key = name.substr(5);
  }
  if (!holder->contains(key)) return nullptr;
  const json& v = (*holder)[key];
  if (v.is_number()) return &v;
  if (v.is_object() && v.contains("median") && v["median"].is_number()) return &v["median"];
  return nullptr;
}

std::string Show(const json* v) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v->get<double>());
  return buf;
}

// the default gates, with a file's {metric: {abs, rel}} over them
std::vector<Tolerance> ReadTolerances(const std::string& path) {
  std::vector<Tolerance> tolerances = DefaultTolerances();
  if (!path.empty()) {
    const json t = Load(path, "tolerances");
    if (!t.is_object()) throw UsageError("tolerances: expected an object of metric: {abs, rel}");
    for (auto it = t.begin(); it != t.end(); ++it) {
      Tolerance* match = nullptr;
      for (Tolerance& d : tolerances) match = it.key() == d.metric ? &d : match;
      if (!match) throw UsageError("tolerances: unknown metric '" + it.key() + "'");
      if (!it.value().is_object()) throw UsageError("tolerances: " + it.key() + ": expected {abs, rel}");
      for (auto f = it.value().begin(); f != it.value().end(); ++f) {
        if ((f.key() != "abs" && f.key() != "rel") || !f.value().is_number() || f.value().get<double>() < 0) {
          throw UsageError("tolerances: " + it.key() + "." + f.key() + ": expected abs or rel >= 0");
        }
        (f.key() == "abs" ? match->abs : match->rel) = f.value().get<double>();
      }
    }
  }
  return tolerances;
}

}  // namespace

int RunCompareCommand(const std::string& base_path, const std::string& new_path,
                      const std::string& tolerances_path, bool allow_spec_change) {
  const json base = Load(base_path, "summary"), now = Load(new_path, "summary");
  for (const json* s : {&base, &now}) {
    // /1 listed every statistic, with 0 where a scenario measured nothing; /2 lists what
    // was measured: either side's missing metric is simply not compared
    if (!s->contains("schema") ||
        ((*s)["schema"] != "servobench.summary/1" && (*s)["schema"] != "servobench.summary/2")) {
      throw UsageError("'" + std::string(s == &base ? base_path : new_path) +
                       "' is not a servobench.summary/1 or /2 file");
    }
  }
  // the same episodes? a summary of another spec compares other things
  const json no_spec = json::object();
  const json& base_spec = base["metadata"].contains("spec") ? base["metadata"]["spec"] : no_spec;
  const json& new_spec = now["metadata"].contains("spec") ? now["metadata"]["spec"] : no_spec;
  const std::vector<std::string> differences = SpecDifferences(base_spec, new_spec);
  if (!differences.empty() && !allow_spec_change) {
    throw UsageError("compare: the summaries come from different specs (" + differences.front() +
                     (differences.size() > 1 ? ", and more" : "") + "); --allow-spec-change compares them anyway");
  }
  for (const std::string& d : differences) std::printf("spec %s\n", d.c_str());
  const std::vector<Tolerance> tolerances = ReadTolerances(tolerances_path);
  std::map<std::string, const json*> new_groups;
  for (const json& g : now["groups"]) new_groups[g["key"].get<std::string>()] = &g;

  int regressions = 0;
  std::printf("%-62s %-26s %10s %10s %10s  %s\n", "group", "metric", "base", "new", "delta", "");
  for (const json& b : base["groups"]) {
    const std::string key = b["key"].get<std::string>();
    const auto it = new_groups.find(key);
    if (it == new_groups.end()) {
      std::printf("%-62s %-26s %10s %10s %10s  REGRESSION (group missing)\n", key.c_str(), "-", "-", "-", "-");
      ++regressions;
      continue;
    }
    for (const Tolerance& t : tolerances) {
      const json* bv = Value(b, t.metric);
      const json* nv = Value(*it->second, t.metric);
      std::string flag = "ok";
      std::string delta = "-";
      if (!bv || !nv) {
        // measured on one side only: nothing to compare
        if (bv || nv) {
          std::printf("%-62s %-26s %10s %10s %10s  %s\n", key.c_str(), t.metric, Show(bv).c_str(),
                      Show(nv).c_str(), "-", bv ? "(not measured by new)" : "(not measured by base)");
        }
        continue;
      } else {
        const double d = nv->get<double>() - bv->get<double>();
        char buf[32];
        std::snprintf(buf, sizeof(buf), "%+.4g", d);
        delta = buf;
        const double allowed = std::max(t.abs, t.rel * std::abs(bv->get<double>()));
        const double worse = t.higher_is_better ? -d : d;
        if (worse > allowed + 1e-12) flag = "REGRESSION";
      }
      if (flag != "ok") ++regressions;
      std::printf("%-62s %-26s %10s %10s %10s  %s\n", key.c_str(), t.metric, Show(bv).c_str(),
                  Show(nv).c_str(), delta.c_str(), flag.c_str());
    }
  }
  for (const auto& [key, g] : new_groups) {
    bool in_base = false;
    for (const json& b : base["groups"]) in_base |= b["key"] == key;
    if (!in_base) std::printf("%-62s (new group, not compared)\n", key.c_str());
  }
  std::printf("compare: %d regression%s\n", regressions, regressions == 1 ? "" : "s");
  return regressions ? 1 : 0;
}

}  // namespace servobench
