// Every gate compare applies can fail: each gated metric of the committed CI baselines,
// pushed just past its tolerance, is a regression (exit 1), and just inside it is not.

#include "bench/compare.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "harness/errors.h"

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

// the value compare reads for a metric of a group, or null
json* Value(json& group, const std::string& metric) {
  json* holder = &group;
  std::string key = metric;
  if (metric.rfind("task.", 0) == 0) {
    if (!group.contains("task")) return nullptr;
    holder = &group["task"];
    key = metric.substr(5);
  }
  if (!holder->contains(key)) return nullptr;
  json& v = (*holder)[key];
  if (v.is_number()) return &v;
  if (v.is_object() && v.contains("median") && v["median"].is_number()) return &v["median"];
  return nullptr;
}

TEST(CompareTest, EveryGatedMetricPushedPastItsToleranceIsARegression) {
  std::set<std::string> exercised;
  for (const char* baseline : {"baseline", "baseline_pauli"}) {
    const fs::path base_path = fs::path(SERVOBENCH_SOURCE_DIR) / "results" / baseline / "summary.json";
    const json base = Read(base_path);
    EXPECT_EQ(RunCompareCommand(base_path.string(), base_path.string(), ""), 0) << baseline;
    for (const Tolerance& t : DefaultTolerances()) {
      for (size_t g = 0; g < base["groups"].size(); ++g) {
        json pushed = base;
        json* v = Value(pushed["groups"][g], t.metric);
        if (!v) continue;
        const double b = v->get<double>();
        const double allowed = std::max(t.abs, t.rel * std::abs(b));
        const double worse = t.higher_is_better ? -1 : 1;
        *v = b + worse * (allowed * 1.01 + 1e-6);
        EXPECT_EQ(RunCompareCommand(base_path.string(), Write(pushed, "pushed.json"), ""), 1)
            << baseline << " group " << g << " " << t.metric;
        *v = b + worse * allowed * 0.99;
        EXPECT_EQ(RunCompareCommand(base_path.string(), Write(pushed, "inside.json"), ""), 0)
            << baseline << " group " << g << " " << t.metric;
        exercised.insert(t.metric);
      }
    }
  }
  // no gate that the CI baselines never exercise
  for (const Tolerance& t : DefaultTolerances()) EXPECT_TRUE(exercised.count(t.metric)) << t.metric;
}

TEST(CompareTest, SummariesOfDifferentSpecsAreRefusedUnlessAllowed) {
  const fs::path base_path = fs::path(SERVOBENCH_SOURCE_DIR) / "results" / "baseline" / "summary.json";
  json other = Read(base_path);
  other["metadata"]["spec"]["repetitions"] = 5;
  const std::string path = Write(other, "other_spec.json");
  try {
    RunCompareCommand(base_path.string(), path, "");
    FAIL() << "another spec was compared";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("repetitions: 2 -> 5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(RunCompareCommand(base_path.string(), path, "", true), 0);
}

}  // namespace
}  // namespace servobench
