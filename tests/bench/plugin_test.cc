// `--plugin`: a plug-in's law runs like a built-in one and is named in every record; a
// spec that names a plug-in runs it only when the command line allows it; a missing
// file, a library without the entry point, another ABI and a name clash are one line
// and exit 2, with nothing written.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness/plugin.h"
#include "tests/bench/cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Servobench;

std::string Plugin(const std::string& kind) {
  return fs::canonical(fs::path(SERVOBENCH_TEST_PLUGIN_DIR) / ("libtest_plugin_" + kind + ".so")).string();
}

fs::path Scratch(const std::string& name) { return servobench_test::ScratchDir("plugin_" + name); }

std::string Spec(const std::string& law, const std::string& plugins = "") {
  return R"({"format": 1, "name": "plugin", "controllers": [{"name": ")" + law +
         R"(", "gains": [0.2]}], "calibration": ["exact"], "start": {"poses": [{"rotation_deg": 15}]},
             "episode": {"timeout_s": 10, "perception": "ideal"})" + plugins + "}";
}

json OnlyRecord(const fs::path& dir) {
  const fs::path path = fs::directory_iterator(dir / "episodes")->path();
  std::ifstream in(path);
  return json::parse(in);
}

TEST(PluginTest, APluginsLawRunsLikeTheBuiltInOneAndIsNamedInItsRecords) {
  const fs::path dir = Scratch("good");
  std::ofstream(dir / "plugin.json") << Spec("test_plugin_blob2d");
  std::ofstream(dir / "builtin.json") << Spec("blob2d");
  const Result r = Servobench("sweep " + (dir / "plugin.json").string() + " --out " + (dir / "p").string() +
                              " --quiet --plugin " + Plugin("good"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(Servobench("sweep " + (dir / "builtin.json").string() + " --out " + (dir / "b").string() + " --quiet")
                .exit_code, 0);
  const json p = OnlyRecord(dir / "p"), b = OnlyRecord(dir / "b");
  EXPECT_EQ(p["config"]["controller"]["name"], "test_plugin_blob2d");
  EXPECT_EQ(p["metrics"], b["metrics"]);   // the same law under another name
  ASSERT_EQ(p["metadata"]["plugins"].size(), 1u);
  EXPECT_EQ(p["metadata"]["plugins"][0]["path"], Plugin("good"));
  EXPECT_EQ(p["metadata"]["plugins"][0]["hash"].get<std::string>().size(), 16u);
  EXPECT_FALSE(b["metadata"].contains("plugins"));
  // and in the summary like any other law
  std::ifstream in(dir / "p" / "summary.json");
  const json with_plugin = json::parse(in);
  EXPECT_EQ(with_plugin["groups"][0]["controller"], "test_plugin_blob2d");
  // a collaborator without the plug-in summarises the records all the same, from the
  // groups the records say they are in
  const Result without = Servobench("summary " + (dir / "p").string());
  ASSERT_EQ(without.exit_code, 0) << without.err;
  EXPECT_NE(without.err.find("unknown controller 'test_plugin_blob2d'"), std::string::npos) << without.err;
  std::ifstream again(dir / "p" / "summary.json");
  const json rebuilt = json::parse(again);
  EXPECT_TRUE(rebuilt["metadata"]["from_records"].get<bool>());
  ASSERT_EQ(rebuilt["groups"].size(), with_plugin["groups"].size());
  for (const char* field : {"key", "controller", "converged", "recorded", "success_rate", "final_position_error_mm"}) {
    EXPECT_EQ(rebuilt["groups"][0][field], with_plugin["groups"][0][field]) << field;
  }
  EXPECT_EQ(rebuilt["episodes"], with_plugin["episodes"]);
}

TEST(PluginTest, ASpecsPluginRunsOnlyWhenTheCommandLineAllowsIt) {
  const fs::path dir = Scratch("spec");
  std::ofstream(dir / "spec.json") << Spec("test_plugin_blob2d", R"(, "plugins": [")" + Plugin("good") + R"("])");
  const Result refused = Servobench("sweep " + (dir / "spec.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("names the plug-in '" + Plugin("good") + "'"), std::string::npos) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_EQ(Servobench("sweep " + (dir / "spec.json").string() + " --out " + (dir / "a").string() +
                       " --quiet --allow-plugins").exit_code, 0);
  EXPECT_EQ(Servobench("sweep " + (dir / "spec.json").string() + " --out " + (dir / "b").string() +
                       " --quiet --plugin " + Plugin("good")).exit_code, 0);
  // the folder's spec names it too: summarising it is allowed the same way
  EXPECT_EQ(Servobench("summary " + (dir / "a").string()).exit_code, 2);
  EXPECT_EQ(Servobench("summary " + (dir / "a").string() + " --allow-plugins").exit_code, 0);
}

TEST(PluginTest, BrokenPluginsAreOneLineAndExitTwo) {
  const fs::path dir = Scratch("broken");
  std::ofstream(dir / "spec.json") << Spec("blob2d");
  const std::string sweep = "sweep " + (dir / "spec.json").string() + " --out " + (dir / "out").string();
  for (const auto& [plugin, message] : std::vector<std::pair<std::string, std::string>>{
           {(dir / "missing.so").string(), "no such file"},
           {(dir / "spec.json").string(), "plugin '"},   // not a shared library: dlopen's own words
           {Plugin("not_a_plugin"), "not a servobench plug-in"},
           {Plugin("wrong_abi"), std::string("was built for plug-in ABI 1001, this servobench has ABI ") + std::to_string(servobench::kPluginAbiVersion)},
           {Plugin("clash"), "registered twice"},
           // a law's flag under a name the episode's flags have: refused, not silently lost
           {Plugin("flag_clash"), "the flag --rate of test_plugin_flag_clash is taken: it already means"}}) {
    const Result r = Servobench(sweep + " --plugin " + plugin);
    EXPECT_EQ(r.exit_code, 2) << plugin << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << plugin << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << plugin;
  }
}

}  // namespace
