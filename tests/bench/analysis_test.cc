// The analysis a researcher asks of a sweep: what a gain change did (compare --pair), the
// table a sweep ends with, pooled rows, and refusals that name a differing field whole.
// The numbers are checked against the summaries' own episodes, recomputed here.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/statistics.h"
#include "tests/bench/cli.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::ScratchDir;
using servobench_test::Servobench;

// point IBVS from six sampled starts of the free camera, ideal perception (fast)
std::string Spec(const std::string& gains) {
  return R"({"format": 1, "name": "gains", "scenario": "free_camera",
             "controllers": [{"name": "point_ibvs", "gains": )" + gains + R"(}],
             "start": {"sampled": {"count": 6, "rotation_spread_deg": 20}},
             "episode": {"timeout_s": 12, "perception": "ideal"}})";
}

fs::path Sweep(const fs::path& dir, const std::string& name, const std::string& gains, std::string* out = nullptr) {
  std::ofstream(dir / (name + ".json")) << Spec(gains);
  const auto r = Servobench("sweep " + (dir / (name + ".json")).string() + " --out " + (dir / name).string() +
                            " -j 2 --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (out) *out = r.out;
  return dir / name / "summary.json";
}

json Read(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// a group's episodes in the summary's order
std::vector<json> EpisodesOf(const json& summary, const std::string& gain) {
  std::vector<json> out;
  for (const json& e : summary["episodes"]) {
    if (e["group"].get<std::string>().find("gains=" + gain + " ") != std::string::npos) out.push_back(e);
  }
  return out;
}

TEST(AnalysisTest, PairingTwoGainsReportsEachPairedDifferenceWithItsTest) {
  const fs::path dir = ScratchDir("pair_gains");
  const fs::path both = Sweep(dir, "both", "[0.1, 0.3]");
  const json summary = Read(both);
  const std::vector<json> slow = EpisodesOf(summary, "0.1"), fast = EpisodesOf(summary, "0.3");
  ASSERT_EQ(slow.size(), 6u);
  ASSERT_EQ(fast.size(), 6u);
  // the same six starts, paired by order: the differences recomputed here
  std::vector<double> differences;
  int faster = 0, slower = 0;
  for (size_t i = 0; i < 6; ++i) {
    if (!slow[i]["converged"].get<bool>() || !fast[i]["converged"].get<bool>()) continue;
    const double d = fast[i]["metrics"]["time_to_converge_s"].get<double>() -
                     slow[i]["metrics"]["time_to_converge_s"].get<double>();
    differences.push_back(d);
    faster += d < 0, slower += d > 0;
  }
  ASSERT_GE(differences.size(), 4u);
  const auto r = Servobench("compare " + both.string() + " " + both.string() + " --pair gains=0.1:gains=0.3");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("1 pairs of groups"), std::string::npos) << r.out;
  const std::smatch m = [&] {
    std::smatch found;
    std::regex_search(r.out, found, std::regex("time_to_converge_s +median difference ([-+0-9.e]+) .*sign test p = "
                                               "([0-9.e-]+) \\((\\d+) pairs"));
    return found;
  }();
  ASSERT_EQ(m.size(), 4u) << r.out;
  EXPECT_NEAR(std::stod(m[1]), Quantile(differences, 0.5), 1e-3 * std::abs(Quantile(differences, 0.5)) + 1e-9);
  EXPECT_EQ(std::stoi(m[3]), static_cast<int>(differences.size()));
  // the sign test's exact p-value: 2 · P(X ≤ min) for X ~ Binomial(n, 1/2)
  const int n = faster + slower, low = std::min(faster, slower);
  double tail = 0;
  for (int i = 0; i <= low; ++i) tail += std::tgamma(n + 1) / std::tgamma(i + 1) / std::tgamma(n - i + 1);
  EXPECT_NEAR(std::stod(m[2]), std::min(1.0, 2 * tail / std::pow(2.0, n)), 1e-3);
  EXPECT_NE(r.out.find("McNemar p = "), std::string::npos);
}

// the issue's case: base gain 0.1 in one folder, new gain 0.2 in another
TEST(AnalysisTest, TwoFoldersOfOtherGainsPairUpByTheChangedField) {
  const fs::path dir = ScratchDir("pair_folders");
  const fs::path base = Sweep(dir, "base", "[0.1]"), now = Sweep(dir, "new", "[0.2]");
  const auto refused = Servobench("compare " + base.string() + " " + now.string());
  EXPECT_EQ(refused.exit_code, 2);
  // the differing field named whole, never cut
  EXPECT_NE(refused.err.find(R"([{"gains":[0.1],"name":"point_ibvs"}] -> [{"gains":[0.2],"name":"point_ibvs"}])"),
            std::string::npos)
      << refused.err;
  const auto paired = Servobench("compare " + base.string() + " " + now.string() + " --pair gains");
  ASSERT_EQ(paired.exit_code, 0) << paired.err;
  EXPECT_NE(paired.out.find("gains=[0.1,0.1,0.1,0.1,0.1,0.1] -> gains=[0.2,0.2,0.2,0.2,0.2,0.2]"), std::string::npos)
      << paired.out;
  EXPECT_EQ(paired.out.find("REGRESSION"), std::string::npos);
  EXPECT_EQ(Servobench("compare " + base.string() + " " + now.string() + " --pair nowhere").exit_code, 2);
  EXPECT_EQ(Servobench("compare " + base.string() + " " + now.string() + " --pair gains=0.1:gain=0.2").exit_code, 2);
  EXPECT_EQ(Servobench("compare " + base.string() + " " + now.string() + " --pair gains=0.5:gains=0.2").exit_code, 2);
}

TEST(AnalysisTest, ASweepEndsWithItsTableAndSummaryPoolsRows) {
  const fs::path dir = ScratchDir("table");
  std::string out;
  const fs::path summary_path = Sweep(dir, "both", "[0.1, 0.3]", &out);
  const json summary = Read(summary_path);
  for (const json& g : summary["groups"]) {
    const int k = g["converged"], n = g["recorded"];
    const auto [lo, hi] = WilsonInterval(k, n);
    char numbers[64];
    std::snprintf(numbers, sizeof(numbers), "%d/%-4d  %.2f [%.2f, %.2f]", k, n, double(k) / n, lo, hi);
    const size_t row = out.find(g["key"].get<std::string>());
    ASSERT_NE(row, std::string::npos) << out;
    EXPECT_NE(out.find(numbers, row), std::string::npos) << numbers << "\n" << out;
  }
  EXPECT_NE(out.find("medians over converged episodes: camera_path_max_deviation"), std::string::npos) << out;
  // pooled over the gains: one row of all twelve episodes
  const auto pooled = Servobench("summary " + (dir / "both").string() + " --pool gains");
  ASSERT_EQ(pooled.exit_code, 0) << pooled.err;
  int k = 0;
  for (const json& g : summary["groups"]) k += g["converged"].get<int>();
  EXPECT_NE(pooled.out.find("point_ibvs (pooled over gains)"), std::string::npos) << pooled.out;
  EXPECT_NE(pooled.out.find(std::to_string(k) + "/12"), std::string::npos) << pooled.out;
  const auto unknown = Servobench("summary " + (dir / "both").string() + " --pool nowhere");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("no group has a field 'nowhere' (fields: law, parameters."), std::string::npos)
      << unknown.err;
}

// the set-up checks pass for point IBVS and fail for a law that always drives along x
TEST(AnalysisTest, CheckPassesARestoringLawAndFailsOneThatIsNot) {
  const auto good = Servobench("check --controller point_ibvs --ideal");
  ASSERT_EQ(good.exit_code, 0) << good.err << good.out;
  EXPECT_NE(good.out.find("check: 8 of 8 pass"), std::string::npos) << good.out;
  const fs::path dir = ScratchDir("check");
  std::ofstream(dir / "along_x.py") << "import json, sys\n"
                                        "hello = json.loads(sys.stdin.readline())\n"
                                        "print(json.dumps({'protocol': hello['protocol']}), flush=True)\n"
                                        "for line in sys.stdin:\n"
                                        "    print(json.dumps({'twist_E': [0.05, 0, 0, 0, 0, 0]}), flush=True)\n";
  const std::string law = R"('{"name": "external", "protocol": 2, "command": "/usr/bin/python3 )" +
                          (dir / "along_x.py").string() + R"("}')";
  const auto bad = Servobench("check --ideal --allow-commands --controller " + law);
  EXPECT_EQ(bad.exit_code, 1) << bad.err << bad.out;
  for (const char* line : {"zero twist at the goal         FAIL", "holds at the goal              FAIL",
                           "restores an offset along x     pass", "restores an offset along y     FAIL",
                           "restores a turn about z        FAIL"}) {
    EXPECT_NE(bad.out.find(line), std::string::npos) << line << "\n" << bad.out;
  }
  // its command runs only where allowed; a TCP scenario is refused
  EXPECT_EQ(Servobench("check --ideal --controller " + law).exit_code, 2);
  EXPECT_EQ(Servobench("check --controller projection_jacobian --scenario peg_in_hole").exit_code, 2);
  EXPECT_EQ(Servobench("check --controller nowhere").exit_code, 2);
}

}  // namespace
}  // namespace servobench
