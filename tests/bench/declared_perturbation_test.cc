// An image perturbation added as one file (vignette_perturbation.cc in this folder,
// registering itself) reaches everything through its description: describe and
// Declarations() list it in the imaging chain, a spec's out-of-range value is refused by
// its path, ideal perception refuses it, the loop applies it to the images a law sees, and
// a sweep carries it into records, episode ids, group keys and the summary.

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/describe_command.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "harness/episode.h"
#include "harness/errors.h"
#include "harness/renderer.h"

namespace servobench {

std::atomic<int>& TestVignetteApplied();   // vignette_perturbation.cc

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kField = "test_vignette_strength";

TEST(DeclaredPerturbationTest, DescribeAndTheDeclarationsListIt) {
  const json declarations = Declarations();
  bool listed = false;
  for (const json& p : declarations["image_perturbations"]) {
    if (p["name"] != "test_vignette") continue;
    listed = true;
    EXPECT_EQ(p["stage"], "optics");
    ASSERT_EQ(p["parameters"].size(), 1u);
    EXPECT_EQ(p["parameters"][0]["path"], std::string("episode.perturbation.image.") + kField);
    EXPECT_EQ(p["parameters"][0]["range"], "[0, 1]");
  }
  EXPECT_TRUE(listed) << declarations["image_perturbations"].dump();
  bool in_episode = false;   // and among the episode's parameters, where describe episode lists them
  for (const json& p : declarations["episode"]) in_episode |= p["path"] == std::string("episode.perturbation.image.") + kField;
  EXPECT_TRUE(in_episode);
  EXPECT_NE(RegistryOverview().find("test_vignette (optics)"), std::string::npos) << RegistryOverview();
}

TEST(DeclaredPerturbationTest, ItsRangeIsCheckedWhereASpecGivesItAndIdealPerceptionRefusesIt) {
  const json base = {{"format", 1}, {"scenario", "free_camera"}, {"controllers", {{{"name", "point_ibvs"}, {"gains", {0.1}}}}}};
  json spec = base;
  spec["perturbation"] = {{{"image", {{kField, 0.5}}}}, {{"image", {{kField, 2}}}}};
  try {
    ParseSweepSpec(spec, "test");
    FAIL() << "strength 2 was taken";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(std::string("$.perturbation[1].image.") + kField + ": 2 is out of range [0, 1]"),
              std::string::npos)
        << e.what();
  }
  json config = EpisodeConfigToJson(DefaultEpisodeConfig("free_camera", "point_ibvs"));
  config["episode"]["perception"] = "ideal";
  config["episode"]["perturbation"]["image"][kField] = 0.5;
  try {
    EpisodeConfigFromJson(config);
    FAIL() << "ideal perception took an image perturbation";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ideal perception renders no image to perturb"), std::string::npos) << e.what();
  }
}

TEST(DeclaredPerturbationTest, TheLoopAppliesItToEveryImageItRendersForTheLaw) {
  json j = EpisodeConfigToJson(DefaultEpisodeConfig("free_camera", "point_ibvs"));
  j["episode"]["max_cycles_per_phase"] = 5;
  EpisodeConfig config = EpisodeConfigFromJson(j);
  RenderOptions options;
  options.width = config.episode.width;
  options.height = config.episode.height;
  Renderer renderer(options);
  TestVignetteApplied() = 0;
  (void)RunEpisode(config, renderer);
  EXPECT_EQ(TestVignetteApplied(), 0);   // off by default
  j["episode"]["perturbation"]["image"][kField] = 0.3;
  const EpisodeRecord record = RunEpisode(EpisodeConfigFromJson(j), renderer);
  ASSERT_GE(record.trace.size(), 1u) << record.metrics.reason << ": " << record.metrics.reason_detail;
  // one mono camera: one perturbed image a cycle, never the desired one
  EXPECT_EQ(TestVignetteApplied(), static_cast<int>(record.trace.size()));
}

TEST(DeclaredPerturbationTest, ASweepCarriesItIntoRecordsIdsGroupKeysAndTheSummary) {
  const fs::path dir = fs::path(::testing::TempDir()) / "declared_perturbation";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const json spec = {{"format", 1},
                     {"name", "declared-perturbation"},
                     {"scenario", "free_camera"},
                     {"controllers", {{{"name", "point_ibvs"}, {"gains", {0.1}}}}},
                     {"perturbation", {json::object(), {{"image", {{kField, 0.4}}}}}},
                     {"episode", {{"max_cycles_per_phase", 3}}}};
  std::ofstream(dir / "spec.json") << spec.dump();
  SweepOptions options;
  options.spec = (dir / "spec.json").string();
  options.out_dir = (dir / "out").string();
  options.jobs = 1;
  options.quiet = true;
  RunSweep(options);
  std::ifstream in(dir / "out" / "summary.json");
  const json summary = json::parse(in);
  std::set<std::string> keys, ids;
  for (const json& g : summary["groups"]) keys.insert(g["key"].get<std::string>());
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys.count(std::string("point_ibvs gains=0.1 camera=mono calibration=exact perturbation[image.") + kField +
                       "=0.4]"),
            1u)
      << *keys.begin() << " | " << *keys.rbegin();
  for (const json& e : summary["episodes"]) ids.insert(e["id"].get<std::string>());
  EXPECT_EQ(ids.size(), 2u);
  // the field enters an episode's identity only where it is given: registering it left
  // every other episode's id as it was
  json j = EpisodeConfigToJson(DefaultEpisodeConfig("free_camera", "point_ibvs"));
  EXPECT_EQ(EpisodeIdentity(EpisodeConfigFromJson(j)).dump().find(kField), std::string::npos);
  j["episode"]["perturbation"]["image"][kField] = 0.4;
  EXPECT_NE(EpisodeIdentity(EpisodeConfigFromJson(j)).dump().find(kField), std::string::npos);
}

}  // namespace
}  // namespace servobench
