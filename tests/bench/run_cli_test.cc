// `servobench run` and `servobench figures` end to end.

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {
namespace fs = std::filesystem;

struct Result {
  int exit_code;
  std::string stderr_text, stdout_text;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

Result RunServobench(const std::string& args) {
  const std::string stem = ::testing::TempDir() + "/run_" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string command = std::string(SERVOBENCH_EXECUTABLE) + " " + args + " 2>" + stem +
                              ".err >" + stem + ".out";
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(stem + ".err"), Slurp(stem + ".out")};
}

TEST(RunCliTest, WritesARecordWithMetadataMetricsTraceAndAVideo) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_ok";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Result r = RunServobench("run --scenario pliers --controller blob2d --gain 0.1 "
                                 "--calibration exact --start-rotation 10 --timeout 1 --out " +
                                 (dir / "run.json").string() + " --video " + (dir / "run.avi").string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("pliers blob2d"), std::string::npos);
  std::ifstream in(dir / "run.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["schema"], "servobench.run/2");
  EXPECT_EQ(j["config"]["controller"]["name"], "blob2d");
  EXPECT_EQ(j["config"]["scenario_params"]["calibration"], "exact");
  // the start as drawn and the believed calibration: what a replay rebuilds
  EXPECT_EQ(j["start"]["p_WE"].size(), 3u);
  EXPECT_TRUE(j["calibration"].contains("believed"));
  EXPECT_FALSE(j["metadata"]["git_commit"].get<std::string>().empty());
  EXPECT_FALSE(j["metadata"]["gl"]["renderer"].get<std::string>().empty());
  EXPECT_TRUE(j["metrics"].contains("final_position_error_mm"));
  EXPECT_GT(j["trace"].size(), 10u);
  EXPECT_EQ(j["trace"][0]["image_features"].size(), 12u);
  EXPECT_GT(fs::file_size(dir / "run.avi"), 1000u);

  // figures from that record
  const std::string figures = "figures " + (dir / "run.json").string() + " --out " + (dir / "figs").string();
  const Result f = RunServobench(figures);
  ASSERT_EQ(f.exit_code, 0) << f.stderr_text;
  EXPECT_GT(fs::file_size(dir / "figs" / "run.png"), 10000u);

  // the figure is the one the record's scenario declares, never chosen by its name: the
  // record says what it is drawn as and what its features are made of
  EXPECT_EQ(j["figures"], nlohmann::json::array({"oriented_blobs"}));
  EXPECT_EQ(j["observed"]["cameras"], 2);
  EXPECT_EQ(j["observed"]["points"], 2);
  // and its features' units, component by component (u, v in px, θ in deg per blob)
  const nlohmann::json units = j["features"]["servo"]["units"];
  ASSERT_EQ(units.size(), 12u) << j["features"].dump();
  EXPECT_EQ(units[0], "px");
  EXPECT_EQ(units[1], "px");
  EXPECT_EQ(units[2], "deg");
  EXPECT_EQ(j["headline_metrics"][0], "image_straightness");
  nlohmann::json undeclared = j;   // a scenario that declares none: the generic figure
  undeclared.erase("figures");
  std::ofstream(dir / "undeclared.json") << undeclared.dump();
  nlohmann::json unknown = j;      // a kind the script does not draw: refused by name
  unknown["figures"] = {"sky_map"};
  std::ofstream(dir / "unknown.json") << unknown.dump();
  const Result g = RunServobench("figures " + (dir / "undeclared.json").string() + " --out " + (dir / "figs").string());
  ASSERT_EQ(g.exit_code, 0) << g.stderr_text;
  EXPECT_NE(g.stdout_text.find("undeclared.png"), std::string::npos) << g.stdout_text;
  EXPECT_GT(fs::file_size(dir / "figs" / "undeclared.png"), 10000u);
  const Result u = RunServobench("figures " + (dir / "unknown.json").string() + " --out " + (dir / "figs").string());
  EXPECT_EQ(u.exit_code, 2);
  EXPECT_NE(u.stderr_text.find("a figure 'sky_map' this script does not draw"), std::string::npos) << u.stderr_text;
}

TEST(RunCliTest, BadInputIsAUsageErrorAndWritesNothing) {
  const fs::path out = fs::path(::testing::TempDir()) / "run_bad.json";
  fs::remove(out);
  for (const std::string args : {"--controller pid", "--controller blob2d --gain 5",
                                 "--controller blob2d --gains 0.1,0.1", "--controller blob2d --calibration sloppy",
                                 "--controller blob2d --interaction median", "--controller blob2d --video x.mp4",
                                 "--controller blob2d --param scenario_params.start.spin=3",
                                 "--controller blob2d --param controller.angle_unit=grad",
                                 "--controller blob2d --param nonsense", "--scenario juggling",
                                 "--scenario optical_axis --perception ideal"}) {
    const Result r = RunServobench("run " + args + " --timeout 1 --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.stderr_text;
    EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

TEST(RunCliTest, ParamsReachTheRecordAndAnUnwritableOutIsRefusedBeforeSimulating) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_param";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Result r = RunServobench("run --controller blob2d --perception ideal --param controller.angle_unit=rad "
                                 "--param scenario_params.start.rotation_deg=5 --param episode.timeout_s=0.5 --out " +
                                 (dir / "run.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  std::ifstream in(dir / "run.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["config"]["controller"]["angle_unit"], "rad");
  EXPECT_EQ(j["config"]["scenario_params"]["start"]["rotation_deg"], 5);
  EXPECT_EQ(j["config"]["episode"]["timeout_s"], 0.5);
  // an --out that cannot be written: exit 3 at once (a 3-minute episode is not run first)
  const Result bad = RunServobench("run --controller blob3d --out /nonexistent/dir/run.json");
  EXPECT_EQ(bad.exit_code, 3) << bad.stderr_text;
  EXPECT_NE(bad.stderr_text.find("/nonexistent/dir"), std::string::npos) << bad.stderr_text;
}

// the free camera's flags and the perturbation flags reach the record; bad ones are one
// line, exit 2, nothing written
TEST(RunCliTest, PosesTasksAndPerturbationsFromTheCommandLine) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_dots";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Result r = RunServobench(
      "run --scenario free_camera --controller pbvs --perception ideal --goal-pose 0 0 0.45 0 0 10 "
      "--canonical optical_axis_rotation=40 --pixel-noise 0.3 --angle-step 1 --latency 2 --dropout 0.1 "
      "--on-dropout stop --out " + (dir / "run.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  std::ifstream in(dir / "run.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json& p = j["config"]["scenario_params"];
  EXPECT_EQ(p["goal"]["t_m"], nlohmann::json({0, 0, 0.45}));
  EXPECT_EQ(p["goal"]["thetau_deg"], nlohmann::json({0, 0, 10}));
  EXPECT_EQ(p["canonical"]["task"], "optical_axis_rotation");
  const nlohmann::json& q = j["config"]["episode"]["perturbation"];
  EXPECT_EQ(q["pixel_noise_px"], 0.3);
  EXPECT_EQ(q["angle_step_deg"], 1);
  EXPECT_EQ(q["latency_cycles"], 2);
  EXPECT_EQ(q["dropout"], 0.1);
  EXPECT_EQ(q["on_dropout"], "stop");
  EXPECT_TRUE(j["metrics"].contains("max_camera_retreat_m"));
  EXPECT_TRUE(j["metrics"].contains("dropped_frames"));
  for (const std::string bad : {"--canonical spiral", "--canonical general=x", "--goal-pose 0 0 1", "--dropout 1",
                                "--on-dropout skip", "--camera fisheye", "--latency -3",
                                "--pixel-noise nan", "--angle-step 0.001"}) {
    const fs::path out = dir / "bad.json";
    const Result b = RunServobench("run --scenario free_camera --perception ideal " + bad + " --out " + out.string());
    EXPECT_EQ(b.exit_code, 2) << bad << ": " << b.stderr_text;
    EXPECT_EQ(std::count(b.stderr_text.begin(), b.stderr_text.end(), '\n'), 1) << bad << ": " << b.stderr_text;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  const Result tight = RunServobench("run --scenario peg_in_hole --hole-clearance 3 --out " + (dir / "peg.json").string());
  EXPECT_EQ(tight.exit_code, 2) << tight.stderr_text;
  EXPECT_NE(tight.stderr_text.find("hole_clearance_mm"), std::string::npos) << tight.stderr_text;
}

TEST(RunCliTest, StageBenchmarksRun) {
  const Result r = RunServobench("bench '--benchmark_filter=ControlLaw|PhysicsStep' --benchmark_min_time=0.01");
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("BM_ControlLaw/2"), std::string::npos) << r.stdout_text;
  EXPECT_EQ(RunServobench("bench --benchmark_no_such_flag").exit_code, 2);
}

TEST(RunCliTest, FiguresRefuseWhatIsNotARunRecordWithOneLineAndLeaveNothing) {
  const fs::path bad = fs::path(::testing::TempDir()) / "not_a_run.json";
  std::ofstream(bad) << "{\"hello\": 1}";
  const fs::path out = fs::path(::testing::TempDir()) / "figs_bad";
  fs::remove_all(out);
  const Result r = RunServobench("figures " + bad.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.stderr_text.find("not a servobench.run/2 record"), std::string::npos) << r.stderr_text;
  EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out));
  // a folder that is no sweep: one line, exit 2, no output folder
  const fs::path empty = fs::path(::testing::TempDir()) / "figs_empty_dir";
  fs::create_directories(empty);
  const Result d = RunServobench("figures " + empty.string() + " --out " + out.string());
  EXPECT_EQ(d.exit_code, 2) << d.stderr_text;
  EXPECT_NE(d.stderr_text.find("a folder without a summary.json"), std::string::npos) << d.stderr_text;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

// `servobench bench`'s scenario cycles: each a whole rendered episode through the loop,
// its stages within its cycle and its renders' MuJoCo part within its render time (no
// timing thresholds: identities of the counters it reports)
TEST(RunCliTest, BenchReportsAScenarioCycleAgainstItsRawRenders) {
  const Result r = RunServobench("bench --benchmark_filter=ScenarioCycle/2 --benchmark_format=json");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const nlohmann::json out = nlohmann::json::parse(r.stdout_text);
  ASSERT_EQ(out["benchmarks"].size(), 1u);
  const nlohmann::json& b = out["benchmarks"][0];
  EXPECT_NE(b["label"].get<std::string>().find("free_camera"), std::string::npos);
  EXPECT_NE(b["label"].get<std::string>().find("converged"), std::string::npos);
  const double cycle = b["cycle_ms"], raw = b["raw_render_ms"], render = b["render_ms"];
  const double stages = render + b["perception_ms"].get<double>() + b["control_ms"].get<double>() + b["physics_ms"].get<double>();
  EXPECT_GT(b["cycles"].get<double>(), 10);
  EXPECT_GT(raw, 0);
  EXPECT_LE(raw, render);
  EXPECT_LE(stages, cycle * (1 + 1e-9));
  EXPECT_NEAR(b["cycle_over_raw_render"].get<double>(), cycle / raw, 1e-9 * cycle / raw);
  EXPECT_NEAR(b["cycles_per_s"].get<double>(), 1e3 / cycle, 1e-6 * 1e3 / cycle);
}
