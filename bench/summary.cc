#include "bench/summary.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "bench/run_record.h"
#include "bench/statistics.h"
#include "bench/sweep.h"
#include "harness/errors.h"
#include "harness/metrics.h"


namespace servobench {
namespace {

using nlohmann::json;

}  // namespace

json Quartiles(std::vector<double> v) {
  if (v.empty()) return {{"median", nullptr}, {"q1", nullptr}, {"q3", nullptr}, {"n", 0}};
  return {{"median", Quantile(v, 0.5)}, {"q1", Quantile(v, 0.25)}, {"q3", Quantile(v, 0.75)}, {"n", v.size()}};
}

json Distribution(const std::vector<double>& v) {
  json j = Quartiles(v);
  if (v.empty()) return j;
  j["iqm"] = InterquartileMean(v);
  const auto [lo, hi] = BootstrapMedianInterval(v);
  j["median_ci95"] = {lo, hi};
  return j;
}

namespace {

// whether more of a metric is better, by its declaration (nullopt: no better direction,
// or a metric no registered scenario declares, e.g. a plug-in's not loaded)
std::optional<bool> HigherIsBetter(const std::string& metric) {
  const std::optional<MetricSpec> m = FindDeclaredMetric(metric);
  if (!m || m->better == Better::kNeither) return std::nullopt;
  return m->better == Better::kHigher;
}

struct Group {
  const SweepEpisode* first = nullptr;   // its first episode: its configuration, part and tags
  int episodes = 0, recorded = 0, converged = 0;
  std::map<std::string, int> reasons;
  std::map<std::string, std::vector<double>> values;   // over converged episodes; task.NAME too
};

json GroupJson(const std::string& key, const Group& g) {
  // what the group shares: the law and its parameters, the scenario's settings but the
  // start (which its episodes draw)
  const EpisodeConfig& config = g.first->config;
  json settings = config.scenario_params;
  settings.erase("start");
  const auto [lo, hi] = WilsonInterval(g.converged, g.recorded);
  json j = {{"key", key},
            {"scenario", config.scenario},
            {"controller", config.controller.name},
            {"parameters", config.controller.params},
            {"settings", settings},
            {"perturbation", ToJson(config.episode.perturbation)},
            {"episodes", g.episodes},
            {"recorded", g.recorded},
            {"converged", g.converged},
            {kSuccessRate, g.recorded ? double(g.converged) / g.recorded : 0.0},
            {std::string(kSuccessRate) + "_ci95", {lo, hi}},
            {"reasons", g.reasons}};
  if (!g.first->part.empty()) {
    j["part"] = g.first->part;
    if (!g.first->tags.is_null()) j["tags"] = g.first->tags;
  }
  for (const auto& [k, v] : g.values) {
    if (k.rfind(kTaskMetricPrefix, 0) == 0) {
      j["task"][k.substr(std::string(kTaskMetricPrefix).size())] = Distribution(v);
    } else {
      j[k] = Distribution(v);
    }
  }
  return j;
}

}  // namespace

SummaryBuilder::SummaryBuilder(const SweepSpec& spec) {
  for (const SweepEpisode& e : spec.episodes) Plan(SweepEpisode(e));
  TakeSpec(spec);
}

SummaryBuilder::SummaryBuilder(const json& spec_source, const std::string& code_version, int64_t max_episodes) {
  TakeSpec(ParseSweepSpec(spec_source, code_version, max_episodes, [this](SweepEpisode&& e) { Plan(std::move(e)); }));
}

void SummaryBuilder::TakeSpec(const SweepSpec& spec) {
  spec_name_ = spec.name;
  spec_source_ = spec.source;
  collapsed_ = spec.collapsed;
  outcomes_.resize(planned_.size());
}

void SummaryBuilder::Plan(SweepEpisode&& e) {
  const auto [slot, fresh] = group_of_key_.emplace(e.group_key, static_cast<int>(groups_.size()));
  index_of_id_[e.id] = static_cast<int>(planned_.size());
  planned_.push_back({e.id, slot->second, e.config.seed, e.setting});
  if (!fresh) return;
  std::string law;
  if (!e.part.empty()) {   // a spec of parts: each episode's entry names its law
    try {
      law = LawKey(e.config);
    } catch (const UsageError&) {   // a law this build does not have (summarised from records)
      law = e.group_key.substr(e.part.size() + 2, e.group_key.find(' ', e.part.size() + 2) - e.part.size() - 2);
    }
  }
  groups_.push_back({e.group_key, std::move(e), law});
}

int SummaryBuilder::MetricId(const std::string& name) {
  const auto [it, fresh] = metric_ids_.emplace(name, static_cast<int>(metric_names_.size()));
  if (fresh) metric_names_.push_back(name);
  return it->second;
}

const double* SummaryBuilder::Outcome::Find(int metric) const {
  for (const auto& [id, v] : values) {
    if (id == metric) return &v;
  }
  return nullptr;
}

void SummaryBuilder::Add(const json& r, const std::string& where) {
  if (!r.contains("id") || !r["id"].is_string()) return;
  const auto it = index_of_id_.find(r["id"].get<std::string>());
  if (it == index_of_id_.end()) {   // another spec's, or another code version's: named, left out
    if (foreign_records_++ == 0) first_foreign_ = where;
    return;
  }
  if (!r.contains("metrics") || !r["metrics"].is_object()) {
    throw EnvironmentError("episode record without metrics at '" + where + "'");
  }
  const json& m = r["metrics"];
  Outcome read;
  read.recorded = true;
  read.where = where;
  read.converged = m.value("converged", false);
  read.reason = m.value("reason", "unknown");
  // every metric the episode measured (a metric it does not report is absent, not 0):
  // the loop's and the shared ones are its numbers, a scenario's own are under task
  for (const auto& [k, v] : m.items()) {
    if (v.is_number()) read.values.push_back({MetricId(k), v.get<double>()});
  }
  if (m.contains("task") && m["task"].is_object()) {
    for (const auto& [k, v] : m["task"].items()) {
      if (v.is_number()) read.values.push_back({MetricId(kTaskMetricPrefix + k), v.get<double>()});
    }
  }
  Outcome& o = outcomes_[it->second];
  if (o.recorded) {
    // deterministic episodes: two records of one must agree on all a summary reads
    if (o.converged != read.converged || o.reason != read.reason || o.values != read.values) {
      throw EnvironmentError("two records of episode " + it->first + " differ: '" + o.where + "' and '" + where + "'");
    }
    return;
  }
  o = std::move(read);
  if (metadata_.is_null() && r.contains("metadata")) metadata_ = r["metadata"];
  ++builds_[RecordBuild(r)];
}

json SummaryBuilder::EpisodeJson(size_t i) const {
  const Planned& e = planned_[i];
  const Outcome& o = outcomes_[i];
  const PlannedGroup& g = groups_[e.group];
  json metrics = json::object();
  for (const auto& [id, v] : o.values) metrics[metric_names_[id]] = v;
  json episode = {{"id", e.id}, {"group", g.key}, {"seed", e.seed}, {"converged", o.converged},
                  {"reason", o.reason}, {"metrics", std::move(metrics)}};
  if (!g.first.part.empty()) {   // a spec of parts: which part, and its tags (a suite's task, condition, third)
    episode["part"] = g.first.part;
    episode["law"] = g.law;
    episode["setting"] = e.setting;
    if (!g.first.tags.is_null()) episode["tags"] = g.first.tags;
  }
  return episode;
}

json SummaryBuilder::Finish() const {
  json summary = Head();
  json& episodes = summary["episodes"] = json::array();
  ForEachEpisode([&](const json& e) { episodes.push_back(e); });
  return summary;
}

void SummaryBuilder::ForEachEpisode(const std::function<void(const json&)>& episode) const {
  for (size_t i = 0; i < planned_.size(); ++i) {
    if (outcomes_[i].recorded) episode(EpisodeJson(i));
  }
}

json SummaryBuilder::Head(const json& extra_metadata) const {
  std::vector<Group> groups(groups_.size());
  std::vector<int> group_of(planned_.size());
  int recorded = 0;
  for (size_t i = 0; i < planned_.size(); ++i) {
    Group& g = groups[group_of[i] = planned_[i].group];
    g.first = &groups_[planned_[i].group].first;
    ++g.episodes;
    const Outcome& o = outcomes_[i];
    if (!o.recorded) continue;
    ++g.recorded;
    ++recorded;
    ++g.reasons[o.reason];
    if (o.converged) {
      for (const auto& [id, v] : o.values) g.values[metric_names_[id]].push_back(v);
    }
    g.converged += o.converged;
  }
  json out_groups = json::array();
  for (size_t g = 0; g < groups.size(); ++g) out_groups.push_back(GroupJson(groups_[g].key, groups[g]));
  int omitted = 0;
  json comparisons = Comparisons(group_of, &omitted);
  json meta = {{"spec_name", spec_name_},
               {"spec", spec_source_},
               {"episodes", planned_.size()},
               {"recorded", recorded},
               {"missing", static_cast<int>(planned_.size()) - recorded},
               {"builds", builds_},
               {"collapsed", collapsed_}};
  if (foreign_records_ > 0) meta["foreign_records"] = {{"count", foreign_records_}, {"first", first_foreign_}};
  if (omitted > 0) meta["comparisons_omitted"] = omitted;
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  meta["summarised_on"] = {{"hostname", host}, {"cores", std::thread::hardware_concurrency()}};
  if (!metadata_.is_null()) {
    for (const char* k : {"git_commit", "build", "servobench_version", "mujoco_version", "gl", "machine"}) {
      if (metadata_.contains(k)) meta[k] = metadata_[k];
    }
  }
  meta.update(extra_metadata);
  return {{"schema", "servobench.summary/3"},
          {"metadata", meta},
          {"groups", out_groups},
          {"comparisons", std::move(comparisons)}};
}

json WriteSummaryFile(const SummaryBuilder& builder, const std::string& path, const json& extra_metadata) {
  const json head = builder.Head(extra_metadata);
  std::string text = head.dump(2);
  text.pop_back();   // its closing brace: the episodes come last, one a line
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  AtomicFileWriter file(path);
  file.Write(text + ",\n  \"episodes\": [");
  bool first = true;
  builder.ForEachEpisode([&](const json& e) {
    file.Write(first ? "\n    " : ",\n    ");
    file.Write(e.dump());
    first = false;
  });
  file.Write(first ? "]\n}\n" : "\n  ]\n}\n");
  file.Commit();
  return head;
}

json SummaryBuilder::Comparisons(const std::vector<int>& group_of, int* omitted) const {
  // episodes that differ only by their law pair up: the same scenario, start, seed, noise
  std::map<int, std::vector<int>> by_setting;
  for (size_t i = 0; i < planned_.size(); ++i) {
    if (outcomes_[i].recorded) by_setting[planned_[i].setting].push_back(static_cast<int>(i));
  }
  // (group a, group b) → episodes; the first kMaxComparisons pairs of groups met, setting
  // by setting in the spec's order: 1000 laws of one setting are 499,500 pairs
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> pairs;
  std::set<std::pair<int, int>> left_out;
  for (const auto& [setting, members] : by_setting) {
    for (size_t x = 0; x < members.size(); ++x) {
      for (size_t y = x + 1; y < members.size(); ++y) {
        int a = members[x], b = members[y];
        if (group_of[a] == group_of[b]) continue;
        if (group_of[a] > group_of[b]) std::swap(a, b);
        const std::pair<int, int> key = {group_of[a], group_of[b]};
        const auto it = pairs.find(key);
        if (it != pairs.end()) {
          it->second.push_back({a, b});
        } else if (pairs.size() < static_cast<size_t>(kMaxComparisons)) {
          pairs[key].push_back({a, b});
        } else {
          left_out.insert(key);
        }
      }
    }
  }
  *omitted = static_cast<int>(left_out.size());
  // the metrics with a better direction, "success" first
  std::vector<std::pair<int, bool>> metrics = {{-1, true}};
  for (size_t id = 0; id < metric_names_.size(); ++id) {
    if (const auto higher = HigherIsBetter(metric_names_[id])) metrics.push_back({static_cast<int>(id), *higher});
  }
  // each pair of groups on its own (seeded by its names: any order gives the same), on
  // every core
  std::vector<const std::pair<const std::pair<int, int>, std::vector<std::pair<int, int>>>*> work;
  for (const auto& entry : pairs) work.push_back(&entry);
  std::vector<json> results(work.size());
  const size_t threads = std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
  auto compare = [&](size_t first) {
    for (size_t w = first; w < work.size(); w += threads) {
      const auto& [groups, members] = *work[w];
      results[w] = ComparisonJson(groups_[groups.first].key, groups_[groups.second].key, members, metrics);
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(compare, t);
  compare(0);
  for (std::thread& t : pool) t.join();
  return results;
}

json SummaryBuilder::ComparisonJson(const std::string& ka, const std::string& kb,
                                    const std::vector<std::pair<int, int>>& members,
                                    const std::vector<std::pair<int, bool>>& metrics) const {
  {
    json better = json::object();
    for (const auto& [metric, higher] : metrics) {
      std::vector<double> scores;
      for (const auto& [a, b] : members) {
        const Outcome &oa = outcomes_[a], &ob = outcomes_[b];
        double d = 0;
        if (metric < 0) {
          d = double(oa.converged) - double(ob.converged);
        } else {
          const double *va = oa.Find(metric), *vb = ob.Find(metric);
          if (!oa.converged || !ob.converged || !va || !vb) continue;
          d = higher ? *va - *vb : *vb - *va;
        }
        scores.push_back(d > 0 ? 1.0 : d < 0 ? 0.0 : 0.5);
      }
      if (scores.empty()) continue;
      const std::string name = metric < 0 ? "success" : metric_names_[metric];
      const Improvement p =
          ProbabilityOfImprovement(scores, std::stoull(StableHash(ka + "\n" + kb + "\n" + name), nullptr, 16));
      better[name] = {{"probability", p.probability}, {"ci95", {p.low, p.high}}, {"n", scores.size()}};
    }
    return {{"a", ka}, {"b", kb}, {"pairs", members.size()}, {"a_better", better}};
  }
}

json ReadSummaryFile(const std::string& dir) {
  const std::string path = dir + "/summary.json";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EnvironmentError("cannot read '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw UsageError("'" + path + "' is not JSON: " + e.what());
  }
}

json Summarize(const SweepSpec& spec, const std::vector<json>& records) {
  SummaryBuilder builder(spec);
  for (size_t i = 0; i < records.size(); ++i) builder.Add(records[i], "record " + std::to_string(i));
  return builder.Finish();
}

namespace {

// a JSON value as "path=value" pairs, objects flattened with dots ("settings.calibration=coarse")
void Flatten(const json& j, const std::string& path, std::map<std::string, std::string>* out) {
  if (j.is_object() && !j.empty()) {
    for (auto it = j.begin(); it != j.end(); ++it) Flatten(it.value(), path.empty() ? it.key() : path + "." + it.key(), out);
    return;
  }
  (*out)[path] = j.is_string() ? j.get<std::string>() : j.dump();
}

}  // namespace

std::map<std::string, std::string> GroupFields(const json& g) {
  json identity = {{"law", g["controller"]},           {"parameters", g["parameters"]},
                   {"scenario", g["scenario"]},        {"settings", g["settings"]},
                   {"perturbation", g["perturbation"]}};
  if (g.contains("tags")) identity["tags"] = g["tags"];
  std::map<std::string, std::string> flat;
  Flatten(identity, "", &flat);
  return flat;
}

bool FieldNames(const std::string& path, const std::string& field) {
  return path == field || path.rfind(field + ".", 0) == 0 ||
         (path.size() > field.size() && path.compare(path.size() - field.size() - 1, std::string::npos, "." + field) == 0);
}

namespace {

std::string Number(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}

struct Row {
  std::string label;
  int n = 0, k = 0;
  std::map<std::string, std::vector<double>> values;   // converged episodes' metrics (pooled rows)
  std::map<std::string, double> medians;               // or the group's own
};

std::string RowsText(const std::vector<Row>& rows) {
  size_t width = 5;
  for (const Row& r : rows) width = std::max(width, r.label.size());
  width = std::min<size_t>(width, 72);   // a longer label takes its own line
  auto padded = [&](const std::string& text) {
    return text.size() > width ? text + "\n" + std::string(width, ' ') : text + std::string(width - text.size(), ' ');
  };
  std::string out = padded("group") + "  converged  success [95% Wilson]\n";
  char numbers[96];
  for (const Row& r : rows) {
    const auto [lo, hi] = WilsonInterval(r.k, r.n);
    std::snprintf(numbers, sizeof(numbers), "  %4d/%-4d  %.2f [%.2f, %.2f]\n", r.k, r.n,
                  r.n ? double(r.k) / r.n : 0.0, lo, hi);
    out += padded(r.label) + numbers;
    std::map<std::string, double> medians = r.medians;
    for (const auto& [name, v] : r.values) medians[name] = Quantile(v, 0.5);
    std::string text = "    medians over converged episodes:";
    for (const auto& [name, m] : medians) {
      const std::string item = " " + name + " " + Number(m);
      if (text.size() + item.size() > 100) {
        out += text + "\n";
        text = "     ";
      }
      text += item;
    }
    if (!medians.empty()) out += text + "\n";
  }
  return out;
}

// Pooled rows: groups that differ only in the pooled field are one row; the row names what
// tells it from the other rows
std::vector<Row> PooledRows(const json& summary, const std::string& pool) {
  const json& groups = summary.at("groups");
  std::vector<Row> rows;
  std::map<std::string, std::map<std::string, std::string>> identity_of;   // group key → identity without the field
  std::set<std::string> fields;
  bool found = false;
  for (const json& g : groups) {
    std::map<std::string, std::string> identity = GroupFields(g);
    for (const auto& [path, value] : identity) fields.insert(path);
    // pooled over a tag (a suite's task, condition, third): what the tags decide (the
    // scenario, its settings, the perturbation) pools with it
    bool over_tag = false;
    for (const auto& [path, value] : identity) over_tag |= path.rfind("tags.", 0) == 0 && FieldNames(path, pool);
    for (auto it = identity.begin(); it != identity.end();) {
      const bool decided = over_tag && it->first != "law" && it->first.rfind("parameters.", 0) != 0 &&
                           it->first.rfind("tags.", 0) != 0;
      if (decided) {
        it = identity.erase(it);
        continue;
      }
      const bool pooled = FieldNames(it->first, pool);
      found |= pooled;
      it = pooled ? identity.erase(it) : ++it;
    }
    identity_of[g["key"].get<std::string>()] = std::move(identity);
  }
  if (!found) {
    std::string known;
    for (const std::string& f : fields) known += (known.empty() ? "" : ", ") + f;
    throw UsageError("summary --pool: no group has a field '" + pool + "' (fields: " + known + ")");
  }
  // the fields that differ between the pooled rows name them
  std::map<std::string, std::set<std::string>> values_of;
  for (const auto& [key, identity] : identity_of) {
    for (const auto& [path, value] : identity) values_of[path].insert(value);
  }
  std::map<std::map<std::string, std::string>, int> row_of;
  std::map<std::string, int> row_of_group;
  for (const json& g : groups) {
    const std::map<std::string, std::string>& identity = identity_of[g["key"].get<std::string>()];
    const auto [it, fresh] = row_of.emplace(identity, static_cast<int>(rows.size()));
    if (fresh) {
      // named by the law and what tells the rows apart: a suite's tags where they are (its
      // task and condition decide the settings), else every field that differs
      Row r;
      r.label = identity.count("law") ? identity.at("law") : "";
      bool tagged = false;
      for (const auto& [path, value] : identity) tagged |= path.rfind("tags.", 0) == 0;
      for (const auto& [path, value] : identity) {
        const bool naming = !tagged || path.rfind("tags.", 0) == 0 || path.rfind("parameters.", 0) == 0;
        if (path != "law" && naming && values_of[path].size() > 1) {
          r.label += " " + (path.rfind("tags.", 0) == 0 ? path.substr(5) : path) + "=" + value;
        }
      }
      r.label += " (pooled over " + pool + ")";
      rows.push_back(std::move(r));
    }
    row_of_group[g["key"].get<std::string>()] = it->second;
    rows[it->second].n += g["recorded"].get<int>();
    rows[it->second].k += g["converged"].get<int>();
  }
  for (const json& e : summary.at("episodes")) {
    if (!e.value("converged", false)) continue;
    const auto it = row_of_group.find(e["group"].get<std::string>());
    if (it == row_of_group.end()) continue;
    for (auto m = e["metrics"].begin(); m != e["metrics"].end(); ++m) {
      if (m.value().is_number()) rows[it->second].values[m.key()].push_back(m.value().get<double>());
    }
  }
  return rows;
}

}  // namespace

std::string SummaryTable(const json& summary, const std::string& pool) {
  const json& groups = summary.at("groups");
  std::vector<Row> rows;
  if (pool.empty()) {
    for (const json& g : groups) {
      Row r;
      r.label = g["key"].get<std::string>();
      r.n = g["recorded"].get<int>();
      r.k = g["converged"].get<int>();
      for (auto it = g.begin(); it != g.end(); ++it) {
        if (it.value().is_object() && it.value().contains("median") && it.value()["median"].is_number()) {
          r.medians[it.key()] = it.value()["median"].get<double>();
        }
      }
      rows.push_back(std::move(r));
    }
    return RowsText(rows);
  }
  return RowsText(PooledRows(summary, pool));
}

}  // namespace servobench
