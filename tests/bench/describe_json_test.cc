// servobench describe --json: every declaration as data (bench/describe_command.h), a
// plug-in's law among them, what scripts read instead of naming scenarios, laws, metrics.

#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/bench/cli.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Shell;

std::set<std::string> Names(const json& entries) {
  std::set<std::string> names;
  for (const json& e : entries) names.insert(e["name"].get<std::string>());
  return names;
}

TEST(DescribeJsonTest, EveryDeclarationIsData) {
  const std::string plugin =
      fs::canonical(fs::path(SERVOBENCH_TEST_PLUGIN_DIR) / "libtest_plugin_good.so").string();
  const Result r = Shell(servobench_test::Executable() + " describe --json --plugin " + plugin);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json all = json::parse(r.out);
  const std::set<std::string> scenarios = Names(all["scenarios"]), laws = Names(all["laws"]);
  for (const char* s : {"pliers", "free_camera", "dots", "poster", "clutter", "optical_axis", "inspection", "peg_in_hole"}) {
    EXPECT_TRUE(scenarios.count(s)) << s;
  }
  for (const char* l : {"blob2d", "point_ibvs", "projection_jacobian", "test_plugin_blob2d"}) EXPECT_TRUE(laws.count(l)) << l;
  for (const json& s : all["scenarios"]) {
    EXPECT_TRUE(s["command"] == "twist" || s["command"] == "tcp_increment") << s["name"];
    EXPECT_FALSE(s["parameters"].empty()) << s["name"];
    for (const json& m : s["metrics"]) EXPECT_EQ(m["name"].get<std::string>().rfind("task.", 0), 0u) << m;
  }
  // a gated metric with its tolerances, and a scenario's own among the declared ones
  std::set<std::string> metrics;
  for (const json& m : all["metrics"]) {
    metrics.insert(m["name"].get<std::string>());
    if (m["name"] == "final_position_error_mm") {
      EXPECT_TRUE(m["gated"].get<bool>());
      EXPECT_EQ(m["better"], "lower");
      EXPECT_GT(m["abs"].get<double>(), 0);
    }
  }
  EXPECT_TRUE(metrics.count("final_position_error_mm"));
  EXPECT_TRUE(metrics.count("task.lateral_misalignment_mm"));
  // every scenario's headline metrics are declared ones; none declared: its own task metrics
  for (const json& s : all["scenarios"]) {
    EXPECT_FALSE(s["headline_metrics"].empty()) << s["name"];
    for (const json& m : s["headline_metrics"]) EXPECT_TRUE(metrics.count(m.get<std::string>())) << s["name"] << " " << m;
    if (s["name"] == "free_camera") EXPECT_EQ(s["headline_metrics"][0], "max_camera_retreat_m");
  }
  for (const json& l : all["laws"]) {
    if (l["name"] == "photometric") EXPECT_TRUE(l["needs"]["images"].get<bool>());
  }
  EXPECT_FALSE(all["episode"].empty());

  const Result one = Shell(servobench_test::Executable() + " describe pliers --json");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const json pliers = json::parse(one.out);
  ASSERT_EQ(pliers.size(), 1u);
  EXPECT_EQ(pliers[0]["name"], "pliers");
  const Result unknown = Shell(servobench_test::Executable() + " describe no_such_thing --json");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(unknown.out, "");
}

// the text form: a scenario without metrics of its own says so, rather than an empty heading
TEST(DescribeJsonTest, AScenarioWithoutMetricsOfItsOwnSaysSo) {
  const Result r = Shell(servobench_test::Executable() + " describe pliers");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("its own metrics (metrics.task"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no metrics of its own"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace servobench
