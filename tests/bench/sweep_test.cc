// `servobench sweep`, `summary` and `compare` end to end: determinism across worker counts
// and shards, resuming after SIGKILL, a crashing worker, refused specs, and regressions.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/bench/cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Servobench;

constexpr const char* kSpec = R"({
  "format": 1, "name": "test",
  "controllers": [{"name": "blob2d", "gains": [0.2, 0.3]}],
  "calibration": ["exact", {"preset": "coarse", "name": "coarse"}],
  "start": {"poses": [{"rotation_deg": 20}, {"rotation_deg": 10, "axis": [0, 0, 1]}]},
  "repetitions": 1,
  "episode": {"timeout_s": 3}
})";

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("sweep_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

fs::path WriteSpec(const fs::path& dir, const std::string& text) {
  const fs::path p = dir / "spec_in.json";
  std::ofstream(p) << text;
  return p;
}

// id → the deterministic part of each record (configuration and metrics)
std::map<std::string, json> Records(const fs::path& dir) {
  std::map<std::string, json> out;
  for (const auto& e : fs::directory_iterator(dir / "episodes")) {
    EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "left over: " << e.path();
    std::ifstream in(e.path());
    const json j = json::parse(in);   // throws on a corrupt file
    out[j["id"].get<std::string>()] = {{"config", j["config"]}, {"metrics", j["metrics"]}};
  }
  return out;
}

TEST(SweepTest, SameRecordsWithOneOrTwoWorkersAndShardsUnionToTheWhole) {
  const fs::path dir = Scratch("determinism");
  const fs::path spec = WriteSpec(dir, kSpec);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "j1").string() + " -j 1").exit_code, 0);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "j2").string() + " -j 2").exit_code, 0);
  const auto j1 = Records(dir / "j1"), j2 = Records(dir / "j2");
  EXPECT_EQ(j1.size(), 8u);
  EXPECT_EQ(j1, j2);

  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "shards").string() + " --shard " +
                         std::to_string(i) + "/3 -j 1").exit_code, 0);
  }
  EXPECT_EQ(Records(dir / "shards"), j1);
  ASSERT_EQ(Servobench("summary " + (dir / "shards").string()).exit_code, 0);
  std::ifstream a(dir / "shards" / "summary.json"), b(dir / "j1" / "summary.json");
  EXPECT_EQ(json::parse(a)["groups"], json::parse(b)["groups"]);
}

// kSpec with ten sampled starts (40 episodes): long enough that the kill lands mid-run
// however fast the episodes are (8 finished between two polls once the model was compiled
// once per worker)
constexpr const char* kLongSpec = R"({
  "format": 1, "name": "test-long",
  "controllers": [{"name": "blob2d", "gains": [0.2, 0.3]}],
  "calibration": ["exact", {"preset": "coarse", "name": "coarse"}],
  "start": {"sampled": {"count": 10}},
  "repetitions": 1,
  "episode": {"timeout_s": 3}
})";

TEST(SweepTest, ASweepKilledMidRunResumesWithEveryEpisodeRecordedOnce) {
  const fs::path dir = Scratch("kill");
  const fs::path spec = WriteSpec(dir, kLongSpec);
  const fs::path out = dir / "out";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setpgid(0, 0);   // its own process group: the kill takes the workers too
    execl(SERVOBENCH_EXECUTABLE, SERVOBENCH_EXECUTABLE, "sweep", spec.c_str(), "--out", out.c_str(),
          "-j", "2", "--quiet", static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  // wait for the first records, then SIGKILL the whole sweep mid-run
  for (int i = 0; i < 600; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    int n = 0;
    if (fs::exists(out / "episodes")) {
      for (const auto& e : fs::directory_iterator(out / "episodes")) n += e.path().extension() == ".json";
    }
    if (n >= 2) break;
  }
  kill(-pid, SIGKILL);
  int status;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep finished before it could be killed";
  const size_t before = Records(out).size();
  EXPECT_LT(before, 40u);

  const Result again = Servobench("sweep " + spec.string() + " --out " + out.string() + " -j 2");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto records = Records(out);
  EXPECT_EQ(records.size(), 40u);
  for (const auto& [id, r] : records) EXPECT_NE(r["metrics"]["reason"], "crashed") << id;
}

TEST(SweepTest, ACrashingWorkerCostsOneEpisodeNotTheSweep) {
  const fs::path dir = Scratch("crash");
  const fs::path spec = WriteSpec(dir, kSpec);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "a").string() + " -j 1").exit_code, 0);
  const std::string victim = Records(dir / "a").begin()->first;
  const Result r = Servobench("sweep " + spec.string() + " --out " + (dir / "b").string() + " -j 2",
                              "SERVOBENCH_TEST_CRASH_EPISODE=" + victim);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto records = Records(dir / "b");
  EXPECT_EQ(records.size(), 8u);
  for (const auto& [id, rec] : records) {
    EXPECT_EQ(rec["metrics"]["reason"] == "crashed", id == victim) << id;
  }
  EXPECT_NE(records.at(victim)["metrics"]["reason_detail"].get<std::string>().find("signal"), std::string::npos);
}

TEST(SweepTest, BadSpecsAreRefusedWithTheirJsonPathAndNothingIsWritten) {
  const fs::path dir = Scratch("bad");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"format": 1, "controlers": []})", "$.controlers: unknown key"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": "fast"}]})", "$.controllers[0].gains"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1]}], "calibration": []})", "$.calibration: empty list"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1]}], "episode": {"timeout_s": -1}})", "$.episode.timeout_s: -1 is out of range (0, 3600]"},
      {R"({"format": 1, "controllers": [{"name": "blob9d", "gains": [0.1]}]})", "unknown controller 'blob9d'"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [3]}]})", "$.controllers[0].gains[0]: $.controller.gains[0]: 3 is out of range (0, 2)"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1]}], "seeds": [1, "two"]})", "$.seeds[1]"},
      {R"({"format": 2, "controllers": []})", "$.format"},
      {R"({"format": 1, "controllers": [)", "not valid JSON"},
      // the head scenarios
      {R"({"format": 1, "scenario": "peg_in_hole", "controllers": [{"name": "projection_jacobian"}], "calibration": ["coarse"]})", "$.calibration: unknown key"},
      {R"({"format": 1, "scenario": "peg_in_hole", "controllers": [{"name": "newton"}]})", "$.controllers[0].name: unknown TCP servo law 'newton'"},
      {R"({"format": 1, "scenario": "peg_in_hole", "controllers": [{"name": "broyden"}], "peg": ["cuboid", "sphere"]})", "$.peg[1]: $.scenario_params.peg: unknown value 'sphere'"},
      {R"({"format": 1, "scenario": "optical_axis", "controllers": [{"name": "broyden", "servo_factor": [3]}]})", "$.controllers[0].servo_factor[0]: $.controller.servo_factor: 3 is out of range (0, 2]"},
      {R"({"format": 1, "scenario": "peg_in_hole", "controllers": [{"name": "broyden"}], "head": [{"zoom": 9}]})", "$.head[0]: $.scenario_params.head.zoom: 9 is out of range [0.5, 4]"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1]}], "peg": ["cuboid"]})", "$.peg: unknown key"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1]}], "start": {"poses": [{"rotation_deg": 10}, {"rotation_deg": "x"}]}})", "$.start.poses[1]: $.scenario_params.start.rotation_deg: expected a number"},
      {R"({"format": 1, "controllers": [{"name": "blob3d", "gains": [0.1], "angle_unit": "rad"}]})", "$.controllers[0].angle_unit: unknown key"},
      {R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.1], "angle_unit": ["deg", "grad"]}]})", "$.controllers[0].angle_unit[1]"},
  };
  for (const auto& [text, message] : cases) {
    const fs::path spec = WriteSpec(dir, text);
    const fs::path out = dir / "out";
    const Result r = Servobench("sweep " + spec.string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << text;
    EXPECT_NE(r.err.find(message), std::string::npos) << text << " → " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << text;
  }
  EXPECT_EQ(Servobench("sweep /nonexistent/spec.json --out " + (dir / "out").string()).exit_code, 3);
}

TEST(SweepTest, CompareFlagsAnInjectedRegressionAndPassesTheBaselineItself) {
  const fs::path dir = Scratch("compare");
  const fs::path spec = WriteSpec(dir, kSpec);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "s").string()).exit_code, 0);
  const fs::path base = dir / "s" / "summary.json";
  EXPECT_EQ(Servobench("compare " + base.string() + " " + base.string()).exit_code, 0);
  // the sweep's figures, also for groups where nothing converged (no iterations statistic)
  // given the sweep's folder, figures reads its summary
  const Result f = Servobench("figures " + (dir / "s").string() + " --out " + (dir / "figs").string());
  EXPECT_EQ(f.exit_code, 0) << f.err;
  EXPECT_TRUE(fs::exists(dir / "figs" / "success_rate.png"));
  EXPECT_TRUE(fs::exists(dir / "figs" / "convergence.png"));

  // paired: one episode that no longer converges, one whose final pose is far worse
  std::ifstream in(base);
  json worse = json::parse(in);
  ASSERT_GE(worse["episodes"].size(), 2u);
  for (json& e : worse["episodes"]) ASSERT_TRUE(e["converged"].get<bool>()) << e.dump();
  worse["episodes"][0]["converged"] = false;
  worse["episodes"][0]["reason"] = "diverged";
  for (json& g : worse["groups"]) {   // its group's count with it: compare refuses groups that disagree
    if (g["key"] == worse["episodes"][0]["group"]) g["converged"] = g["converged"].get<int>() - 1;
  }
  worse["episodes"][1]["metrics"]["final_position_error_mm"] = 50.0;
  std::ofstream(dir / "worse.json") << worse.dump();
  const Result r = Servobench("compare " + base.string() + " " + (dir / "worse.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("compare: 2 regressions"), std::string::npos) << r.out;

  // a looser tolerance forgives the pose error, not the success rate
  std::ofstream(dir / "tol.json") << R"({"final_position_error_mm": {"abs": 100}})";
  const Result t = Servobench("compare " + base.string() + " " + (dir / "worse.json").string() +
                              " --tolerances " + (dir / "tol.json").string());
  EXPECT_EQ(t.exit_code, 1);
  EXPECT_NE(t.out.find("compare: 1 regression"), std::string::npos) << t.out;
  std::ofstream(dir / "badtol.json") << R"({"speed": {"abs": 1}})";
  EXPECT_EQ(Servobench("compare " + base.string() + " " + base.string() + " --tolerances " +
                       (dir / "badtol.json").string()).exit_code, 2);
}

TEST(SweepTest, NoEglEndsTheSweepWithOneLineAndNoRecords) {
  const fs::path dir = Scratch("noegl");
  const fs::path spec = WriteSpec(dir, kSpec);
  const Result r = Servobench("sweep " + spec.string() + " --out " + (dir / "out").string() + " --quiet",
                              "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "
                              "__EGL_VENDOR_LIBRARY_DIRS=/nonexistent");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("EGL"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(SweepTest, TheDefaultSpecPrintsAsJson) {
  const Result r = Servobench("default-spec");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NO_THROW(json::parse(r.out));
}

// a sweep resumed onto records another build wrote refuses, naming both builds, unless
// told to reuse them; the summary lists every build it summarised
TEST(SweepTest, ResumingOntoAnotherBuildsRecordsIsRefused) {
  const fs::path dir = Scratch("builds");
  const fs::path spec = WriteSpec(dir, R"({
    "format": 1, "controllers": [{"name": "blob2d", "gains": [0.2]}], "calibration": ["exact"],
    "start": {"poses": [{"rotation_deg": 10}, {"rotation_deg": 20}]},
    "episode": {"timeout_s": 5, "perception": "ideal"}
  })");
  const std::string sweep = "sweep " + spec.string() + " --out " + (dir / "s").string() + " --quiet";
  ASSERT_EQ(Servobench(sweep).exit_code, 0);
  std::ifstream sin(dir / "s" / "summary.json");
  const json summary = json::parse(sin);
  ASSERT_EQ(summary["metadata"]["builds"].size(), 1u);
  const std::string this_build = summary["metadata"]["builds"].begin().key();
  // one record as if an older commit had written it
  const fs::path victim = fs::directory_iterator(dir / "s" / "episodes")->path();
  std::ifstream in(victim);
  json record = json::parse(in);
  in.close();
  record["metadata"]["build"]["id"] = "0123456789abcdef";
  std::ofstream(victim) << record.dump();
  const Result refused = Servobench(sweep);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("1 record of build 0123456789abcdef, this is build " + this_build), std::string::npos)
      << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  // told to, it keeps that record, and the summary names both builds
  ASSERT_EQ(Servobench(sweep + " --reuse-other-builds").exit_code, 0);
  std::ifstream again(dir / "s" / "summary.json");
  const json both = json::parse(again);
  EXPECT_EQ(both["metadata"]["builds"].size(), 2u);
  EXPECT_EQ(both["metadata"]["builds"]["0123456789abcdef"], 1);
  // --force reruns it under this build
  ASSERT_EQ(Servobench(sweep + " --force").exit_code, 0);
  std::ifstream forced(dir / "s" / "summary.json");
  EXPECT_EQ(json::parse(forced)["metadata"]["builds"].size(), 1u);
}

// any episode of a sweep can be rebuilt from its record alone: `run --from` gives the
// same metrics, for sampled starts and drawn calibration noise alike
TEST(SweepTest, EveryEpisodeReplaysExactlyFromItsRecord) {
  const fs::path dir = Scratch("replay");
  const fs::path spec = WriteSpec(dir, R"({
    "format": 1, "name": "replay",
    "controllers": [{"name": "blob2d", "gains": [0.2]}, {"name": "blob3d", "gains": [[0.1, 0.1, 0.1, 0.05, 0.05, 0.05]]}],
    "calibration": ["coarse"],
    "start": {"sampled": {"count": 2, "rotation_deg": 20}},
    "repetitions": 2,
    "episode": {"timeout_s": 10, "perception": "ideal"}
  })");
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "s").string() + " --quiet").exit_code, 0);
  const std::map<std::string, json> records = Records(dir / "s");
  ASSERT_EQ(records.size(), 8u);
  std::set<std::string> starts;
  for (const auto& e : fs::directory_iterator(dir / "s" / "episodes")) {
    std::ifstream in(e.path());
    const json record = json::parse(in);
    starts.insert(record["start"]["p_WE"].dump());
    const fs::path replay = dir / ("replay_" + e.path().filename().string());
    const Result r = Servobench("run --from " + e.path().string() + " --out " + replay.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::ifstream rin(replay);
    const json again = json::parse(rin);
    EXPECT_EQ(again["config"], record["config"]) << e.path();
    EXPECT_EQ(again["metrics"], record["metrics"]) << e.path();
    EXPECT_EQ(again["start"], record["start"]) << e.path();
    EXPECT_EQ(again["calibration"]["believed"], record["calibration"]["believed"]) << e.path();
  }
  EXPECT_EQ(starts.size(), 4u);   // two sampled starts x two seeds: four distinct starts
}

// the records of a sweep folder in either layout, read as `servobench summary` lists them
std::map<std::string, json> SummaryEpisodes(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  const json summary = json::parse(in);
  std::map<std::string, json> out;
  for (const json& e : summary["episodes"]) out[e["id"].get<std::string>()] = e;
  return out;
}

int Lines(const fs::path& p) {
  std::ifstream in(p);
  return static_cast<int>(std::count(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>(), '\n'));
}

TEST(SweepTest, JsonLinesLayoutEqualsFilesAndATornLastLineRunsAgain) {
  const fs::path dir = Scratch("jsonl");
  const fs::path spec = WriteSpec(dir, kSpec);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "files").string() + " --quiet").exit_code, 0);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "lines").string() + " --layout jsonl --quiet")
                .exit_code, 0);
  const fs::path file = dir / "lines" / "records" / "shard-0-of-1.jsonl";
  EXPECT_FALSE(fs::exists(dir / "lines" / "episodes"));
  ASSERT_EQ(Lines(file), 8);
  const auto whole = SummaryEpisodes(dir / "files");
  EXPECT_EQ(SummaryEpisodes(dir / "lines"), whole);

  // a task killed mid-write: the last line loses its end
  const auto size = fs::file_size(file);
  fs::resize_file(file, size - 200);
  ASSERT_EQ(Servobench("summary " + (dir / "lines").string()).exit_code, 0);
  EXPECT_EQ(SummaryEpisodes(dir / "lines").size(), 7u);   // the torn line is not a record
  const Result resume = Servobench("sweep " + spec.string() + " --out " + (dir / "lines").string() + " --layout jsonl");
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_NE(resume.err.find("sweep: 7/8 episodes"), std::string::npos) << resume.err;   // one episode ran
  EXPECT_EQ(Lines(file), 8);
  EXPECT_EQ(SummaryEpisodes(dir / "lines"), whole);
  // --force reruns every episode without leaving a second line for any
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "lines").string() + " --layout jsonl --force --quiet")
                .exit_code, 0);
  EXPECT_EQ(Lines(file), 8);
  EXPECT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "x").string() + " --layout csv").exit_code, 2);
}

TEST(SweepTest, MergeIsTheUnionOfShardsAndRefusesRecordsThatDisagree) {
  const fs::path dir = Scratch("merge");
  const fs::path spec = WriteSpec(dir, kSpec);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "a").string() + " --shard 0/2 --quiet").exit_code, 0);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "b").string() +
                       " --shard 1/2 --layout jsonl --quiet").exit_code, 0);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "whole").string() + " --quiet").exit_code, 0);
  // b twice: records of one episode that agree are kept once
  const Result merged = Servobench("merge " + (dir / "a").string() + " " + (dir / "b").string() + " " +
                                   (dir / "b").string() + " --out " + (dir / "m").string());
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_NE(merged.out.find("merged 8 records"), std::string::npos) << merged.out;
  EXPECT_EQ(SummaryEpisodes(dir / "m"), SummaryEpisodes(dir / "whole"));

  // one record of a changed, with another outcome: refused, and nothing is written
  fs::copy(dir / "a", dir / "c", fs::copy_options::recursive);
  const fs::path record = fs::directory_iterator(dir / "c" / "episodes")->path();
  std::ifstream in(record);
  json changed = json::parse(in);
  in.close();
  changed["metrics"]["iterations"] = changed["metrics"]["iterations"].get<int>() + 1;
  std::ofstream(record) << changed.dump();
  const Result refused = Servobench("merge " + (dir / "a").string() + " " + (dir / "c").string() + " --out " +
                                    (dir / "m2").string());
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("differ"), std::string::npos) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_FALSE(fs::exists(dir / "m2"));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u);
  // into a folder that holds something, or across specs
  EXPECT_EQ(Servobench("merge " + (dir / "a").string() + " --out " + (dir / "b").string()).exit_code, 2);
  fs::create_directories(dir / "other");
  std::ofstream(dir / "other" / "spec.json") << R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [0.5]}]})";
  EXPECT_EQ(Servobench("merge " + (dir / "a").string() + " " + (dir / "other").string() + " --out " +
                       (dir / "m3").string()).exit_code, 2);
}

// the dry run writes what it prints (tests/slurm/slurm_test.sh submits with the commands it
// prints); sbatch options and set-up lines go into both jobs, the tasks' time into the array's
TEST(SweepTest, SlurmDryRunWritesAndPrintsTheArrayAndTheSummaryJob) {
  const fs::path dir = Scratch("slurm_dry");
  const fs::path spec = WriteSpec(dir, kSpec);
  const Result r = Servobench("slurm " + spec.string() + " --out " + (dir / "out").string() +
                              " --tasks 3 --max-concurrent 2 --partition debug --time 10:00 --summary-time 0:05:00"
                              " --sbatch-arg=--account=lab --sbatch-arg=--mem=4G --setup 'module load mujoco' --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* line : {"#SBATCH --array=0,1,2%2", "#SBATCH --partition=debug", "#SBATCH --time=10:00",
                           "--shard \"${SLURM_ARRAY_TASK_ID}/3\" --layout jsonl --no-summary",
                           "--dependency=afterany", " summary '", "jid=$(sbatch --parsable "}) {
    EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
  }
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  ASSERT_TRUE(fs::exists(dir / "out" / "spec.json"));
  const std::string array = slurp(dir / "out" / "slurm" / "array.sbatch");
  const std::string summary = slurp(dir / "out" / "slurm" / "summary.sbatch");
  EXPECT_NE(r.out.find(array), std::string::npos);   // what it printed is what it wrote
  for (const std::string* job : {&array, &summary}) {
    for (const char* line : {"#SBATCH --account=lab\n", "#SBATCH --mem=4G\n", "\nmodule load mujoco\n"}) {
      EXPECT_NE(job->find(line), std::string::npos) << line << "\n" << *job;
    }
  }
  EXPECT_NE(array.find("#SBATCH --time=10:00\n"), std::string::npos);
  EXPECT_EQ(summary.find("#SBATCH --time=10:00"), std::string::npos) << summary;
  EXPECT_NE(summary.find("#SBATCH --time=0:05:00\n"), std::string::npos) << summary;
  EXPECT_FALSE(fs::exists(dir / "out" / "slurm" / "tasks"));   // nothing was submitted
  EXPECT_EQ(Servobench("slurm " + spec.string() + " --out " + (dir / "bad").string() +
                       " --sbatch-arg=account --dry-run").exit_code, 2);
  EXPECT_FALSE(fs::exists(dir / "bad"));
  EXPECT_EQ(Servobench("slurm " + spec.string() + " --out " + (dir / "out").string() + " --time '1 0' --dry-run")
                .exit_code, 2);
}

// What sbatch reads of a script: its #SBATCH directives up to the first line that is
// neither blank nor a comment (the first command); the rest is the shell's.
std::vector<std::string> SbatchDirectives(const std::string& script) {
  std::vector<std::string> directives;
  std::istringstream lines(script);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos) continue;
    if (line.compare(start, 7, "#SBATCH") == 0) {
      directives.push_back(line.substr(line.find_first_not_of(" \t", start + 7)));
    } else if (line[start] != '#') {
      break;
    }
  }
  return directives;
}

// sbatch stops reading directives at the first command: with a --setup line (the documented
// `module load X`), the array, its CPUs and every other directive still come before it, and
// the task's shard argument is its array index over the tasks
TEST(SweepTest, SlurmDirectivesComeBeforeTheSetupLines) {
  const fs::path dir = Scratch("slurm_setup");
  const Result r = Servobench("slurm " + WriteSpec(dir, kSpec).string() + " --out " + (dir / "out").string() +
                              " --tasks 4 --cpus-per-task 2 --time 1:00:00 --sbatch-arg=--mem=4G"
                              " --setup 'module load mujoco' --setup 'export OMP_NUM_THREADS=1' --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "out" / "slurm" / "array.sbatch");
  const std::string array((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<std::string> directives = SbatchDirectives(array);
  for (const char* d : {"--array=0,1,2,3", "--cpus-per-task=2", "--time=1:00:00", "--mem=4G", "--job-name=servobench-test"}) {
    EXPECT_NE(std::find(directives.begin(), directives.end(), d), directives.end()) << d << " unread by sbatch in\n"
                                                                                    << array;
  }
  // the shell's part: the set-up lines in order, then the task's own command
  const size_t setup = array.find("\nmodule load mujoco\nexport OMP_NUM_THREADS=1\n");
  ASSERT_NE(setup, std::string::npos) << array;
  EXPECT_EQ(array.find("#SBATCH", setup), std::string::npos) << array;
  const Result shard = servobench_test::Shell(
      "SLURM_ARRAY_TASK_ID=3; eval \"set -- $(grep '^exec ' " + (dir / "out" / "slurm" / "array.sbatch").string() +
      " | sed 's/^exec //')\"; while [ $# -gt 0 ]; do [ \"$1\" = --shard ] && echo \"$2\"; shift; done");
  EXPECT_EQ(shard.out, "3/4\n") << shard.err;
}

TEST(SweepTest, WorkersDefaultToTheCpusOfTheSlurmTask) {
  const fs::path dir = Scratch("slurm_cpus");
  // one worker per CPU given: a sweep of 8 episodes with 1 CPU starts one worker
  const Result one = Servobench("sweep " + WriteSpec(dir, kSpec).string() + " --out " + (dir / "one").string(),
                                "SLURM_CPUS_PER_TASK=1");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_NE(one.err.find("sweep: 8 episodes to run in 1 worker\n"), std::string::npos) << one.err;
  const Result three = Servobench("sweep " + WriteSpec(dir, kSpec).string() + " --out " + (dir / "three").string(),
                                  "SLURM_CPUS_PER_TASK=3");
  EXPECT_NE(three.err.find("in 3 workers"), std::string::npos) << three.err;
}

TEST(SweepTest, ForceWithoutEglKeepsTheRecordsItWouldHaveReplaced) {
  const fs::path dir = Scratch("force_noegl");
  const fs::path spec = WriteSpec(dir, kSpec);
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --out " + (dir / "out").string() + " --layout jsonl --quiet")
                .exit_code, 0);
  const fs::path file = dir / "out" / "records" / "shard-0-of-1.jsonl";
  ASSERT_EQ(Lines(file), 8);
  const Result r = Servobench("sweep " + spec.string() + " --out " + (dir / "out").string() + " --layout jsonl --force",
                              "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json __EGL_VENDOR_LIBRARY_DIRS=/nonexistent");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(Lines(file), 8);   // removed only once a worker can render
}

TEST(SweepTest, SlurmRefusedBySbatchLeavesNothingBehind) {
  const fs::path dir = Scratch("slurm_refused");
  const fs::path spec = WriteSpec(dir, kSpec);
  // an sbatch that warns on stderr and refuses
  fs::create_directories(dir / "bin");
  std::ofstream(dir / "bin" / "sbatch") << "#!/bin/sh\necho 'sbatch: warning: something' >&2\n"
                                            "echo 'sbatch: error: Batch job submission failed: Invalid partition' >&2\nexit 1\n";
  fs::permissions(dir / "bin" / "sbatch", fs::perms::owner_all);
  const Result r = Servobench("slurm " + spec.string() + " --out " + (dir / "out").string(),
                              "PATH=" + (dir / "bin").string() + ":$PATH");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("Invalid partition"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  // no sbatch at all
  const Result none = Servobench("slurm " + spec.string() + " --out " + (dir / "out").string(), "PATH=/nonexistent");
  EXPECT_EQ(none.exit_code, 3);
  EXPECT_NE(none.err.find("sbatch not found"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace

