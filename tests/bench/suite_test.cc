// Suites (bench/suite.h) and the specs of parts they run as (bench/sweep_spec.h): the
// union of parts, the pinned starts' hash, the quick and full forms, the scorecard's
// statistics against their definitions, and a quick run from the command line.

#include "bench/suite.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "bench/statistics.h"
#include "bench/sweep_spec.h"
#include "harness/errors.h"
#include "tests/bench/cli.h"

namespace servobench {
namespace {

using nlohmann::json;
using servobench_test::ScratchDir;
using servobench_test::Servobench;

json TwoParts() {
  return json::parse(R"({
    "format": 1, "name": "two", "controllers": [{"name": "point_ibvs", "gains": [0.5]}],
    "episode": {"timeout_s": 3, "perception": "ideal"},
    "parts": [
      {"name": "fc", "tags": {"task": "fc"}, "scenario": "free_camera",
       "canonical": [{"task": "general", "amount": 0.5}, {"task": "general", "amount": 1}]},
      {"name": "poster", "tags": {"task": "poster"}, "scenario": "poster", "episode": {"timeout_s": 2}}
    ]})");
}

TEST(SuiteTest, ASpecOfPartsIsTheUnionOfItsPartsEachNamedAndTagged) {
  const SweepSpec spec = ParseSweepSpec(TwoParts(), "v");
  ASSERT_EQ(spec.episodes.size(), 3u);
  std::set<int> settings;
  for (size_t i = 0; i < spec.episodes.size(); ++i) {
    const SweepEpisode& e = spec.episodes[i];
    EXPECT_EQ(e.index, static_cast<int>(i));
    EXPECT_EQ(e.group_key.rfind(e.part + ": ", 0), 0u) << e.group_key;
    EXPECT_EQ(e.tags["task"], e.part);
    settings.insert(e.setting);
  }
  EXPECT_EQ(settings.size(), 3u);   // a setting pairs laws within one part only
  EXPECT_EQ(spec.episodes[0].config.scenario, "free_camera");
  EXPECT_EQ(spec.episodes[2].config.scenario, "poster");
  // the top level's episode settings, a part's own fields winning
  EXPECT_DOUBLE_EQ(spec.episodes[0].config.episode.timeout_s, 3);
  EXPECT_DOUBLE_EQ(spec.episodes[2].config.episode.timeout_s, 2);
  EXPECT_EQ(spec.episodes[2].config.episode.perception, "ideal");
  // the same episodes as the parts run alone (ids are of the resolved configuration)
  json alone = TwoParts()["parts"][1];
  alone.erase("name");
  alone.erase("tags");
  alone["format"] = 1;
  alone["controllers"] = TwoParts()["controllers"];
  alone["episode"] = {{"timeout_s", 2}, {"perception", "ideal"}};
  EXPECT_EQ(ParseSweepSpec(alone, "v").episodes[0].id, spec.episodes[2].id);
}

TEST(SuiteTest, APartsRefusalNamesThePart) {
  json bad = TwoParts();
  bad["parts"][1]["side_m"] = 99;
  try {
    ParseSweepSpec(bad, "v");
    FAIL() << "accepted";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("$.parts[1] (poster)"), std::string::npos) << e.what();
  }
  json twice = TwoParts();
  twice["parts"][1]["name"] = "fc";
  EXPECT_THROW(ParseSweepSpec(twice, "v"), UsageError);
  json own = TwoParts();
  own["parts"][0]["format"] = 1;
  EXPECT_THROW(ParseSweepSpec(own, "v"), UsageError);
}

// parts rendered at two image sizes: each worker makes its renderer again for the other
TEST(SuiteTest, PartsOfOtherImageSizesRunInOneSweep) {
  json spec = TwoParts();
  spec["episode"] = {{"timeout_s", 0.3}};
  spec["parts"][1]["episode"] = {{"width", 160}, {"height", 120}};
  const std::filesystem::path dir = ScratchDir("sizes_sweep");
  std::ofstream(dir / "spec.json") << spec.dump();
  const auto run = Servobench("sweep " + (dir / "spec.json").string() + " --out " + (dir / "out").string() +
                              " -j 1 --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  std::ifstream in(dir / "out" / "summary.json");
  const json summary = json::parse(in);
  ASSERT_EQ(summary["episodes"].size(), 3u);
  for (const json& e : summary["episodes"]) EXPECT_EQ(e["reason"], "timeout") << e.dump();
}

// an external law's label names its group instead of its command
TEST(SuiteTest, AnExternalLawsLabelNamesItsGroup) {
  json spec = TwoParts();
  spec["controllers"] = json::parse(R"([{"name": "external", "gains": [0.5], "protocol": 2,
                                        "command": "/usr/bin/python3 /somewhere/my_law.py", "label": "mine-v2"}])");
  const SweepSpec parsed = ParseSweepSpec(spec, "v");
  for (const SweepEpisode& e : parsed.episodes) {
    EXPECT_NE(e.group_key.find(": external(mine-v2)"), std::string::npos) << e.group_key;
    EXPECT_EQ(e.group_key.find("my_law.py"), std::string::npos) << e.group_key;
  }
  spec["controllers"][0]["label"] = "two words";
  EXPECT_THROW(ParseSweepSpec(spec, "v"), UsageError);
}

TEST(SuiteTest, TheCommittedSuiteLoadsAndAnEditedStartIsRefused) {
  const json suite = LoadSuite("servobench-v1");
  EXPECT_EQ(suite["suite"], "servobench-v1");
  EXPECT_EQ(suite["tasks"].size(), 9u);
  // each task's starts: equal counts per rotation third, rotations rising by third
  for (const json& task : suite["tasks"]) {
    if (task["name"] == "peg_in_hole") continue;   // no rotation: one stratum
    std::map<int, std::pair<double, double>> range;
    std::map<int, int> count;
    for (const json& s : task["starts"]) {
      const int t = s["third"];
      const double r = s["rotation_deg"];
      auto [it, fresh] = range.try_emplace(t, r, r);
      it->second = {std::min(it->second.first, r), std::max(it->second.second, r)};
      ++count[t];
    }
    ASSERT_EQ(count.size(), 3u) << task["name"];
    EXPECT_EQ(count[1], count[2]);
    EXPECT_EQ(count[2], count[3]);
    if (task["name"] != "fc_translation") {
      EXPECT_LE(range[1].second, range[2].first) << task["name"];
      EXPECT_LE(range[2].second, range[3].first) << task["name"];
    }
  }
  json edited = suite;
  edited["tasks"][4]["starts"][0]["start"]["t_m"][0] = 0.0123;
  const std::filesystem::path dir = ScratchDir("edited_suite");
  std::ofstream(dir / "edited.json") << edited.dump(1);
  try {
    LoadSuite((dir / "edited.json").string());
    FAIL() << "an edited start was accepted";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("is not the pinned"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadSuite("servobench-v0"), UsageError);
}

TEST(SuiteTest, TheQuickFormTakesOneStartPerThirdAndLeavesOutTasksALawCannotRun) {
  const json suite = LoadSuite("servobench-v1");
  std::vector<std::string> not_applicable;
  const json quick = SuiteSpec(suite, json::parse(R"([{"name": "point_ibvs", "gains": [0.1]}])"), true, &not_applicable);
  ASSERT_EQ(not_applicable.size(), 2u);
  EXPECT_EQ(not_applicable[0].rfind("pliers: point_ibvs: ", 0), 0u) << not_applicable[0];
  EXPECT_EQ(not_applicable[1].rfind("peg_in_hole: point_ibvs: ", 0), 0u) << not_applicable[1];
  // seven tasks × three conditions × three thirds, one start each
  EXPECT_EQ(quick["parts"].size(), 63u);
  const SweepSpec spec = ParseSweepSpec(quick, "v");
  EXPECT_EQ(spec.episodes.size(), 63u);
  for (const SweepEpisode& e : spec.episodes) {
    EXPECT_EQ(e.part, e.tags["task"].get<std::string>() + "/" + e.tags["condition"].get<std::string>() + "/" +
                          e.tags["third"].get<std::string>());
    if (e.tags["condition"] == "hard") {
      EXPECT_DOUBLE_EQ(e.config.episode.perturbation.pixel_noise_px, 1.0);
      EXPECT_DOUBLE_EQ(e.config.episode.converged_px, 4.0);
      EXPECT_EQ(e.config.scenario_params["calibration"], "coarse");
    }
    if (e.tags["condition"] == "mild") {
      EXPECT_DOUBLE_EQ(e.config.episode.perturbation.pixel_noise_px, 0.25);
      EXPECT_DOUBLE_EQ(e.config.episode.converged_px, 1.5);
    }
    if (e.tags["condition"] == "none") {
      EXPECT_DOUBLE_EQ(e.config.episode.perturbation.pixel_noise_px, 0.0);
      EXPECT_DOUBLE_EQ(e.config.episode.converged_px, 0.5);   // the loop's own
    }
    EXPECT_EQ(e.config.episode.converged_cycles, 50);   // the suite's: what the strict criterion looks at
  }
  // the full form: every start
  const json full = SuiteSpec(suite, json::parse(R"([{"name": "point_ibvs", "gains": [0.1]}])"), false, nullptr);
  EXPECT_EQ(ParseSweepSpec(full, "v").episodes.size(), 7u * 3 * 24);
  // a law no task takes
  EXPECT_THROW(SuiteSpec(suite, json::parse(R"([{"name": "nowhere"}])"), true, nullptr), UsageError);
}

// rliable's stratified bootstrap: each stratum resampled within itself. Against normal
// theory for the mean of strata means, sd = sqrt(Σ σ_i² / n_i) / k.
TEST(SuiteTest, TheStratifiedBootstrapKeepsEachStratumAndAgreesWithNormalTheory) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0, 1);
  std::vector<std::vector<double>> strata(3);
  const double sigma[3] = {1, 2, 4};
  const int sizes[3] = {400, 300, 200};
  for (int s = 0; s < 3; ++s) {
    for (int i = 0; i < sizes[s]; ++i) strata[s].push_back(10 * s + sigma[s] * normal(rng));
  }
  auto mean_of_means = [&](const std::vector<std::vector<double>>& r) {
    double sum = 0;
    for (size_t s = 0; s < r.size(); ++s) {
      EXPECT_EQ(r[s].size(), strata[s].size());
      double m = 0;
      for (double x : r[s]) m += x;
      sum += m / r[s].size();
    }
    return sum / r.size();
  };
  const auto [low, high] = StratifiedBootstrapInterval(strata, mean_of_means, 3, 4000);
  double variance = 0, centre = mean_of_means(strata);
  for (int s = 0; s < 3; ++s) variance += sigma[s] * sigma[s] / sizes[s];
  const double sd = std::sqrt(variance) / 3;
  EXPECT_NEAR(high - low, 2 * 1.96 * sd, 0.1 * 2 * 1.96 * sd);
  EXPECT_NEAR((low + high) / 2, centre, 0.1 * sd);
  // a stratum of one value resamples to itself
  auto mean_of_two = [](const std::vector<std::vector<double>>& r) { return (r[0][0] + r[1][0]) / 2; };
  const auto [a, b] = StratifiedBootstrapInterval({{5.0}, {7.0}}, mean_of_two, 1, 100);
  EXPECT_DOUBLE_EQ(a, 6.0);
  EXPECT_DOUBLE_EQ(b, 6.0);
}

// A suite folder of made-up outcomes: the scorecard's numbers against their definitions
void WriteFolder(const std::filesystem::path& dir, const json& episodes) {
  std::ofstream(dir / "spec.json") << json({{"format", 1}, {"suite", {{"name", "made-up"}, {"hash", "0"},
                                                                       {"form", "quick"}}}}).dump();
  std::ofstream(dir / "summary.json") << json({{"episodes", episodes}}).dump();
}

json Episode(const std::string& law, const std::string& task, const std::string& third, int setting, bool converged,
             double time) {
  json metrics = {{"pose_success_loose", converged ? 1.0 : 0.0}};
  if (converged) metrics["time_to_converge_s"] = time;
  return {{"law", law}, {"part", task + "/none/" + third}, {"setting", setting}, {"converged", converged},
          {"tags", {{"task", task}, {"condition", "none"}, {"third", third}}}, {"metrics", metrics}};
}

TEST(SuiteTest, TheScorecardsNumbersFollowTheirDefinitions) {
  json episodes = json::array();
  // law A: task x 8 of 8 (times 1..8 across thirds), task y 2 of 8; law B: fails where A
  // succeeds on x, and converges later than A where both converge on y
  for (int i = 0; i < 8; ++i) {
    const std::string third = std::to_string(1 + i % 3);
    episodes.push_back(Episode("A", "x", third, i, true, 1.0 + i));
    episodes.push_back(Episode("B", "x", third, i, false, 0));
    episodes.push_back(Episode("A", "y", third, 100 + i, i < 2, 1.0));
    episodes.push_back(Episode("B", "y", third, 100 + i, i < 2, 2.0));
  }
  const std::filesystem::path dir = ScratchDir("made_up_suite");
  WriteFolder(dir, episodes);
  const json card = Scorecard(dir.string());
  const json& a = card["laws"]["A"];
  ASSERT_EQ(a["cells"].size(), 2u);
  const json& x = a["cells"][0];
  EXPECT_EQ(x["task"], "x");
  EXPECT_EQ(x["success"]["k"], 8);
  const auto [wl, wh] = WilsonInterval(8, 8);
  EXPECT_DOUBLE_EQ(x["success"]["ci95"][0].get<double>(), wl);
  EXPECT_DOUBLE_EQ(x["success"]["ci95"][1].get<double>(), wh);
  EXPECT_TRUE(x["pose_success_strict"].is_null());   // not measured: absent, not 0
  // IQM of 1..8: the middle half 3, 4, 5, 6
  EXPECT_DOUBLE_EQ(x["time_to_converge_s"]["iqm"].get<double>(), 4.5);
  EXPECT_LE(x["time_to_converge_s"]["ci95"][0].get<double>(), 4.5);
  EXPECT_GE(x["time_to_converge_s"]["ci95"][1].get<double>(), 4.5);
  // the score: the mean of the cells' rates (1 and 1/4), inside its interval
  const json& score = a["score"];
  EXPECT_DOUBLE_EQ(score["value"].get<double>(), (1.0 + 0.25) / 2);
  EXPECT_LT(score["ci95"][0].get<double>(), score["value"].get<double>());
  EXPECT_GT(score["ci95"][1].get<double>(), score["value"].get<double>());
  EXPECT_EQ(a["by_third"]["1"]["n"], 6);
  // A beats B on x's 8 pairs and on y's 2 both converged (sooner); 6 ties on y
  bool found = false;
  for (const json& p : card["probability_of_improvement"]) {
    if (p["law"] == "A" && p["over"] == "B") {
      found = true;
      EXPECT_EQ(p["pairs"], 16);
      EXPECT_DOUBLE_EQ(p["probability"].get<double>(), (10 + 0.5 * 6) / 16.0);
    }
  }
  EXPECT_TRUE(found);
  // Jeffreys' interval of one large cell: close to the normal approximation
  json many = json::array();
  for (int i = 0; i < 400; ++i) many.push_back(Episode("C", "z", "1", i, i % 2 == 0, 1.0));
  WriteFolder(dir, many);
  const json c = Scorecard(dir.string())["laws"]["C"]["score"];
  const double half = 1.96 * std::sqrt(0.25 / 400);
  EXPECT_NEAR(c["ci95"][0].get<double>(), 0.5 - half, 0.005);
  EXPECT_NEAR(c["ci95"][1].get<double>(), 0.5 + half, 0.005);
}

TEST(SuiteTest, TheCommandLineListsDescribesAndRefusesInOneLine) {
  const auto list = Servobench("suite list");
  EXPECT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find("servobench-v1"), std::string::npos);
  const auto describe = Servobench("suite describe servobench-v1");
  EXPECT_EQ(describe.exit_code, 0) << describe.err;
  EXPECT_NE(describe.out.find("pliers"), std::string::npos);
  const std::filesystem::path dir = ScratchDir("refused_suite");
  const auto unknown = Servobench("suite run --quick --controller nowhere --out " + (dir / "out").string());
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("no task of servobench-v1 takes the controller"), std::string::npos) << unknown.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  const auto no_suite = Servobench("suite run servobench-v9 --quick --controller point_ibvs --out " + dir.string());
  EXPECT_EQ(no_suite.exit_code, 2);
  EXPECT_NE(no_suite.err.find("unknown suite 'servobench-v9'"), std::string::npos) << no_suite.err;
  const auto not_a_suite = Servobench("suite score " + dir.string());
  EXPECT_NE(not_a_suite.exit_code, 0);
}

// the quick form end to end, as CI runs it: 63 rendered episodes, then a resume that runs
// none and scores the same
TEST(SuiteTest, TheQuickFormRunsResumesAndScores) {
  const std::filesystem::path dir = ScratchDir("quick_suite") / "out";
  const auto first = Servobench("suite run --quick --controller point_ibvs -j 2 --quiet --out " + dir.string());
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.err.find("not applicable: pliers: point_ibvs"), std::string::npos) << first.err;
  std::ifstream in(dir / "scorecard.json");
  const json card = json::parse(in);
  const json& law = card["laws"]["point_ibvs gains=0.1"];
  EXPECT_EQ(law["cells"].size(), 21u);
  int episodes = 0;
  for (const json& cell : law["cells"]) episodes += cell["success"]["n"].get<int>();
  EXPECT_EQ(episodes, 63);
  EXPECT_EQ(card["suite"]["form"], "quick");
  const auto again = Servobench("suite run --quick --controller point_ibvs -j 2 --out " + dir.string());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  std::ifstream in_again(dir / "scorecard.json");
  EXPECT_EQ(json::parse(in_again), card);
}

}  // namespace
}  // namespace servobench
