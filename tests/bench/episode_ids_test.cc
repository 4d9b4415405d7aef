// Episode ids that survive growth: an id hashes the configuration's fields that differ
// from their defaults (EpisodeIdentity), so adding a field at its default leaves every id
// as it was, and the committed CI baselines keep pairing with a fresh sweep of their specs.

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "config/json_archive.h"
#include "harness/episode.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

TEST(EpisodeIdsTest, OnlyWhatDiffersFromItsDefaultEntersTheIdentity) {
  const json defaults = {{"gain", 0.1}, {"image", {{"blur", 0}, {"jpeg", 90}}}, {"mode", "a"}};
  const json given = {{"gain", 0.1}, {"image", {{"blur", 0}, {"jpeg", 30}}}, {"mode", "a"}, {"extra", 1}};
  EXPECT_EQ(NonDefaultMembers(given, defaults), json({{"image", {{"jpeg", 30}}}, {"extra", 1}}));
  // a field added to the configuration at its default: the identity is unchanged
  json grown = given, grown_defaults = defaults;
  grown["new_field"] = grown_defaults["new_field"] = {{"depth", 2}};
  EXPECT_EQ(NonDefaultMembers(grown, grown_defaults), NonDefaultMembers(given, defaults));
  // at another value it enters
  grown["new_field"]["depth"] = 3;
  EXPECT_EQ(NonDefaultMembers(grown, grown_defaults)["new_field"], json({{"depth", 3}}));
  EXPECT_EQ(NonDefaultMembers(defaults, defaults), json::object());
}

TEST(EpisodeIdsTest, AConfigurationAtItsDefaultsIsItsScenarioLawAndSeed) {
  for (const char* scenario : {"pliers", "free_camera", "peg_in_hole"}) {
    const EpisodeConfig c = DefaultEpisodeConfig(scenario, scenario == std::string("pliers") ? "blob2d" : "");
    const json identity = EpisodeIdentity(c);
    EXPECT_EQ(identity, json({{"scenario", scenario}, {"seed", c.seed}, {"controller", {{"name", c.controller.name}}}}))
        << identity.dump();
  }
  EpisodeConfig c = DefaultEpisodeConfig("pliers", "blob2d");
  c.scenario_params["start"]["rotation_deg"] = 30;
  c.episode.perturbation.pixel_noise_px = 0.5;
  const json identity = EpisodeIdentity(c);
  EXPECT_EQ(identity["scenario_params"], json({{"start", {{"rotation_deg", 30}}}}));
  EXPECT_EQ(identity["episode"], json({{"perturbation", {{"pixel_noise_px", 0.5}}}}));
}

// what the CI's compare pairs on: each committed baseline's episodes have the ids a fresh
// expansion of its spec gives (a change that enters every id fails here, and in CI's
// compare, until the baselines are re-recorded: bash scripts/update_baseline.sh)
TEST(EpisodeIdsTest, TheCommittedBaselinesPairWithAFreshExpansionOfTheirSpecs) {
  for (const char* baseline : {"baseline", "baseline_pauli"}) {
    const fs::path dir = fs::path(SERVOBENCH_SOURCE_DIR) / "results" / baseline;
    std::ifstream in(dir / "summary.json");
    const json summary = json::parse(in);
    std::set<std::string> committed, expanded;
    for (const json& e : summary["episodes"]) committed.insert(e["id"].get<std::string>());
    for (const SweepEpisode& e : LoadSweepSpec((dir / "spec.json").string(), CodeVersion()).episodes) {
      expanded.insert(e.id);
    }
    EXPECT_FALSE(committed.empty()) << baseline;
    EXPECT_EQ(committed, expanded) << baseline << ": re-record with bash scripts/update_baseline.sh";
  }
}

}  // namespace
}  // namespace servobench
