#include "bench/suite.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "bench/run_record.h"
#include "bench/statistics.h"
#include "bench/sweep_spec.h"
#include "config/json_archive.h"
#include "controllers/registry.h"
#include "harness/errors.h"
#include "harness/scenario.h"

namespace servobench {
namespace {

using nlohmann::json;

constexpr uint64_t kBootstrapSeed = 20261218;   // every interval's resamples: deterministic

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw UsageError("suite " + where + ": " + what);
}

const json& Field(const json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) Fail(where, "missing '" + key + "'");
  return j[key];
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw EnvironmentError("cannot read '" + path + "'");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool TakesCalibration(const ScenarioEntry& scenario) {
  if (scenario.defaults.contains("calibration")) return true;
  for (const SpecAxis& a : scenario.axes) {
    if (a.key == "calibration") return true;
  }
  return false;
}

// one task × condition × third's part of the spec: its starts (the quick form's first
// `take`), the condition's calibration and perturbation
json Part(const json& task, const std::string& condition_name, const json& condition, int third, int take) {
  const ScenarioEntry& scenario = Scenarios().Find(task["scenario"].get<std::string>());
  const std::string name = task["name"].get<std::string>();
  json part = {{"name", name + "/" + condition_name + "/" + std::to_string(third)},
               {"tags", {{"task", name}, {"condition", condition_name}, {"third", std::to_string(third)}}},
               {"scenario", task["scenario"]}};
  json poses = json::array(), canonical = json::array(), params = json::array();
  for (const json& start : task["starts"]) {
    if (start["third"].get<int>() != third) continue;
    if (take > 0 && static_cast<int>(poses.size() + canonical.size() + params.size()) >= take) break;
    if (start.contains("start")) poses.push_back(start["start"]);
    if (start.contains("canonical")) canonical.push_back(start["canonical"]);
    if (start.contains("params")) params.push_back(start["params"]);
  }
  if (poses.empty() && canonical.empty() && params.empty()) return json();
  if (!poses.empty()) part["start"] = {{"poses", poses}};
  if (!canonical.empty()) part["canonical"] = canonical;
  // whole-parameter starts (the peg): each key swept over the starts' values
  for (const json& p : params) {
    for (auto it = p.begin(); it != p.end(); ++it) {
      if (!part.contains(it.key())) part[it.key()] = json::array();
      part[it.key()].push_back(it.value());
    }
  }
  if (condition.contains("calibration") && TakesCalibration(scenario)) {
    part["calibration"] = json::array({condition["calibration"]});
  }
  // the loop settings of the task (its timeout) and of the condition (its goal test: above
  // its noise floor), and the condition's perturbations
  json episode = task.value("episode", json::object());   // the task's own settings, then the condition's
  episode.merge_patch(condition.value("episode", json::object()));
  if (condition.contains("perturbation")) episode["perturbation"] = condition["perturbation"];
  if (!episode.empty()) part["episode"] = episode;
  return part;
}

}  // namespace

json ControllerEntry(const std::string& text) {
  json entry = {{"name", text}};
  if (!text.empty() && text.front() == '{') {
    try {
      entry = ParseJsonStrict(text);
    } catch (const ConfigError& e) {
      throw UsageError("suite run: --controller '" + text + "' is not valid JSON: " + e.what());
    }
  }
  if (entry.is_object() && entry.contains("name") && entry["name"].is_string() && !entry.contains("gains") &&
      Controllers().Has(entry["name"].get<std::string>())) {
    entry["gains"] = json::array({Controllers().Find(entry["name"].get<std::string>()).defaults["gains"]});
  }
  return entry;
}

namespace {

struct Counts {
  int n = 0, k = 0;
};

json RateJson(const Counts& c) {
  if (c.n == 0) return json();
  const auto [low, high] = WilsonInterval(c.k, c.n);
  return {{"k", c.k}, {"n", c.n}, {"rate", double(c.k) / c.n}, {"ci95", {low, high}}};
}

// The aggregate score: the mean over cells of their success rates, each cell (a task
// under a condition) weighing the same whatever its episode count. Its 95% interval: the
// 2.5% and 97.5% quantiles of the mean of the cells' rates drawn from their Jeffreys
// posteriors Beta(k + 1/2, n − k + 1/2), each cell independently. A bootstrap over each
// cell's episodes would give a cell of all successes (or all failures) no spread at all,
// however few its episodes; Jeffreys' interval is the Bayesian one whose coverage is
// close to Wilson's (Brown, Cai & DasGupta 2001).
struct Score {
  double value = 0, low = 0, high = 0;
};
Score AggregateScore(const std::vector<Counts>& cells, uint64_t seed, int draws = 4000) {
  Score out;
  if (cells.empty()) return out;
  for (const Counts& c : cells) out.value += double(c.k) / c.n / cells.size();
  std::mt19937_64 rng(seed);
  std::vector<double> means(draws);
  for (double& mean : means) {
    mean = 0;
    for (const Counts& c : cells) {
      const double a = std::gamma_distribution<double>(c.k + 0.5)(rng);
      const double b = std::gamma_distribution<double>(c.n - c.k + 0.5)(rng);
      mean += a / (a + b) / cells.size();
    }
  }
  // where cells sit at 0 or 1 the posteriors lie inside (0, 1) and the draws' quantiles can
  // miss the observed score: the interval is widened to hold it, as Brown, Cai & DasGupta's
  // modified Jeffreys interval puts its bound at 1 for k = n (at 0 for k = 0)
  out.low = std::min(Quantile(means, 0.025), out.value);
  out.high = std::max(Quantile(means, 0.975), out.value);
  return out;
}

double PooledIqm(const std::vector<std::vector<double>>& strata) {
  std::vector<double> all;
  for (const std::vector<double>& s : strata) all.insert(all.end(), s.begin(), s.end());
  return all.empty() ? 0.0 : InterquartileMean(all);
}

// the IQM of the converged episodes' times, with its stratified-bootstrap interval (strata:
// the rotation thirds), or null without converged episodes
json TimeJson(const std::map<std::string, std::vector<double>>& by_third) {
  std::vector<std::vector<double>> strata;
  size_t n = 0;
  for (const auto& [third, times] : by_third) {
    strata.push_back(times);
    n += times.size();
  }
  if (n == 0) return json();
  const auto [low, high] = StratifiedBootstrapInterval(strata, PooledIqm, kBootstrapSeed);
  return {{"iqm", PooledIqm(strata)}, {"ci95", {low, high}}, {"n", n}};
}

// Each law's outcome (converged, time) on each episode it ran, by (part, setting): the
// episodes two laws both ran are the same start, condition and seed
using PairedOutcomes = std::map<std::pair<std::string, int>, std::map<std::string, std::pair<bool, double>>>;

// the probability that law A beats law B on the episodes both ran: converged over not; both
// converged, the shorter time; else a tie
json Improvements(const json& laws, const PairedOutcomes& paired) {
  json improvement = json::array();
  for (auto a = laws.begin(); a != laws.end(); ++a) {
    for (auto b = laws.begin(); b != laws.end(); ++b) {
      if (a == b) continue;
      std::vector<double> scores;
      for (const auto& [where, outcomes] : paired) {
        const auto x = outcomes.find(a.key()), y = outcomes.find(b.key());
        if (x == outcomes.end() || y == outcomes.end()) continue;
        const auto [ca, ta] = x->second;
        const auto [cb, tb] = y->second;
        scores.push_back(ca != cb ? (ca ? 1.0 : 0.0) : !ca ? 0.5 : ta < tb ? 1.0 : ta > tb ? 0.0 : 0.5);
      }
      if (scores.empty()) continue;
      const Improvement p = ProbabilityOfImprovement(scores, kBootstrapSeed);
      improvement.push_back({{"law", a.key()}, {"over", b.key()}, {"probability", p.probability},
                             {"ci95", {p.low, p.high}}, {"pairs", scores.size()}});
    }
  }
  return improvement;
}

// `suite describe`: the suite's hash, its conditions, and per task its starts by third
void PrintSuite(const json& suite) {
  std::printf("%s (hash %s): %s\n", suite["suite"].get<std::string>().c_str(), SuiteHash(suite).c_str(),
              suite.value("doc", "").c_str());
  std::printf("conditions:\n");
  for (auto it = suite["conditions"].begin(); it != suite["conditions"].end(); ++it) {
    std::printf("  %-6s %s\n", it.key().c_str(), it.value().value("doc", "").c_str());
  }
  std::printf("tasks (starts per rotation third; the quick form takes %d of each):\n",
              suite.value("quick", json::object()).value("starts_per_third", 1));
  for (const json& task : suite["tasks"]) {
    int per[4] = {0, 0, 0, 0};
    double low = 1e9, high = -1e9;
    for (const json& s : task["starts"]) {
      ++per[s["third"].get<int>()];
      low = std::min(low, s.value("rotation_deg", 0.0));
      high = std::max(high, s.value("rotation_deg", 0.0));
    }
    std::printf("  %-16s %-12s %d/%d/%d starts, rotation %.0f-%.0f deg, hash %s: %s\n",
                task["name"].get<std::string>().c_str(), task["scenario"].get<std::string>().c_str(), per[1], per[2],
                per[3], low, high, task["starts_hash"].get<std::string>().c_str(), task.value("doc", "").c_str());
  }
}

}  // namespace

std::string SuitesDir() {
  const char* env = std::getenv("SERVOBENCH_SUITES");
  if (env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "servobench" / "suites";
    if (std::filesystem::is_directory(installed, ec)) return installed.string();
  }
  return std::string(SERVOBENCH_SOURCE_DIR) + "/suites";
}

std::string SuiteHash(const json& suite) { return StableHash(suite.dump()); }

json LoadSuite(const std::string& name_or_path) {
  const bool is_path = name_or_path.find('/') != std::string::npos || name_or_path.size() > 5 &&
                       name_or_path.compare(name_or_path.size() - 5, 5, ".json") == 0;
  const std::string path = is_path ? name_or_path : SuitesDir() + "/" + name_or_path + ".json";
  if (!is_path && !std::filesystem::exists(path)) {
    std::string known;
    std::error_code ec;
    for (const auto& f : std::filesystem::directory_iterator(SuitesDir(), ec)) {
      if (f.path().extension() == ".json") known += (known.empty() ? "" : ", ") + f.path().stem().string();
    }
    throw UsageError("suite: unknown suite '" + name_or_path + "' (known: " + known + ")");
  }
  json suite;
  try {
    suite = ParseJsonStrict(ReadText(path));
  } catch (const ConfigError& e) {
    throw UsageError("suite '" + path + "' is not valid JSON: " + e.what());
  }
  const std::string name = Field(suite, "suite", path).get<std::string>();
  const json& conditions = Field(suite, "conditions", name);
  if (!conditions.is_object() || conditions.empty()) Fail(name + ".conditions", "expected a non-empty object");
  const json& tasks = Field(suite, "tasks", name);
  if (!tasks.is_array() || tasks.empty()) Fail(name + ".tasks", "expected a non-empty list");
  std::set<std::string> names;
  for (const json& task : tasks) {
    const std::string task_name = Field(task, "name", name + ".tasks").get<std::string>();
    const std::string where = name + ".tasks." + task_name;
    if (!names.insert(task_name).second) Fail(where, "given twice");
    try {
      Scenarios().Find(Field(task, "scenario", where).get<std::string>());
    } catch (const ConfigError& e) {
      Fail(where + ".scenario", e.what());
    }
    const json& starts = Field(task, "starts", where);
    if (!starts.is_array() || starts.empty()) Fail(where + ".starts", "expected a non-empty list");
    for (const json& start : starts) {
      const int third = Field(start, "third", where + ".starts").get<int>();
      if (third < 1 || third > 3) Fail(where + ".starts", "third " + std::to_string(third) + " is not 1, 2 or 3");
    }
    // the starts are pinned: the hash they were committed with, checked
    const std::string pinned = Field(task, "starts_hash", where).get<std::string>();
    const std::string actual = StableHash(starts.dump());
    if (pinned != actual) {
      Fail(where + ".starts", "hash " + actual + " is not the pinned " + pinned +
                                  " (a suite's starts are fixed: make a new version instead)");
    }
  }
  return suite;
}

json SuiteSpec(const json& suite, const json& controllers, bool quick, std::vector<std::string>* not_applicable) {
  if (!controllers.is_array() || controllers.empty()) throw UsageError("suite run: give at least one --controller");
  const int take = quick ? suite.value("quick", json::object()).value("starts_per_third", 1) : 0;
  const json episode = suite.value("episode", json::object());
  std::vector<bool> used(controllers.size(), false);
  json parts = json::array();
  for (const json& task : suite["tasks"]) {
    const std::string task_name = task["name"].get<std::string>();
    // the laws this task's scenario takes: each tried on the task's first start alone
    json takes = json::array();
    for (size_t c = 0; c < controllers.size(); ++c) {
      json probe = Part(task, "none", json::object(), task["starts"][0]["third"].get<int>(), 1);
      probe.erase("name");
      probe.erase("tags");
      probe["format"] = 1;
      probe["controllers"] = json::array({controllers[c]});
      probe["episode"] = episode;
      try {
        ParseSweepSpec(probe, "probe");
        takes.push_back(controllers[c]);
        used[c] = true;
      } catch (const UsageError& e) {
        if (not_applicable) {
          not_applicable->push_back(task_name + ": " + controllers[c].value("name", "?") + ": " + e.what());
        }
      }
    }
    if (takes.empty()) continue;
    for (auto it = suite["conditions"].begin(); it != suite["conditions"].end(); ++it) {
      for (int third = 1; third <= 3; ++third) {
        json part = Part(task, it.key(), it.value(), third, take);
        if (part.is_null()) continue;
        part["controllers"] = takes;
        parts.push_back(std::move(part));
      }
    }
  }
  for (size_t c = 0; c < controllers.size(); ++c) {
    if (!used[c]) {
      throw UsageError("suite run: no task of " + suite["suite"].get<std::string>() + " takes the controller " +
                       controllers[c].dump());
    }
  }
  json spec = {{"format", 1},
               {"name", suite["suite"].get<std::string>() + (quick ? "-quick" : "")},
               {"suite", {{"name", suite["suite"]}, {"hash", SuiteHash(suite)}, {"form", quick ? "quick" : "full"},
                          {"not_applicable", not_applicable ? json(*not_applicable) : json::array()}}},
               {"controllers", controllers},
               {"episode", episode},
               {"parts", parts}};
  if (suite.contains("seeds")) spec["seeds"] = suite["seeds"];
  return spec;
}

json Scorecard(const std::string& dir) {
  const json spec = LoadSweepFolderSpec(dir);
  if (!spec.contains("suite")) throw UsageError("suite score: '" + dir + "' is not a suite's folder (its spec names no suite)");
  json summary;
  try {
    summary = ParseJsonStrict(ReadText(dir + "/summary.json"));
  } catch (const ConfigError& e) {
    throw EnvironmentError("suite score: '" + dir + "/summary.json' is not valid JSON: " + e.what());
  }
  struct Cell {
    Counts success, loose, strict;
    std::map<std::string, std::vector<double>> times;   // converged episodes' times, by third
  };
  // law → (task, condition) → cell; law → third → counts; (part, setting) → law → outcome
  std::map<std::string, std::map<std::pair<std::string, std::string>, Cell>> cells;
  std::map<std::string, std::map<std::string, Counts>> thirds, conditions;
  PairedOutcomes paired;
  for (const json& e : summary.at("episodes")) {
    if (!e.contains("tags") || !e.contains("law")) continue;
    const std::string law = e["law"], task = e["tags"]["task"], condition = e["tags"]["condition"],
                      third = e["tags"]["third"];
    Cell& cell = cells[law][{task, condition}];
    const bool converged = e["converged"].get<bool>();
    const json& m = e["metrics"];
    ++cell.success.n, cell.success.k += converged;
    ++thirds[law][third].n, thirds[law][third].k += converged;
    ++conditions[law][condition].n, conditions[law][condition].k += converged;
    if (m.contains("pose_success_loose")) ++cell.loose.n, cell.loose.k += m["pose_success_loose"].get<double>() > 0.5;
    if (m.contains("pose_success_strict")) {
      ++cell.strict.n, cell.strict.k += m["pose_success_strict"].get<double>() > 0.5;
    }
    // the time to converge where the scenario records it (the point scenarios), else the
    // simulated time at the end (the pliers, the peg: for a converged episode the time to
    // converge and the goal test's hold)
    const char* time_metric = m.contains("time_to_converge_s") ? "time_to_converge_s" : "sim_time_s";
    const bool timed = m.contains(time_metric) && m[time_metric].is_number();
    const double time = timed ? m[time_metric].get<double>() : 0.0;
    if (converged && timed) cell.times[third].push_back(time);
    paired[{e["part"].get<std::string>(), e["setting"].get<int>()}][law] = {converged, time};
  }
  json laws = json::object();
  for (const auto& [law, by_cell] : cells) {
    json rows = json::array();
    std::vector<Counts> success_cells;
    for (const auto& [key, cell] : by_cell) {
      rows.push_back({{"task", key.first}, {"condition", key.second}, {"success", RateJson(cell.success)},
                      {"pose_success_loose", RateJson(cell.loose)}, {"pose_success_strict", RateJson(cell.strict)},
                      {"time_to_converge_s", TimeJson(cell.times)}});
      success_cells.push_back(cell.success);
    }
    json by_third = json::object();
    for (const auto& [third, counts] : thirds[law]) by_third[third] = RateJson(counts);
    json by_condition = json::object();
    for (const auto& [condition, counts] : conditions[law]) by_condition[condition] = RateJson(counts);
    const Score score = AggregateScore(success_cells, kBootstrapSeed);
    laws[law] = {{"cells", rows},
                 {"by_third", by_third},
                 {"by_condition", by_condition},
                 {"score", {{"value", score.value}, {"ci95", {score.low, score.high}}, {"cells", rows.size()}}}};
  }
  const json improvement = Improvements(laws, paired);
  return {{"schema", "servobench.scorecard/1"},
          {"suite", spec["suite"]},
          {"laws", laws},
          {"probability_of_improvement", improvement}};
}

std::string ScorecardText(const json& card) {
  std::ostringstream out;
  char line[512];
  const json& suite = card["suite"];
  out << suite["name"].get<std::string>() << " (" << suite["form"].get<std::string>() << ", hash "
      << suite["hash"].get<std::string>() << ")\n";
  auto rate = [](const json& r) {
    char b[64];
    if (r.is_null()) return std::string("-");
    std::snprintf(b, sizeof(b), "%d/%d [%.2f, %.2f]", r["k"].get<int>(), r["n"].get<int>(),
                  r["ci95"][0].get<double>(), r["ci95"][1].get<double>());
    return std::string(b);
  };
  for (auto it = card["laws"].begin(); it != card["laws"].end(); ++it) {
    const json& law = it.value();
    const json& score = law["score"];
    std::snprintf(line, sizeof(line), "\n%s: score %.3f [%.3f, %.3f] (mean success over %d task x condition cells)\n",
                  it.key().c_str(), score["value"].get<double>(), score["ci95"][0].get<double>(),
                  score["ci95"][1].get<double>(), score["cells"].get<int>());
    out << line;
    std::snprintf(line, sizeof(line), "  %-18s %-6s %-20s %-20s %-20s %s\n", "task", "cond", "success", "pose loose",
                  "pose strict", "time to converge IQM [95%]");
    out << line;
    for (const json& row : law["cells"]) {
      std::string time = "-";
      if (!row["time_to_converge_s"].is_null()) {
        char b[96];
        const json& t = row["time_to_converge_s"];
        std::snprintf(b, sizeof(b), "%.2f s [%.2f, %.2f]", t["iqm"].get<double>(), t["ci95"][0].get<double>(),
                      t["ci95"][1].get<double>());
        time = b;
      }
      std::snprintf(line, sizeof(line), "  %-18s %-6s %-20s %-20s %-20s %s\n", row["task"].get<std::string>().c_str(),
                    row["condition"].get<std::string>().c_str(), rate(row["success"]).c_str(),
                    rate(row["pose_success_loose"]).c_str(), rate(row["pose_success_strict"]).c_str(), time.c_str());
      out << line;
    }
    out << "  by rotation third:";
    for (auto t = law["by_third"].begin(); t != law["by_third"].end(); ++t) out << "  " << t.key() << ": " << rate(t.value());
    out << "\n";
  }
  for (const json& p : card["probability_of_improvement"]) {
    std::snprintf(line, sizeof(line), "P(%s beats %s) = %.2f [%.2f, %.2f] over %d paired episodes\n",
                  p["law"].get<std::string>().c_str(), p["over"].get<std::string>().c_str(),
                  p["probability"].get<double>(), p["ci95"][0].get<double>(), p["ci95"][1].get<double>(),
                  p["pairs"].get<int>());
    out << (out.tellp() > 0 && &p == &card["probability_of_improvement"][0] ? "\n" : "") << line;
  }
  return out.str();
}

void RunSuiteCommand(SuiteCommandOptions options) {
  if (options.action == "list") {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& f : std::filesystem::directory_iterator(SuitesDir(), ec)) {
      if (f.path().extension() == ".json") names.push_back(f.path().stem().string());
    }
    std::sort(names.begin(), names.end());
    for (const std::string& n : names) {
      const json suite = LoadSuite(n);
      std::printf("%s  %s  %zu tasks x %zu conditions\n", n.c_str(), SuiteHash(suite).c_str(), suite["tasks"].size(),
                  suite["conditions"].size());
    }
    return;
  }
  if (options.action == "score") {
    const json card = Scorecard(options.sweep.out_dir);
    WriteFileAtomically(options.sweep.out_dir + "/scorecard.json", card.dump(1) + "\n");
    std::printf("%s", ScorecardText(card).c_str());
    return;
  }
  const json suite = LoadSuite(options.suite);
  if (options.action == "describe") {
    PrintSuite(suite);
    return;
  }
  if (options.action != "run" && options.action != "spec") {
    throw UsageError("suite: unknown action '" + options.action + "' (list, describe, spec, run, score)");
  }
  json controllers = json::array();
  for (const std::string& c : options.controllers) controllers.push_back(ControllerEntry(c));
  std::vector<std::string> not_applicable;
  const json spec = SuiteSpec(suite, controllers, options.quick, &not_applicable);
  for (const std::string& n : not_applicable) std::fprintf(stderr, "not applicable: %s\n", n.c_str());
  if (options.action == "spec") {   // the sweep spec it runs as: for servobench slurm, merge, a look
    std::printf("%s\n", spec.dump(1).c_str());
    return;
  }
  if (options.sweep.out_dir.empty()) throw UsageError("suite run: --out DIR is required");
  // the sweep reads its spec from a file, as every sweep does, and keeps its copy in DIR
  char scratch[] = "/tmp/servobench-suite-XXXXXX";
  const int fd = mkstemp(scratch);
  if (fd < 0) throw EnvironmentError("suite run: cannot make a temporary file");
  close(fd);
  {
    std::ofstream f(scratch);
    f << spec.dump(1) << "\n";
  }
  options.sweep.spec = scratch;
  options.sweep.print_table = false;   // a group per part and law: the scorecard is the table
  try {
    RunSweep(options.sweep);
  } catch (...) {
    std::remove(scratch);
    throw;
  }
  std::remove(scratch);
  if (options.sweep.write_summary && options.sweep.shard_count == 1) {
    const json card = Scorecard(options.sweep.out_dir);
    WriteFileAtomically(options.sweep.out_dir + "/scorecard.json", card.dump(1) + "\n");
    std::printf("%s", ScorecardText(card).c_str());
  }
}

}  // namespace servobench
