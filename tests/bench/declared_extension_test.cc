// A law and a scenario added as one file each (damped_ibvs_law.cc, tilted_camera_scenario.cc
// in this folder, registering themselves) reach everything through their descriptions
// and declarations, with no other edit: describe lists the law's parameter and the
// scenario's parameter and metric, a sweep carries both into group keys and the summary,
// and compare gates the scenario's metric by its declared direction and tolerance.

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/compare.h"
#include "bench/describe_command.h"
#include "bench/run_record.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "harness/errors.h"
#include "harness/metrics.h"
#include "harness/scenario.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kMetric = "task.final_view_angle_deg";

std::string Described(const std::string& name) {
  ::testing::internal::CaptureStdout();
  RunDescribeCommand(name);
  return ::testing::internal::GetCapturedStdout();
}

std::string Write(const json& j, const fs::path& p) {
  std::ofstream(p) << j.dump();
  return p.string();
}

TEST(DeclaredExtensionTest, DescribeListsTheTestLawsAndScenariosParametersAndMetric) {
  const std::string law = Described("test_damped_ibvs");
  EXPECT_NE(law.find("damping"), std::string::npos) << law;
  const std::string scenario = Described("test_tilted_camera");
  EXPECT_NE(scenario.find("tilt_deg"), std::string::npos) << scenario;
  EXPECT_NE(scenario.find(kMetric), std::string::npos) << scenario;
  EXPECT_NE(scenario.find("higher"), std::string::npos) << scenario;
  const std::string overview = Described("");
  EXPECT_NE(overview.find("test_damped_ibvs"), std::string::npos);
  EXPECT_NE(overview.find("test_tilted_camera"), std::string::npos);
  const std::optional<MetricSpec> m = FindDeclaredMetric(kMetric);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->better, Better::kHigher);
  EXPECT_TRUE(m->gated);
  EXPECT_EQ(m->abs_tolerance, 1);
}

TEST(DeclaredExtensionTest, ASweepCarriesBothIntoGroupsAndSummaryAndCompareGatesTheMetric) {
  const fs::path dir = fs::path(::testing::TempDir()) / "declared_extension";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const json spec = {{"format", 1},
                     {"name", "declared-extension"},
                     {"scenario", "test_tilted_camera"},
                     {"controllers", {{{"name", "test_damped_ibvs"}, {"gains", {0.2}}, {"damping", {0.01, 0.5}}}}},
                     {"tilt_deg", {5, 20}},
                     {"episode", {{"perception", "ideal"}, {"timeout_s", 30}}}};
  SweepOptions options;
  options.spec = Write(spec, dir / "spec.json");
  options.out_dir = (dir / "out").string();
  options.jobs = 1;
  options.quiet = true;
  RunSweep(options);
  const fs::path summary_path = dir / "out" / "summary.json";
  std::ifstream in(summary_path);
  const json summary = json::parse(in);
  ASSERT_EQ(summary["groups"].size(), 4u);
  std::set<std::string> keys;
  for (const json& g : summary["groups"]) {
    const std::string key = g["key"];
    keys.insert(key);
    EXPECT_EQ(g["converged"], 1) << key;
    // the goal is tilted by tilt_deg from looking straight down: the final view angle is it
    const double tilt = g["settings"]["tilt_deg"].get<double>();
    ASSERT_TRUE(g.contains("task") && g["task"].contains("final_view_angle_deg")) << g.dump();
    EXPECT_NEAR(g["task"]["final_view_angle_deg"]["median"].get<double>(), tilt, 0.5) << key;
  }
  EXPECT_EQ(keys.count("test_damped_ibvs[damping=0.5] gains=0.2 camera=mono calibration=exact tilt_deg=20"), 1u)
      << *keys.begin();
  EXPECT_EQ(keys.count("test_damped_ibvs gains=0.2 camera=mono calibration=exact tilt_deg=5"), 1u) << *keys.begin();

  // compare: the metric of one episode lowered past its tolerance (1°, higher is better)
  // is a regression, within it none, raised (better) none
  auto moved = [&](double delta) {
    json s = summary;
    json& v = s["episodes"][0]["metrics"][kMetric];
    v = v.get<double>() + delta;
    return Write(s, dir / "moved.json");
  };
  EXPECT_EQ(RunCompareCommand(summary_path.string(), summary_path.string(), {}), 0);
  EXPECT_EQ(RunCompareCommand(summary_path.string(), moved(-1.01), {}), 1);
  EXPECT_EQ(RunCompareCommand(summary_path.string(), moved(-0.99), {}), 0);
  EXPECT_EQ(RunCompareCommand(summary_path.string(), moved(+5), {}), 0);
  // a tolerances file may name it
  CompareOptions loose;
  loose.tolerances_path = Write({{kMetric, {{"abs", 10}}}}, dir / "tolerances.json");
  EXPECT_EQ(RunCompareCommand(summary_path.string(), moved(-5), loose), 0);
  // and the population test gates it too: a group's median 5° worse, in a summary
  // without its episodes (one episode a group is too few for a test: the median decides)
  json worse = summary;
  worse.erase("episodes");
  worse["schema"] = "servobench.summary/2";
  const std::string group = worse["groups"][0]["key"];
  json& median = worse["groups"][0]["task"]["final_view_angle_deg"]["median"];
  median = median.get<double>() - 5;
  CompareOptions population;
  population.population = true;
  EXPECT_EQ(RunCompareCommand(summary_path.string(), Write(worse, dir / "worse.json"), population), 1);
}

// The test scenario never calls a perturbation function, yet the loop perturbs what its
// law sees: with a camera that (nearly) stands still, every cycle's features minus the
// noise-free ones have the configured σ (2400 draws: σ's estimate within ~1.5%).
TEST(DeclaredExtensionTest, AScenarioThatNeverPerturbsIsPerturbedByTheLoop) {
  EpisodeConfig config = DefaultEpisodeConfig("test_tilted_camera", "test_damped_ibvs");
  config.controller.params["gains"] = std::vector<double>(6, 1e-9);
  config.episode.perception = "ideal";
  config.episode.max_cycles_per_phase = 300;
  const EpisodeRecord still = RunEpisode(config, nullptr);
  config.episode.perturbation.pixel_noise_px = 0.5;
  const EpisodeRecord noisy = RunEpisode(config, nullptr);
  ASSERT_EQ(noisy.trace.size(), 300u) << noisy.metrics.reason << ": " << noisy.metrics.reason_detail;
  const Eigen::VectorXd truth = still.trace.front().image_features;
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (const CycleRecord& c : noisy.trace) {
    ASSERT_EQ(c.image_features.size(), truth.size());
    for (int i = 0; i < truth.size(); ++i) {
      const double d = c.image_features[i] - truth[i];
      sum += d;
      sum_sq += d * d;
      ++n;
    }
  }
  const double mean = sum / n, sigma = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0, 0.05);
  EXPECT_NEAR(sigma, 0.5, 0.05);
  // and without noise nothing moves it
  EXPECT_LT((still.trace.back().image_features - truth).cwiseAbs().maxCoeff(), 1e-3);
}

// A new file is untracked until committed: editing it must change the build id, or a
// resumed sweep would reuse records of the old code. An untracked scratch file outside
// the source folders does not.
TEST(DeclaredExtensionTest, TheBuildIdHashesUntrackedSourceFiles) {
  const fs::path repo = fs::path(::testing::TempDir()) / "build_id_repo";
  fs::remove_all(repo);
  fs::create_directories(repo / "harness" / "scenarios");
  std::ofstream(repo / "CMakeLists.txt") << "project(x)\n";
  const std::string git = "git -C '" + repo.string() + "' -c user.name=t -c user.email=t@t ";
  ASSERT_EQ(std::system((git + "init -q && " + git + "add . && " + git + "commit -qm init").c_str()), 0);
  const json clean = BuildInfoOf(repo.string());
  EXPECT_FALSE(clean["dirty"].get<bool>());
  std::ofstream(repo / "notes.txt") << "scratch";
  EXPECT_EQ(BuildInfoOf(repo.string())["id"], clean["id"]);
  std::ofstream(repo / "harness" / "scenarios" / "mine.cc") << "int a = 1;";
  const json added = BuildInfoOf(repo.string());
  EXPECT_TRUE(added["dirty"].get<bool>());
  EXPECT_NE(added["id"], clean["id"]);
  std::ofstream(repo / "harness" / "scenarios" / "mine.cc") << "int a = 2;";
  const json edited = BuildInfoOf(repo.string());
  EXPECT_NE(edited["id"], added["id"]);
}

// A spec's short name for a field (the pliers' start "axis" for axis_T, declared in its
// Describe with v.Alias) is read as the field and written under the field's name; both
// at once are refused.
TEST(DeclaredExtensionTest, AShortNameInASpecIsReadAsItsField) {
  json spec = {{"format", 1},
               {"controllers", {{{"name", "blob2d"}, {"gains", {0.1}}}}},
               {"start", {{"poses", {{{"rotation_deg", 10}, {"axis", {0, 1, 1}}, {"offset", {0, 0, -0.01}}}}}}}};
  const SweepSpec parsed = ParseSweepSpec(spec, CodeVersion());
  ASSERT_EQ(parsed.episodes.size(), 1u);
  const json& start = parsed.episodes[0].config.scenario_params["start"];
  EXPECT_EQ(start["axis_T"], json({0.0, 1.0, 1.0}));
  EXPECT_EQ(start["offset_E"], json({0.0, 0.0, -0.01}));
  EXPECT_FALSE(start.contains("axis"));
  spec["start"]["poses"][0]["axis_T"] = {1, 0, 0};
  EXPECT_THROW(ParseSweepSpec(spec, CodeVersion()), UsageError);
}

// The loop writes its own metrics directly: every one it and the built-in scenarios
// record is declared (a scenario's undeclared metric is a logic_error of ServoLoop).
TEST(DeclaredMetricsTest, EveryMetricAnEpisodeRecordsIsDeclaredAndSharedNamesAgree) {
  for (const char* scenario : {"free_camera", "dots"}) {
    EpisodeConfig config = DefaultEpisodeConfig(scenario);
    config.episode.perception = "ideal";
    config.episode.perturbation.dropout = 0.1;
    const EpisodeRecord record = RunEpisode(config, nullptr);
    EXPECT_EQ(record.metrics.reason, "converged") << scenario << ": " << record.metrics.reason_detail;
    for (const auto& [name, value] : record.metrics.values) {
      EXPECT_TRUE(LoopMetrics().Has(name)) << scenario << ": " << name;
    }
  }
  // a task metric two scenarios declare means one thing
  std::map<std::string, MetricSpec> seen;
  for (const ScenarioEntry& s : Scenarios().entries()) {
    for (const MetricSpec& m : s.metrics) {
      const auto [it, fresh] = seen.emplace(m.name, m);
      if (fresh) continue;
      EXPECT_EQ(it->second.unit, m.unit) << m.name;
      EXPECT_EQ(it->second.better, m.better) << m.name;
      EXPECT_EQ(it->second.gated, m.gated) << m.name;
      EXPECT_EQ(it->second.abs_tolerance, m.abs_tolerance) << m.name;
      EXPECT_EQ(it->second.rel_tolerance, m.rel_tolerance) << m.name;
    }
  }
}

}  // namespace
}  // namespace servobench
