#include "bench/compare.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "bench/statistics.h"
#include "bench/summary.h"
#include "config/json_archive.h"
#include "harness/errors.h"
#include "harness/metrics.h"

namespace servobench {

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
    out.push_back(k + ": " + va + " -> " + vb);   // whole: a cut value names nothing
  }
  return out;
}

json Load(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EnvironmentError(std::string("cannot read ") + what + " '" + path + "'");
  try {
    return ParseJsonStrict(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  } catch (const ConfigError& e) {
    throw UsageError(std::string(what) + " '" + path + "' is not valid JSON: " + e.what());
  }
}

// the value compared: success rate itself, medians of the others ("task.NAME": of the
// scenario's own metric NAME)
const json* Value(const json& group, const std::string& name) {
  const json* holder = &group;
  std::string key = name;
  if (name.rfind(kTaskMetricPrefix, 0) == 0) {
    if (!group.contains("task")) return nullptr;
    holder = &group["task"];
    key = name.substr(std::string(kTaskMetricPrefix).size());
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

// the declared metrics at their default tolerances, with a file's {metric: {abs, rel}}
// over them (which gates the metric it names)
std::vector<MetricSpec> ReadTolerances(const std::string& path) {
  std::vector<MetricSpec> metrics = DeclaredMetrics();
  if (!path.empty()) {
    const json t = Load(path, "tolerances");
    if (!t.is_object()) throw UsageError("tolerances: expected an object of metric: {abs, rel}");
    for (auto it = t.begin(); it != t.end(); ++it) {
      MetricSpec* match = nullptr;
      for (MetricSpec& d : metrics) match = it.key() == d.name ? &d : match;
      if (!match) throw UsageError("tolerances: unknown metric '" + it.key() + "' (servobench describe lists them)");
      if (!it.value().is_object()) throw UsageError("tolerances: " + it.key() + ": expected {abs, rel}");
      if (match->better == Better::kNeither) {
        throw UsageError("tolerances: " + it.key() + " has no better direction, so it cannot be gated");
      }
      for (auto f = it.value().begin(); f != it.value().end(); ++f) {
        if ((f.key() != "abs" && f.key() != "rel") || !f.value().is_number() || f.value().get<double>() < 0) {
          throw UsageError("tolerances: " + it.key() + "." + f.key() + ": expected abs or rel >= 0");
        }
        (f.key() == "abs" ? match->abs_tolerance : match->rel_tolerance) = f.value().get<double>();
      }
      match->gated = true;
    }
  }
  return metrics;
}

double Allowed(const MetricSpec& t, double b) { return std::max(t.abs_tolerance, t.rel_tolerance * std::abs(b)); }

// a change of `metric` from b to n: how much worse than allowed (> 0: beyond tolerance)
// (a metric with no better direction is never worse: its changes are reported as such)
double Excess(const MetricSpec& t, double b, double n) {
  if (t.better == Better::kNeither) return std::abs(n - b) - Allowed(t, b) - 1e-12;
  const double worse = t.better == Better::kHigher ? b - n : n - b;
  return worse - Allowed(t, b) - 1e-12;
}

std::string Number(double v, const char* format = "%.4g") {
  char buf[32];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// episodes by id, and per group the values of each metric over its converged episodes
struct Episodes {
  std::map<std::string, const json*> by_id;
  std::map<std::string, std::map<std::string, std::vector<double>>> values;   // group → metric → values
  bool listed = false;   // the summary lists its episodes (summary/3)
};

Episodes IndexEpisodes(const json& summary, const std::string& path) {
  Episodes e;
  if (!summary.contains("episodes")) return e;
  const json& list = summary["episodes"];
  if (!list.is_array()) throw UsageError("'" + path + "': episodes is not a list");
  e.listed = true;
  for (size_t i = 0; i < list.size(); ++i) {
    const json& episode = list[i];
    if (!episode.is_object() || !episode.contains("id") || !episode["id"].is_string() || !episode.contains("group") ||
        !episode["group"].is_string() || !episode.contains("converged") || !episode["converged"].is_boolean() ||
        !episode.contains("reason") || !episode["reason"].is_string() || !episode.contains("metrics") ||
        !episode["metrics"].is_object() || !episode.contains("seed")) {
      throw UsageError("'" + path + "': episodes[" + std::to_string(i) +
                       "] needs id, group, seed, converged, reason and metrics");
    }
    if (!e.by_id.emplace(episode["id"].get<std::string>(), &episode).second) {
      throw UsageError("'" + path + "': episode " + episode["id"].get<std::string>() +
                       " is listed twice (episodes[" + std::to_string(i) + "])");
    }
    // a number, or null (what JSON makes of NaN and infinity); anything else is no metric
    for (const auto& [k, v] : episode["metrics"].items()) {
      if (!v.is_number() && !v.is_null()) {
        throw UsageError("'" + path + "': episodes[" + std::to_string(i) + "].metrics." + k + " is a " +
                         v.type_name() + ", not a number");
      }
    }
    if (!episode.value("converged", false)) continue;
    for (const auto& [k, v] : episode["metrics"].items()) {
      if (v.is_number()) e.values[episode["group"].get<std::string>()][k].push_back(v.get<double>());
    }
  }
  return e;
}

// A summary that lists its episodes (/3) lists each group's: every episode names a group it
// has, and each group's counts are its episodes'. A summary whose groups and episodes
// disagree (an emptied episode list under intact groups, say) would compare as something
// it is not: refused, naming the first disagreement.
void CheckGroupsMatchEpisodes(const json& summary, const std::string& path) {
  if (!summary.contains("episodes")) return;
  const json& list = summary["episodes"];
  if (!list.is_array()) throw UsageError("'" + path + "': episodes is not a list");
  std::map<std::string, std::pair<int64_t, int64_t>> counted;   // group → (recorded, converged)
  for (const json& g : summary["groups"]) counted[g["key"].get<std::string>()];
  for (size_t i = 0; i < list.size(); ++i) {
    const json& e = list[i];
    if (!e.is_object() || !e.contains("group") || !e["group"].is_string()) continue;   // IndexEpisodes names it
    const auto it = counted.find(e["group"].get<std::string>());
    if (it == counted.end()) {
      throw UsageError("'" + path + "': its groups and episodes disagree: episodes[" + std::to_string(i) +
                       "] is of the group '" + e["group"].get<std::string>() + "', which it does not list");
    }
    ++it->second.first;
    it->second.second += e.value("converged", false) ? 1 : 0;
  }
  for (const json& g : summary["groups"]) {
    const auto& [recorded, converged] = counted[g["key"].get<std::string>()];
    for (const auto& [field, count] : {std::pair<const char*, int64_t>{"recorded", recorded}, {"converged", converged}}) {
      if (g.contains(field) && (!g[field].is_number_integer() || g[field].get<int64_t>() != count)) {
        throw UsageError("'" + path + "': its groups and episodes disagree: the group '" + g["key"].get<std::string>() +
                         "' says " + field + " " + g[field].dump() + ", its episodes " + std::to_string(count) +
                         " (rebuild it with servobench summary DIR)");
      }
    }
  }
}

// An episode's metric when it is a finite number, else NaN (absent, null)
double FiniteMetric(const json& episode, const std::string& metric) {
  const json& m = episode["metrics"];
  if (!m.contains(metric) || !m[metric].is_number()) return std::nan("");
  const double v = m[metric].get<double>();
  return std::isfinite(v) ? v : std::nan("");
}

// Paired: every episode of base against the same episode in new. Returns the regressions.
int ComparePaired(const Episodes& base, const Episodes& now, const std::set<std::string>& lost_groups,
                  const std::vector<MetricSpec>& tolerances) {
  int regressions = 0, changed = 0, paired = 0;
  std::map<std::string, int> reported;   // ungated metrics: in how many episodes they moved
  for (const auto& [id, b] : base.by_id) {
    const std::string group = (*b)["group"].get<std::string>();
    if (lost_groups.count(group)) continue;   // one line per lost group, above
    const std::string what = "episode " + id + " (" + group + ", seed " + (*b)["seed"].dump() + ")";
    const auto it = now.by_id.find(id);
    if (it == now.by_id.end()) {
      std::printf("%s: missing in new  REGRESSION\n", what.c_str());
      ++regressions;
      continue;
    }
    ++paired;
    const json& n = *it->second;
    const bool bc = (*b)["converged"].get<bool>(), nc = n["converged"].get<bool>();
    const std::string br = (*b)["reason"].get<std::string>(), nr = n["reason"].get<std::string>();
    if (bc != nc || br != nr) {
      ++changed;
      const bool worse = bc && !nc;
      regressions += worse;
      std::printf("%s: %s -> %s  %s\n", what.c_str(), br.c_str(), nr.c_str(),
                  worse ? "REGRESSION" : bc == nc ? "(changed)" : "(improved)");
      continue;
    }
    if (!bc) continue;   // failed on both sides, for the same reason: its metrics are not gated
    bool listed = false;
    for (const MetricSpec& t : tolerances) {
      const std::string& metric = t.name;
      const double bv = FiniteMetric(*b, metric), nv = FiniteMetric(n, metric);
      if (metric == kSuccessRate || std::isnan(bv)) continue;   // a group's, or not measured by base
      if (!t.gated) {
        // reported, one line per metric at the end
        if (std::isnan(nv) || Excess(t, bv, nv) > 0) ++reported[metric];
        continue;
      }
      if (std::isnan(nv)) {
        // finite before and not now: NaN (written as null), missing, infinite
        ++regressions;
        if (!listed) ++changed;
        listed = true;
        std::printf("%s: %s %s -> %s  REGRESSION\n", what.c_str(), metric.c_str(), Number(bv).c_str(),
                    n["metrics"].contains(metric) ? "null (not finite)" : "missing");
        continue;
      }
      if (Excess(t, bv, nv) <= 0) continue;
      ++regressions;
      if (!listed) ++changed;
      listed = true;
      std::printf("%s: %s %s -> %s (%+.4g, allowed %.4g)  REGRESSION\n", what.c_str(), metric.c_str(),
                  Number(bv).c_str(), Number(nv).c_str(), nv - bv, Allowed(t, bv));
    }
  }
  for (const auto& [metric, episodes] : reported) {
    std::printf("%s changed beyond its tolerance in %d episode%s (reported, not gated)\n", metric.c_str(), episodes,
                episodes == 1 ? "" : "s");
  }
  int added = 0;
  for (const auto& [id, n] : now.by_id) added += !base.by_id.count(id);
  std::printf("compare: paired, %d episodes in both, %d changed%s\n", paired, changed,
              added ? (", " + std::to_string(added) + " only in new (not compared)").c_str() : "");
  return regressions;
}

// Population: per group, a change beyond tolerance that is also significant at alpha.
int ComparePopulations(const json& base, const json& now, const Episodes& base_episodes,
                       const Episodes& new_episodes, const std::vector<MetricSpec>& tolerances, double alpha) {
  std::map<std::string, const json*> new_groups;
  for (const json& g : now["groups"]) new_groups[g["key"].get<std::string>()] = &g;
  std::printf("compare: population test at alpha = %g: Fisher's exact test for success rates, Mann-Whitney U "
              "for the metrics over converged episodes; a regression is beyond tolerance and p < alpha\n", alpha);
  std::printf("%-56s %-26s %10s %10s %10s %9s  %s\n", "group", "metric", "base", "new", "delta", "p", "");
  int regressions = 0;
  for (const json& b : base["groups"]) {
    const std::string key = b["key"].get<std::string>();
    const auto it = new_groups.find(key);
    if (it == new_groups.end()) continue;
    const json& n = *it->second;
    for (const MetricSpec& t : tolerances) {
      const json* bv = Value(b, t.name);
      const json* nv = Value(n, t.name);
      if (!bv || !nv) {
        // measured by base and not by new: a regression (a metric that went NaN is null)
        if (bv || nv) {
          std::printf("%-56s %-26s %10s %10s %10s %9s  %s\n", key.c_str(), t.name.c_str(), Show(bv).c_str(),
                      Show(nv).c_str(), "-", "-",
                      !t.gated ? "(changed, not gated)"
                      : bv     ? "REGRESSION (not measured by new)"
                               : "(not measured by base)");
          regressions += bv != nullptr && t.gated;
        }
        continue;
      }
      const double bx = bv->get<double>(), nx = nv->get<double>();
      double p = -1;   // -1: no test possible (a summary without its episodes)
      if (!t.gated && Excess(t, bx, nx) <= 0) continue;   // ungated: only its changes are listed
      if (t.name == kSuccessRate) {
        p = FisherExactTest(b.value("converged", 0), b.value("recorded", 0), n.value("converged", 0),
                            n.value("recorded", 0));
      } else if (base_episodes.listed && new_episodes.listed) {
        auto values = [&](const Episodes& e) {
          const auto g = e.values.find(key);
          if (g == e.values.end()) return std::vector<double>();
          const auto m = g->second.find(t.name);
          return m == g->second.end() ? std::vector<double>() : m->second;
        };
        p = MannWhitneyUTest(values(base_episodes), values(new_episodes));
      }
      const bool beyond = Excess(t, bx, nx) > 0;
      const bool regression = t.gated && beyond && (p < 0 || p < alpha);
      regressions += regression;
      const std::string flag = !t.gated  ? "changed (not gated)"
                               : regression ? (p < 0 ? "REGRESSION (median only: no episodes listed)" : "REGRESSION")
                               : beyond     ? "ok (not significant)"
                                            : "ok";
      std::printf("%-56s %-26s %10s %10s %+10.4g %9s  %s\n", key.c_str(), t.name.c_str(), Number(bx).c_str(),
                  Number(nx).c_str(), nx - bx, p < 0 ? "-" : Number(p, "%.3g").c_str(), flag.c_str());
    }
  }
  return regressions;
}

// the two sides of --pair: "K=V1:K=V2", or a field alone (empty values)
struct PairSpec {
  std::string field, base_value, new_value;
  bool by_value = false;
};

PairSpec ParsePair(const std::string& text) {
  PairSpec p;
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    if (text.empty() || text.find('=') != std::string::npos) {
      throw UsageError("compare --pair: '" + text + "' is neither FIELD nor FIELD=A:FIELD=B");
    }
    p.field = text;
    return p;
  }
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  const size_t ea = a.find('='), eb = b.find('=');
  if (ea == std::string::npos || eb == std::string::npos || a.substr(0, ea) != b.substr(0, eb) || ea == 0) {
    throw UsageError("compare --pair: '" + text + "' is not FIELD=A:FIELD=B (one field, two values)");
  }
  p.field = a.substr(0, ea);
  p.base_value = a.substr(ea + 1);
  p.new_value = b.substr(eb + 1);
  p.by_value = true;
  return p;
}

// a field's value as the user writes it: a list of one repeated number is that number
// (gains=0.1 names [0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
bool ValueIs(const std::string& value, const std::string& wanted) {
  if (value == wanted) return true;
  json v;
  try {
    v = json::parse(value);
  } catch (const json::exception&) {
    return false;
  }
  if (v.is_array() && !v.empty()) {
    for (const json& x : v) {
      if (x != v[0]) return false;
    }
    try {
      return v[0] == json::parse(wanted);
    } catch (const json::exception&) {
      return false;
    }
  }
  return false;
}

// the group's fields without the paired one; and its value of the paired one (joined when
// the field names several paths)
std::pair<std::map<std::string, std::string>, std::string> Split(const json& group, const std::string& field) {
  std::map<std::string, std::string> rest = GroupFields(group);
  std::string value;
  for (auto it = rest.begin(); it != rest.end();) {
    if (FieldNames(it->first, field)) {
      value += (value.empty() ? "" : ",") + it->second;
      it = rest.erase(it);
    } else {
      ++it;
    }
  }
  return {rest, value};
}

// a summary's episodes per group, in the spec's order
std::map<std::string, std::vector<const json*>> EpisodesByGroup(const json& summary) {
  std::map<std::string, std::vector<const json*>> out;
  for (const json& e : summary["episodes"]) out[e["group"].get<std::string>()].push_back(&e);
  return out;
}

// the exact two-sided sign test of k successes of n at 1/2 (McNemar's on discordant pairs)
double SignTest(int k, int n) {
  if (n == 0) return 1;
  const int m = std::min(k, n - k);
  double tail = 0, term = std::pow(0.5, n);   // P(X = 0)
  for (int i = 0; i <= m; ++i) {
    tail += term;
    term *= double(n - i) / (i + 1);
  }
  return std::min(1.0, 2 * tail);
}

std::string Interval(double low, double high) { return "[" + Number(low, "%+.3g") + ", " + Number(high, "%+.3g") + "]"; }

// One pair of groups' episodes, paired by order: the change in success (bootstrap interval,
// McNemar's exact test) and each declared metric's median paired difference over episodes
// converged on both sides (exact-bootstrap interval, sign test).
void ReportPairedGroups(const std::vector<const json*>& base, const std::vector<const json*>& now) {
  const size_t count = base.size();
  std::vector<double> differences;
  int gained = 0, lost = 0, k_base = 0, k_new = 0;
  for (size_t i = 0; i < count; ++i) {
    const bool cb = (*base[i])["converged"], cn = (*now[i])["converged"];
    k_base += cb, k_new += cn;
    gained += !cb && cn, lost += cb && !cn;
    differences.push_back(double(cn) - double(cb));
  }
  auto mean = [](const std::vector<std::vector<double>>& r) {
    double s = 0;
    for (double x : r[0]) s += x;
    return s / r[0].size();
  };
  const auto [low, high] = StratifiedBootstrapInterval({differences}, mean, 20261218);
  std::printf("  success %.3f -> %.3f: %+.3f %s, McNemar p = %.3g (%d gained, %d lost, %zu pairs)\n",
              double(k_base) / count, double(k_new) / count, double(k_new - k_base) / count,
              Interval(low, high).c_str(), SignTest(gained, gained + lost), gained, lost, count);
  std::map<std::string, std::vector<double>> metric_differences;
  for (size_t i = 0; i < count; ++i) {
    const json &eb = *base[i], &en = *now[i];
    if (!eb["converged"].get<bool>() || !en["converged"].get<bool>()) continue;
    for (auto m = eb["metrics"].begin(); m != eb["metrics"].end(); ++m) {
      if (!m.value().is_number() || !en["metrics"].contains(m.key()) || !en["metrics"][m.key()].is_number()) continue;
      const std::optional<MetricSpec> declared = FindDeclaredMetric(m.key());
      if (!declared || declared->better == Better::kNeither) continue;
      metric_differences[m.key()].push_back(en["metrics"][m.key()].get<double>() - m.value().get<double>());
    }
  }
  for (const auto& [metric, d] : metric_differences) {
    int above = 0, below = 0;
    for (double x : d) above += x > 0, below += x < 0;
    const auto [ml, mh] = BootstrapMedianInterval(d);
    const MetricSpec declared = *FindDeclaredMetric(metric);
    std::printf("  %-28s median difference %s %s, sign test p = %.3g (%zu pairs; %s is better)\n", metric.c_str(),
                Number(Quantile(d, 0.5), "%+.4g").c_str(), Interval(ml, mh).c_str(), SignTest(above, above + below),
                d.size(), declared.better == Better::kHigher ? "higher" : "lower");
  }
}

}  // namespace

int RunPairedAnalysis(const std::string& base_path, const std::string& new_path, const CompareOptions& options) {
  const PairSpec pair = ParsePair(options.pair);
  const json base = Load(base_path, "summary"), now = Load(new_path, "summary");
  for (const json* s : {&base, &now}) {
    if (!s->is_object() || !s->contains("groups") || !(*s)["groups"].is_array() || !s->contains("episodes")) {
      throw UsageError("compare --pair: '" + std::string(s == &base ? base_path : new_path) +
                       "' is not a servobench.summary/3 file (it needs its groups and episodes)");
    }
  }
  for (const json* s : {&base, &now}) {
    for (const json& g : (*s)["groups"]) {
      if (!g.is_object() || !g.contains("key") || !g["key"].is_string()) {
        throw UsageError("'" + std::string(s == &base ? base_path : new_path) + "': a group without its key");
      }
    }
    CheckGroupsMatchEpisodes(*s, s == &base ? base_path : new_path);
  }
  // the groups of each side, by their fields but the paired one
  struct Side {
    const json* group;
    std::string value;
  };
  std::map<std::map<std::string, std::string>, std::vector<Side>> base_by_rest, new_by_rest;
  bool seen = false;
  for (const auto& [summary, by_rest, wanted] :
       {std::tuple(&base, &base_by_rest, pair.base_value), std::tuple(&now, &new_by_rest, pair.new_value)}) {
    for (const json& g : (*summary)["groups"]) {
      auto [rest, value] = Split(g, pair.field);
      seen |= !value.empty();
      if (pair.by_value && !ValueIs(value, wanted)) continue;
      (*by_rest)[rest].push_back({&g, value});
    }
  }
  if (!seen) throw UsageError("compare --pair: no group has a field '" + pair.field + "'");
  const auto base_episodes = EpisodesByGroup(base), new_episodes = EpisodesByGroup(now);
  int pairs_of_groups = 0;
  for (const auto& [rest, base_sides] : base_by_rest) {
    const auto match = new_by_rest.find(rest);
    if (match == new_by_rest.end()) continue;
    for (const Side& b : base_sides) {
      for (const Side& n : match->second) {
        if (!pair.by_value && b.value == n.value) continue;   // a field alone: groups that differ in it
        // one summary against itself, by a field alone: each pair of groups once
        if (!pair.by_value && base_path == new_path && b.value > n.value) continue;
        const std::string bk = (*b.group)["key"], nk = (*n.group)["key"];
        const auto be = base_episodes.find(bk), ne = new_episodes.find(nk);
        const size_t count = be == base_episodes.end() ? 0 : be->second.size();
        std::printf("%s=%s -> %s=%s: %s\n", pair.field.c_str(), b.value.c_str(), pair.field.c_str(),
                    n.value.c_str(), bk.c_str());
        if (ne == new_episodes.end() || count == 0 || ne->second.size() != count) {
          std::printf("  not paired: %zu episodes against %zu\n", count,
                      ne == new_episodes.end() ? size_t{0} : ne->second.size());
          continue;
        }
        ++pairs_of_groups;
        ReportPairedGroups(be->second, ne->second);
      }
    }
  }
  if (pairs_of_groups == 0) {
    throw UsageError("compare --pair " + options.pair + ": no two groups pair up (equal in every other field, with "
                     "as many episodes)");
  }
  std::printf("compare --pair %s: %d pairs of groups\n", options.pair.c_str(), pairs_of_groups);
  return 0;
}

int RunCompareCommand(const std::string& base_path, const std::string& new_path, const CompareOptions& options) {
  if (!(options.alpha > 0 && options.alpha < 1)) throw UsageError("compare: --alpha must be in (0, 1)");
  const json base = Load(base_path, "summary"), now = Load(new_path, "summary");
  for (const json* s : {&base, &now}) {
    // /1 listed every statistic, with 0 where a scenario measured nothing; /2 lists what
    // was measured; /3 adds the episodes: either side's missing metric is not compared
    const std::set<std::string> known = {"servobench.summary/1", "servobench.summary/2", "servobench.summary/3"};
    if (!s->is_object() || !s->contains("schema") || !(*s)["schema"].is_string() ||
        !known.count((*s)["schema"].get<std::string>()) || !s->contains("groups") || !(*s)["groups"].is_array() ||
        !s->contains("metadata") || !(*s)["metadata"].is_object()) {
      throw UsageError("'" + std::string(s == &base ? base_path : new_path) +
                       "' is not a servobench.summary/1, /2 or /3 file");
    }
    for (const json& g : (*s)["groups"]) {
      if (!g.is_object() || !g.contains("key") || !g["key"].is_string()) {
        throw UsageError("'" + std::string(s == &base ? base_path : new_path) + "': a group without its key");
      }
    }
  }
  for (const json* s : {&base, &now}) {
    // /3 always lists its episodes: one without them is damaged, not a population
    if ((*s)["schema"] == "servobench.summary/3" && !s->contains("episodes")) {
      throw UsageError("'" + std::string(s == &base ? base_path : new_path) +
                       "' is a servobench.summary/3 without its episodes; rebuild it with servobench summary DIR");
    }
    CheckGroupsMatchEpisodes(*s, s == &base ? base_path : new_path);
  }
  // the same episodes? a summary of another spec compares other things
  const json no_spec = json::object();
  const json& base_spec = base["metadata"].contains("spec") ? base["metadata"]["spec"] : no_spec;
  const json& new_spec = now["metadata"].contains("spec") ? now["metadata"]["spec"] : no_spec;
  const std::vector<std::string> differences = SpecDifferences(base_spec, new_spec);
  if (!differences.empty() && !options.allow_spec_change) {
    throw UsageError("compare: the summaries come from different specs (" + differences.front() +
                     (differences.size() > 1 ? ", and more" : "") + "); --allow-spec-change compares them anyway");
  }
  for (const std::string& d : differences) std::printf("spec %s\n", d.c_str());
  const std::vector<MetricSpec> tolerances = ReadTolerances(options.tolerances_path);

  // groups lost or added: one line each
  std::set<std::string> base_keys, new_keys, lost;
  for (const json& g : base["groups"]) base_keys.insert(g["key"].get<std::string>());
  for (const json& g : now["groups"]) new_keys.insert(g["key"].get<std::string>());
  int regressions = 0;
  for (const json& g : base["groups"]) {
    const std::string key = g["key"].get<std::string>();
    if (new_keys.count(key)) continue;
    lost.insert(key);
    std::printf("group lost: %s (%d episodes)  REGRESSION\n", key.c_str(), g.value("episodes", 0));
    ++regressions;
  }
  for (const json& g : now["groups"]) {
    if (!base_keys.count(g["key"].get<std::string>())) {
      std::printf("group added: %s (not compared)\n", g["key"].get<std::string>().c_str());
    }
  }

  const Episodes base_episodes = IndexEpisodes(base, base_path), new_episodes = IndexEpisodes(now, new_path);
  bool common = false;
  for (const auto& [id, e] : base_episodes.by_id) common |= new_episodes.by_id.count(id) > 0;
  if (!options.population && common) {
    regressions += ComparePaired(base_episodes, new_episodes, lost, tolerances);
  } else {
    // the same spec on both sides, each listing its episodes, and not one id in common: a
    // baseline that paired no longer does (a change that entered every episode's id), and
    // a population test would pass where the paired one would have gated each episode
    if (!options.population && differences.empty() && base_episodes.listed && new_episodes.listed &&
        !base_episodes.by_id.empty() && !new_episodes.by_id.empty()) {
      std::printf("compare: no episode of %s has its id in %s, from the same spec: they no longer pair (did a "
                  "change enter every episode's id?); compared as populations below, --population to ask for "
                  "that  REGRESSION\n",
                  base_path.c_str(), new_path.c_str());
      ++regressions;
    }
    regressions += ComparePopulations(base, now, base_episodes, new_episodes, tolerances, options.alpha);
  }
  std::printf("compare: %d regression%s\n", regressions, regressions == 1 ? "" : "s");
  return regressions ? 1 : 0;
}

}  // namespace servobench
