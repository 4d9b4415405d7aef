// Every gate compare applies can fail. Paired: each gated metric of one episode of the
// committed CI baselines, pushed just past its tolerance, is a regression (exit 1), and
// just inside it is not; so is an episode that no longer converges, and a lost group.
// Population: a shift beyond tolerance is a regression only where it is significant.

#include "bench/compare.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness/errors.h"
#include "harness/metrics.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

json Read(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

std::string Write(const json& j, const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / name;
  std::ofstream(p) << j.dump();
  return p.string();
}

fs::path Baseline(const char* name) { return fs::path(SERVOBENCH_SOURCE_DIR) / "results" / name / "summary.json"; }

// The summary with its episode e failed ("diverged"), its group's counts with it (compare
// refuses a summary whose groups and episodes disagree)
void FailEpisode(json* summary, size_t e) {
  json& episode = (*summary)["episodes"][e];
  if (!episode["converged"].get<bool>()) return;
  episode["converged"] = false;
  episode["reason"] = "diverged";
  for (json& g : (*summary)["groups"]) {
    if (g["key"] != episode["group"]) continue;
    g["converged"] = g["converged"].get<int>() - 1;
    g["success_rate"] = g["converged"].get<double>() / g["recorded"].get<double>();
  }
}

double Allowed(const MetricSpec& t, double base) {
  return std::max(t.abs_tolerance, t.rel_tolerance * std::abs(base));
}

// every gated metric of the loop and of every registered scenario, test-only ones and
// those no committed baseline runs included
std::vector<MetricSpec> Gated() {
  std::vector<MetricSpec> gated;
  for (const MetricSpec& m : DeclaredMetrics()) {
    if (m.gated) gated.push_back(m);
  }
  return gated;
}

// Pushes metric t of episode e of summary base just past its tolerance (compare: exit 1)
// and just inside it (exit 0).
void ExpectGatedAt(const fs::path& base_path, const json& base, size_t e, const MetricSpec& t,
                   const std::string& what) {
  json pushed = base;
  json& v = pushed["episodes"][e]["metrics"][t.name];
  const double b = v.get<double>();
  const double worse = t.better == Better::kHigher ? -1 : 1;
  v = b + worse * (Allowed(t, b) * 1.01 + 1e-6);
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(pushed, "pushed.json"), {}), 1) << what << " " << t.name;
  v = b + worse * Allowed(t, b) * 0.99;
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(pushed, "inside.json"), {}), 0) << what << " " << t.name;
}

TEST(CompareTest, EveryGatedMetricOfOneEpisodePushedPastItsToleranceIsARegression) {
  std::set<std::string> exercised;
  for (const char* baseline : {"baseline", "baseline_pauli"}) {
    const fs::path base_path = Baseline(baseline);
    const json base = Read(base_path);
    ASSERT_EQ(base["schema"], "servobench.summary/3") << "re-record with bash scripts/update_baseline.sh";
    EXPECT_EQ(RunCompareCommand(base_path.string(), base_path.string(), {}), 0) << baseline;
    for (const MetricSpec& t : Gated()) {
      std::set<std::string> groups;   // one episode of each group
      for (size_t e = 0; e < base["episodes"].size(); ++e) {
        const json& episode = base["episodes"][e];
        if (!episode["converged"].get<bool>() || !episode["metrics"].contains(t.name)) continue;
        if (!groups.insert(episode["group"].get<std::string>()).second) continue;
        ExpectGatedAt(base_path, base, e, t, std::string(baseline) + " episode " + std::to_string(e));
        exercised.insert(t.name);
      }
    }
    // an episode that no longer converges; a group that is gone
    json failed = base;
    for (size_t e = 0; e < failed["episodes"].size(); ++e) {
      if (!failed["episodes"][e]["converged"].get<bool>()) continue;
      FailEpisode(&failed, e);
      break;
    }
    EXPECT_EQ(RunCompareCommand(base_path.string(), Write(failed, "failed.json"), {}), 1) << baseline;
    json lost = base;   // the group and its episodes
    const json gone = lost["groups"][0]["key"];
    lost["groups"].erase(0);
    json kept = json::array();
    for (const json& e : lost["episodes"]) {
      if (e["group"] != gone) kept.push_back(e);
    }
    lost["episodes"] = kept;
    EXPECT_EQ(RunCompareCommand(base_path.string(), Write(lost, "lost.json"), {}), 1) << baseline;
  }
  // every other gate but the success rate (a population's), of a scenario that no
  // committed baseline runs (a new or test-only one): on a baseline episode that carries it
  // at 1, in both summaries, so that a scenario with a gated metric needs no baseline
  const fs::path base_path = Baseline("baseline");
  for (const MetricSpec& t : Gated()) {
    if (t.name == "success_rate" || exercised.count(t.name)) continue;
    json base = Read(base_path);
    size_t e = 0;
    while (!base["episodes"][e]["converged"].get<bool>()) ++e;
    base["episodes"][e]["metrics"][t.name] = 1.0;
    const fs::path carried = Write(base, "carried_" + t.name + ".json");
    EXPECT_EQ(RunCompareCommand(carried.string(), carried.string(), {}), 0) << t.name;
    ExpectGatedAt(carried, base, e, t, "a metric no baseline measures");
  }
}

// A group's every converged episode and its median shifted by delta.
json Shifted(const json& base, size_t group, const MetricSpec& t, double delta) {
  json s = base;
  const std::string key = s["groups"][group]["key"];
  s["groups"][group][t.name]["median"] = s["groups"][group][t.name]["median"].get<double>() + delta;
  for (json& episode : s["episodes"]) {
    if (episode["group"] == key && episode["metrics"].contains(t.name)) {
      episode["metrics"][t.name] = episode["metrics"][t.name].get<double>() + delta;
    }
  }
  return s;
}

TEST(CompareTest, APopulationRegressionIsBeyondToleranceAndSignificant) {
  const fs::path base_path = Baseline("baseline");
  const json base = Read(base_path);
  CompareOptions population;
  population.population = true;
  EXPECT_EQ(RunCompareCommand(base_path.string(), base_path.string(), population), 0);
  const MetricSpec position = *FindDeclaredMetric("final_position_error_mm");
  const json& g = base["groups"][0];
  ASSERT_GE(g["converged"].get<int>(), 5) << "a baseline group needs episodes enough for a test";
  const double allowed = Allowed(position, g["final_position_error_mm"]["median"].get<double>());
  // every episode worse: significant (Mann-Whitney p < 0.05 with 5 or more a side)
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(Shifted(base, 0, position, 1000 * allowed), "all.json"),
                              population), 1);
  // within tolerance: not a regression however significant
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(Shifted(base, 0, position, 0.9 * allowed), "within.json"),
                              population), 0);
  // beyond tolerance but at a level no test of this n reaches
  CompareOptions strict = population;
  strict.alpha = 1e-9;
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(Shifted(base, 0, position, 1000 * allowed), "strict.json"),
                              strict), 0);
  // success rates: every episode of a group failing is significant (Fisher)
  json failing = base;
  for (size_t e = 0; e < failing["episodes"].size(); ++e) {
    if (failing["episodes"][e]["group"] == failing["groups"][0]["key"]) FailEpisode(&failing, e);
  }
  ASSERT_EQ(failing["groups"][0]["converged"], 0);
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(failing, "failing.json"), population), 1);
  strict.alpha = 1e-9;
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(failing, "failing.json"), strict), 0);
}

TEST(CompareTest, SummariesOfDifferentSpecsAreRefusedUnlessAllowed) {
  const fs::path base_path = Baseline("baseline");
  json other = Read(base_path);
  other["metadata"]["spec"]["repetitions"] = 5;
  const std::string path = Write(other, "other_spec.json");
  try {
    RunCompareCommand(base_path.string(), path, {});
    FAIL() << "another spec was compared";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("repetitions: 2 -> 5"), std::string::npos) << e.what();
  }
  CompareOptions allow;
  allow.allow_spec_change = true;
  EXPECT_EQ(RunCompareCommand(base_path.string(), path, allow), 0);
  CompareOptions bad;
  bad.alpha = 0;
  EXPECT_THROW(RunCompareCommand(base_path.string(), base_path.string(), bad), UsageError);
}

// The same spec on both sides and not one id in common: a baseline that no longer pairs
// (a change entered every episode's id) is a regression, never a quiet population test
// that passes; asked for by --population, the population test stands alone
TEST(CompareTest, ABaselineThatNoLongerPairsIsARegression) {
  const fs::path base_path = Baseline("baseline");
  json renamed = Read(base_path);
  for (json& e : renamed["episodes"]) e["id"] = "x" + e["id"].get<std::string>();
  const std::string path = Write(renamed, "renamed_ids.json");
  ::testing::internal::CaptureStdout();
  const int exit_code = RunCompareCommand(base_path.string(), path, {});
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(exit_code, 1);
  EXPECT_NE(out.find("they no longer pair"), std::string::npos) << out;
  CompareOptions population;
  population.population = true;
  EXPECT_EQ(RunCompareCommand(base_path.string(), path, population), 0);
  // summaries of other specs share no episodes by design: compared as populations
  renamed["metadata"]["spec"]["repetitions"] = 5;
  CompareOptions allow;
  allow.allow_spec_change = true;
  EXPECT_EQ(RunCompareCommand(base_path.string(), Write(renamed, "renamed_other_spec.json"), allow), 0);
}

// A summary whose groups and episodes disagree is refused (UsageError: exit 2), whichever
// side it is and however they disagree; before this check an emptied episode list under
// intact groups compared as "0 regressions" (exit 0)
TEST(CompareTest, ASummaryWhoseGroupsAndEpisodesDisagreeIsRefused) {
  const fs::path base_path = Baseline("baseline");
  const json base = Read(base_path);
  ASSERT_EQ(RunCompareCommand(base_path.string(), base_path.string(), {}), 0);
  json emptied = base;
  emptied["episodes"] = json::array();
  json one_lost = base;
  one_lost["episodes"].erase(one_lost["episodes"].begin() + 3);
  json flipped = base;
  flipped["episodes"][0]["converged"] = !flipped["episodes"][0]["converged"].get<bool>();
  json stranger = base;
  stranger["episodes"][5]["group"] = "no such group";
  for (const auto& [name, summary] : std::vector<std::pair<std::string, json>>{
           {"emptied", emptied}, {"one_lost", one_lost}, {"flipped", flipped}, {"stranger", stranger}}) {
    const std::string path = Write(summary, "disagree_" + name + ".json");
    for (const bool as_new : {true, false}) {
      try {
        as_new ? RunCompareCommand(base_path.string(), path, {}) : RunCompareCommand(path, base_path.string(), {});
        ADD_FAILURE() << name << " was compared";
      } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("groups and episodes disagree"), std::string::npos) << e.what();
      }
    }
    CompareOptions paired;
    paired.pair = "gains=0.1:gains=0.2";
    EXPECT_THROW(RunPairedAnalysis(base_path.string(), path, paired), UsageError) << name;
  }
}

}  // namespace
}  // namespace servobench
