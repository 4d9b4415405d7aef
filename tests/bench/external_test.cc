// `--controller external`: examples/python_controller/blob2d.py (numpy) gives blob2d's
// twist within 1e-9 per component on every cycle of an ideal-perception episode, and
// projection_jacobian.py the head law's increment for the same measurement; a late,
// malformed, wrong-size or dead process ends its episode with reason controller_error and
// its last stderr line, and the sweep goes on; a spec's command runs only when allowed.

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/bench/cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Servobench;

fs::path Scratch(const std::string& name) { return servobench_test::ScratchDir("external_" + name); }

json Read(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

const std::string kEpisode = "--scenario pliers --gain 0.2 --perception ideal --start-rotation 20 --timeout 10";

TEST(ExternalTest, ThePythonBlob2dGivesTheBuiltInTwistOnEveryCycle) {
  const fs::path dir = Scratch("python");
  const std::string python = "/usr/bin/python3 " + std::string(SERVOBENCH_SOURCE_DIR) +
                             "/examples/python_controller/blob2d.py";
  ASSERT_EQ(Servobench("run --controller blob2d " + kEpisode + " --out " + (dir / "builtin.json").string()).exit_code, 0);
  const Result r = Servobench("run --controller external --command '" + python + "' " + kEpisode + " --out " +
                              (dir / "python.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json a = Read(dir / "builtin.json"), b = Read(dir / "python.json");
  EXPECT_EQ(b["metrics"]["reason"], "converged") << b["metrics"];
  EXPECT_EQ(b["config"]["controller"]["command"], python);
  ASSERT_EQ(a["trace"].size(), b["trace"].size());
  double worst = 0;
  for (size_t k = 0; k < a["trace"].size(); ++k) {
    for (int i = 0; i < 6; ++i) {
      worst = std::max(worst, std::abs(a["trace"][k]["twist_E"][i].get<double>() - b["trace"][k]["twist_E"][i].get<double>()));
    }
  }
  EXPECT_LT(worst, 1e-9) << "over " << a["trace"].size() << " cycles";
}

// The head's TCP-increment law in Python: on rendered images a 1e-12 difference in a
// command can move a pixel, so the runs are compared where their measurements are the same
TEST(ExternalTest, ThePythonProjectionJacobianGivesTheBuiltInIncrementForTheSameMeasurement) {
  const fs::path dir = Scratch("tcp");
  const std::string python = "/usr/bin/python3 " + std::string(SERVOBENCH_SOURCE_DIR) +
                             "/examples/python_controller/projection_jacobian.py";
  const std::string episode = "--scenario optical_axis --width 640 --height 480";
  ASSERT_EQ(Servobench("run --controller projection_jacobian " + episode + " --out " + (dir / "builtin.json").string())
                .exit_code, 0);
  const Result r = Servobench("run --controller external --command '" + python + "' " + episode + " --out " +
                              (dir / "python.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json a = Read(dir / "builtin.json"), b = Read(dir / "python.json");
  EXPECT_EQ(a["metrics"]["reason"], "converged");
  EXPECT_EQ(b["metrics"]["reason"], "converged") << b["metrics"];
  int same = 0;
  for (size_t k = 0; k < std::min(a["trace"].size(), b["trace"].size()); ++k) {
    const json &x = a["trace"][k], &y = b["trace"][k];
    if (x["image_features"] != y["image_features"] || x["phase"] != y["phase"]) break;
    ++same;
    for (size_t i = 0; i < x["tcp_step"].size(); ++i) {
      EXPECT_NEAR(x["tcp_step"][i].get<double>(), y["tcp_step"][i].get<double>(), 1e-9) << "cycle " << k;
    }
  }
  EXPECT_GE(same, 30) << "the runs part after " << same << " cycles";
}

TEST(ExternalTest, ABrokenProcessEndsItsEpisodeWithControllerError) {
  const fs::path dir = Scratch("broken");
  const std::string hello = R"(read h; echo '{"protocol": "servobench.controller/1"}'; )";
  for (const auto& [script, detail] : std::vector<std::pair<std::string, std::string>>{
           {hello + "read o; echo 'it hurts' >&2; exit 3", "exited with status 3 (its stderr: it hurts)"},
           {hello + "read o; echo 'not json'", "not JSON"},
           {hello + R"(read o; echo '{"twist_E": [1, 2]}')", "not {\"twist_E\": [6 numbers]}"},
           {hello + "read o; sleep 5", "no cycle reply within"},
           {R"(read h; echo '{"protocol": "other/9"}')", "the handshake answered"},
           {"exit 0", "exited with status 0"}}) {
    std::ofstream(dir / "law.sh") << script << "\n";
    const Result r = Servobench("run --controller external --command 'sh " + (dir / "law.sh").string() +
                                "' --param controller.timeout_s=0.5 " + kEpisode + " --out " +
                                (dir / "r.json").string());
    ASSERT_EQ(r.exit_code, 0) << script << ": " << r.err;
    const json m = Read(dir / "r.json")["metrics"];
    EXPECT_EQ(m["reason"], "controller_error") << script;
    EXPECT_NE(m["reason_detail"].get<std::string>().find(detail), std::string::npos) << script << ": " << m["reason_detail"];
  }
}

TEST(ExternalTest, ASpecsCommandRunsOnlyWhenAllowedAndTheSweepGoesOnPastAFailure) {
  const fs::path dir = Scratch("spec");
  std::ofstream(dir / "law.sh") << "exit 1\n";
  const std::string command = "sh " + (dir / "law.sh").string();
  std::ofstream(dir / "spec.json") << R"({"format": 1, "name": "external",
    "controllers": [{"name": "blob2d", "gains": [0.2]}, {"name": "external", "gains": [0.2], "command": ")" + command + R"("}],
    "calibration": ["exact"], "start": {"poses": [{"rotation_deg": 15}]},
    "episode": {"timeout_s": 10, "perception": "ideal"}})";
  const std::string sweep = "sweep " + (dir / "spec.json").string() + " --quiet --out ";
  const Result refused = Servobench(sweep + (dir / "no").string());
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("names the command '" + command + "'"), std::string::npos) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_FALSE(fs::exists(dir / "no"));
  ASSERT_EQ(Servobench(sweep + (dir / "yes").string() + " --command '" + command + "'").exit_code, 0);
  const json s = Read(dir / "yes" / "summary.json");
  ASSERT_EQ(s["episodes"].size(), 2u);
  EXPECT_EQ(s["episodes"][0]["reason"], "converged");
  EXPECT_EQ(s["episodes"][1]["reason"], "controller_error");
  EXPECT_EQ(Servobench(sweep + (dir / "all").string() + " --allow-commands").exit_code, 0);
}

}  // namespace
