// What an attacker or a careless user found (issue 20), one test per defect: external laws
// that cannot hang a sweep or outlive it, a law that logs, compare gates that see NaN,
// null, strings, duplicates and summaries without episodes, folders that cannot mix specs
// and are locked, caps on what a spec expands to, deep and duplicate-keyed JSON, torn
// record files, a plug-in that exits, wrapped integers, NUL bytes, SIGKILLed workers and
// endless lines.

#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/compare.h"
#include "bench/summary.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "config/json_archive.h"
#include "harness/errors.h"
#include "tests/bench/cli.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using servobench_test::Result;
using servobench_test::Servobench;
using Clock = std::chrono::steady_clock;

fs::path Scratch(const std::string& name) { return servobench_test::ScratchDir("reliability_" + name); }

json Read(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// a marker such as "sleep 301.25" as a pattern that the shell running pgrep (whose own
// command line holds the pattern) does not match: "sleep 301[.]25"
std::string Pattern(std::string marker) {
  const size_t dot = marker.find('.');
  return dot == std::string::npos ? marker : marker.replace(dot, 1, "[.]");
}

// processes whose command line holds marker
int Running(const std::string& marker) {
  FILE* p = popen(("pgrep -c -f '" + Pattern(marker) + "'").c_str(), "r");
  int n = 0;
  if (p) {
    if (std::fscanf(p, "%d", &n) != 1) n = 0;
    pclose(p);
  }
  return n;
}

void KillLeftovers(const std::string& marker) {
  if (std::system(("pkill -9 -f '" + Pattern(marker) + "' 2>/dev/null").c_str()) == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// a cheap episode: the pliers with ideal perception (no rendering)
const std::string kEpisode = "--scenario pliers --gain 0.2 --perception ideal --start-rotation 20 --timeout 20";
const std::string kHandshake = R"(read h; echo '{"protocol": "servobench.controller/1"}'; )";

std::string LawScript(const fs::path& dir, const std::string& name, const std::string& body) {
  std::ofstream(dir / name) << body << "\n";
  return "sh " + (dir / name).string();
}

Result RunExternal(const fs::path& dir, const std::string& command, double timeout_s = 0.5) {
  return Servobench("run --controller external --command '" + command + "' --param controller.timeout_s=" +
                    std::to_string(timeout_s) + " " + kEpisode + " --out " + (dir / "r.json").string());
}

// 1. Every way an external law can end leaves none of its processes behind: a failed
// handshake (the constructor threw), a law run by a shell that does not exec it (dash),
// a background child in its group, and a daemon that left the group with setsid.
TEST(ReliabilityTest, AnExternalLawLeavesNoProcessBehindOnAnyPath) {
  const fs::path dir = Scratch("processes");
  struct Case {
    std::string marker, script, detail, prefix;
  };
  const std::vector<Case> cases = {
      {"sleep 301.25", R"(read h; echo '{"protocol": "other/9"}'; exec sleep 301.25)", "the handshake answered"},
      {"sleep 302.25", kHandshake + "read o; sleep 302.25", "no cycle reply within"},
      // the background child holds the law's stdout: in a PID namespace of its own the law's
      // exit ends it too, and its stdout with it (the exit is seen); in a process group,
      // there is no end of its stdout, so the reply is late
      {"sleep 303.25", "sleep 303.25 & " + kHandshake + "read o; exit 4", "exited with status 4|no cycle reply within"},
      {"sleep 303.75", "sleep 303.75 </dev/null >/dev/null 2>&1 & " + kHandshake + "read o; exit 4",
       "exited with status 4"},
      {"sleep 304.25", "setsid sleep 304.25 </dev/null >/dev/null 2>&1 & " + kHandshake + "read o; sleep 60",
       "no cycle reply within"},
      {"sleep 305.25", "setsid sh -c 'sleep 305.25' & " + kHandshake + "while read o; do echo not-json; done",
       "not JSON"},
      // it closes its stdout and goes on (run by exec: the outer /bin/sh -c would hold its
      // stdout otherwise): no wait for its end
      {"sleep 305.75", kHandshake + "exec >&-; sleep 305.75", "closed its stdout", "exec "},
  };
  for (const Case& c : cases) {
    KillLeftovers(c.marker);
    const Result r = RunExternal(dir, c.prefix + LawScript(dir, "law.sh", c.script));
    ASSERT_EQ(r.exit_code, 0) << c.script << ": " << r.err;
    const json m = Read(dir / "r.json")["metrics"];
    EXPECT_EQ(m["reason"], "controller_error") << c.script;
    const std::string detail = m["reason_detail"];
    const std::string containment = Read(dir / "r.json")["metadata"]["law_process"]["containment"];
    const size_t bar = c.detail.find('|');   // what a PID namespace says | what a process group says
    const std::string expected = bar == std::string::npos ? c.detail
                                 : containment == "process_group" ? c.detail.substr(bar + 1)
                                                                  : c.detail.substr(0, bar);
    EXPECT_NE(detail.find(expected), std::string::npos) << containment << ": " << detail;
    EXPECT_EQ(Running(c.marker), 0) << c.script << " left its processes behind";
    KillLeftovers(c.marker);
  }
}

// 1. A sweep ends soon after its last record, whatever its external laws' descendants do
// with the pipes they inherited: before, the coordinator waited for a sleeping child of
// the law (holding the worker's pipe) to end.
TEST(ReliabilityTest, ASweepEndsWithItsLastRecordWhateverTheLawsChildrenDo) {
  const fs::path dir = Scratch("hang");
  const std::string stuck = LawScript(dir, "stuck.sh", kHandshake + "read o; sleep 306.25");
  const std::string forking = LawScript(dir, "forking.sh", "sleep 307.25 & setsid sleep 308.25 & " + kHandshake +
                                                               "read o; sleep 60");
  std::ofstream(dir / "spec.json") << R"({"format": 1, "controllers": [
      {"name": "external", "gains": [0.2], "command": ")" + stuck + R"(", "timeout_s": 0.5},
      {"name": "external", "gains": [0.2], "command": ")" + forking + R"(", "timeout_s": 0.5}],
    "calibration": ["exact"], "start": {"poses": [{"rotation_deg": 20}]},
    "episode": {"timeout_s": 5, "perception": "ideal"}})";
  const auto start = Clock::now();
  const Result r = Servobench("sweep " + (dir / "spec.json").string() + " --out " + (dir / "out").string() +
                              " -j 2 --quiet --allow-commands");
  const double took = std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = Read(dir / "out" / "summary.json");
  EXPECT_EQ(s["metadata"]["recorded"], 2);
  for (const json& e : s["episodes"]) EXPECT_EQ(e["reason"], "controller_error");
  // 0.5 s of timeout, start-up and the summary: far below the children's 60 s and more
  EXPECT_LT(took, 15.0);
  for (const char* marker : {"sleep 306.25", "sleep 307.25", "sleep 308.25"}) {
    EXPECT_EQ(Running(marker), 0) << marker;
    KillLeftovers(marker);
  }
}

// 2. A law that writes to stderr every cycle is not stopped by a full pipe: 300 bytes a
// cycle over 600 cycles is 180 KB, past the 64 KiB a pipe holds (it used to fail after 336
// cycles as "no cycle reply").
TEST(ReliabilityTest, ALawThatLogsEveryCycleRunsToTheEnd) {
  const fs::path dir = Scratch("logging");
  const std::string law = LawScript(
      dir, "law.sh",
      kHandshake + R"(while read o; do printf '%300s\n' log >&2; echo '{"twist_E": [0, 0, 0, 0, 0, 0]}'; done)");
  const Result r = RunExternal(dir, law, 1.0);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json m = Read(dir / "r.json")["metrics"];
  EXPECT_EQ(m["reason"], "timeout") << m;   // a zero twist never converges, and never fails
  EXPECT_GE(m["iterations"].get<int>(), 500);
}

// 7. A reply line without its end fails the episode at the documented limit, not after
// growing until the timeout.
TEST(ReliabilityTest, AnEndlessReplyLineFailsTheEpisodeAtTheLimit) {
  const fs::path dir = Scratch("endless");
  const std::string law = LawScript(dir, "law.sh", kHandshake + "read o; exec yes 0123456789 | tr -d '\\n'");
  const Result r = RunExternal(dir, law, 30);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json m = Read(dir / "r.json")["metrics"];
  EXPECT_EQ(m["reason"], "controller_error");
  EXPECT_NE(m["reason_detail"].get<std::string>().find("longer than 1048576 bytes"), std::string::npos)
      << m["reason_detail"];
}

// --- compare ------------------------------------------------------------------------

std::string WriteJson(const fs::path& dir, const std::string& name, const json& j) {
  std::ofstream(dir / name) << j.dump();
  return (dir / name).string();
}

json Summary(const json& metrics) {
  return {{"schema", "servobench.summary/3"},
          {"metadata", {{"spec", {{"format", 1}}}}},
          {"groups", {{{"key", "g"}, {"recorded", 1}, {"converged", 1}, {"success_rate", 1.0}}}},
          {"episodes",
           {{{"id", "e1"}, {"group", "g"}, {"seed", 1}, {"converged", true}, {"reason", "converged"},
             {"metrics", metrics}}}}};
}

// 3. A gated metric that was finite and is NaN (null), missing or a string is never a pass.
TEST(ReliabilityTest, CompareSeesAMetricThatBecameNullMissingOrAString) {
  const fs::path dir = Scratch("compare");
  const std::string base = WriteJson(dir, "base.json", Summary({{"final_position_error_mm", 1.0}}));
  EXPECT_EQ(servobench::RunCompareCommand(base, base, {}), 0);
  EXPECT_EQ(servobench::RunCompareCommand(base, WriteJson(dir, "null.json", Summary({{"final_position_error_mm", nullptr}})), {}), 1);
  EXPECT_EQ(servobench::RunCompareCommand(base, WriteJson(dir, "missing.json", Summary(json::object())), {}), 1);
  EXPECT_THROW(servobench::RunCompareCommand(
                   base, WriteJson(dir, "string.json", Summary({{"final_position_error_mm", "1.0"}})), {}),
               servobench::UsageError);
  // a metric that base did not measure and new does is no regression
  EXPECT_EQ(servobench::RunCompareCommand(WriteJson(dir, "none.json", Summary(json::object())), base, {}), 0);
}

TEST(ReliabilityTest, CompareRefusesADuplicatedEpisodeAndASummary3WithoutEpisodes) {
  const fs::path dir = Scratch("compare_refusals");
  const json one = Summary({{"final_position_error_mm", 1.0}});
  const std::string base = WriteJson(dir, "base.json", one);
  json twice = one;
  twice["episodes"].push_back(one["episodes"][0]);
  EXPECT_THROW(servobench::RunCompareCommand(base, WriteJson(dir, "twice.json", twice), {}), servobench::UsageError);
  json bare = one;
  bare.erase("episodes");
  EXPECT_THROW(servobench::RunCompareCommand(base, WriteJson(dir, "bare.json", bare), {}), servobench::UsageError);
  EXPECT_THROW(servobench::RunCompareCommand(WriteJson(dir, "bare2.json", bare), base, {}), servobench::UsageError);
}

// 3. The population test too: a group whose gated median is gone is a regression.
TEST(ReliabilityTest, ThePopulationTestSeesAMedianThatIsGone) {
  const fs::path dir = Scratch("population");
  json base = Summary({{"final_position_error_mm", 1.0}});
  base["groups"][0]["final_position_error_mm"] = {{"median", 1.0}};
  json gone = base;
  gone["groups"][0]["final_position_error_mm"] = {{"median", nullptr}};
  servobench::CompareOptions population;
  population.population = true;
  const std::string b = WriteJson(dir, "base.json", base);
  EXPECT_EQ(servobench::RunCompareCommand(b, b, population), 0);
  EXPECT_EQ(servobench::RunCompareCommand(b, WriteJson(dir, "gone.json", gone), population), 1);
}

// --- sweep folders ------------------------------------------------------------------

std::string SmallSpec(double gain, int poses = 2) {
  std::string list;
  for (int i = 0; i < poses; ++i) list += std::string(i ? ", " : "") + "{\"rotation_deg\": " + std::to_string(10 + 5 * i) + "}";
  return R"({"format": 1, "controllers": [{"name": "blob2d", "gains": [)" + std::to_string(gain) +
         R"(]}], "calibration": ["exact"], "start": {"poses": [)" + list +
         R"(]}, "episode": {"timeout_s": 5, "perception": "ideal"}})";
}

fs::path WriteSpec(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

int RecordFiles(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir / "episodes")) n += e.path().extension() == ".json";
  return n;
}

// 4. Another spec into a folder is refused (nothing written) unless --force starts it
// over; a spec.json edited by hand makes summary name the records that fit no episode.
TEST(ReliabilityTest, AFolderHoldsOneSpecAndSummaryNamesRecordsOfNone) {
  const fs::path dir = Scratch("folder");
  const fs::path a = WriteSpec(dir, "a.json", SmallSpec(0.2)), b = WriteSpec(dir, "b.json", SmallSpec(0.3));
  const fs::path out = dir / "out";
  ASSERT_EQ(Servobench("sweep " + a.string() + " --quiet --out " + out.string()).exit_code, 0);
  const std::string spec_before = Read(out / "spec.json").dump();
  const Result refused = Servobench("sweep " + b.string() + " --quiet --out " + out.string());
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("holds a sweep of another spec"), std::string::npos) << refused.err;
  EXPECT_EQ(Lines(refused.err), 1) << refused.err;
  EXPECT_EQ(Read(out / "spec.json").dump(), spec_before);
  EXPECT_EQ(RecordFiles(out), 2);
  // the spec edited by hand: summary says which records fit no episode
  fs::copy_file(b, out / "spec.json", fs::copy_options::overwrite_existing);
  const Result summary = Servobench("summary " + out.string());
  EXPECT_EQ(summary.exit_code, 0) << summary.err;
  EXPECT_NE(summary.err.find("2 records in '" + out.string() + "' belong to no episode of its spec.json"),
            std::string::npos) << summary.err;
  EXPECT_EQ(Read(out / "summary.json")["metadata"]["foreign_records"]["count"], 2);
  // and a sweep of that spec refuses the folder's other records until --force
  const Result foreign = Servobench("sweep " + b.string() + " --quiet --out " + out.string());
  EXPECT_EQ(foreign.exit_code, 2);
  EXPECT_NE(foreign.err.find("2 records of no episode of this spec"), std::string::npos) << foreign.err;
  const Result forced = Servobench("sweep " + b.string() + " --quiet --force --out " + out.string());
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(RecordFiles(out), 2);
  const json s = Read(out / "summary.json");
  EXPECT_EQ(s["metadata"]["recorded"], 2);
  EXPECT_FALSE(s["metadata"].contains("foreign_records"));
}

// 4. Two sweeps into one folder: the second is refused while the first runs; shards of
// one cluster run share the folder; a shard keeps another live process's temporary files.
TEST(ReliabilityTest, ASweepLocksItsFolder) {
  const fs::path dir = Scratch("lock");
  // episodes of 1 s each (a law that never answers), so that the first sweep is still
  // running while the others try
  const std::string law = LawScript(dir, "stuck.sh", kHandshake + "read o; sleep 309.25");
  const fs::path spec = WriteSpec(dir, "spec.json", R"({"format": 1, "controllers": [{"name": "external",
      "gains": [0.2], "command": ")" + law + R"(", "timeout_s": 1}], "calibration": ["exact"],
      "start": {"poses": [{"rotation_deg": 10}, {"rotation_deg": 15}, {"rotation_deg": 20}, {"rotation_deg": 25}]},
      "episode": {"timeout_s": 5, "perception": "ideal"}})");
  const fs::path out = dir / "out";
  const std::string sweep = "sweep " + spec.string() + " --quiet --allow-commands --out " + out.string();
  fs::create_directories(out / "episodes");
  // a temporary file of a process that is alive (this test) on this host
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  const fs::path live_tmp = out / "episodes" / (".tmp-x.json-" + std::string(host) + "-" + std::to_string(getpid()));
  std::ofstream(live_tmp) << "{";
  KillLeftovers("sleep 309.25");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(SERVOBENCH_EXECUTABLE, SERVOBENCH_EXECUTABLE, "sweep", spec.c_str(), "--out", out.c_str(), "-j", "1",
          "--quiet", "--allow-commands", "--shard", "0/2", static_cast<char*>(nullptr));
    _exit(127);
  }
  // its first law running: it holds its locks
  for (int i = 0; i < 500 && Running("sleep 309.25") == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const Result same_shard = Servobench(sweep + " --shard 0/2");
  const Result whole = Servobench(sweep);
  const Result other_shard = Servobench(sweep + " --shard 1/2");
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(same_shard.exit_code, 3) << same_shard.err;
  EXPECT_NE(same_shard.err.find("another sweep is writing into"), std::string::npos) << same_shard.err;
  EXPECT_EQ(Lines(same_shard.err), 1) << same_shard.err;
  EXPECT_EQ(whole.exit_code, 3) << whole.err;
  EXPECT_EQ(other_shard.exit_code, 0) << other_shard.err;
  EXPECT_TRUE(fs::exists(live_tmp)) << "a shard removed another live process's temporary file";
  // the locks went with their processes: a whole sweep runs now, and removes leftovers
  const Result after = Servobench(sweep);
  EXPECT_EQ(after.exit_code, 0) << after.err;
  EXPECT_FALSE(fs::exists(live_tmp));
  EXPECT_EQ(RecordFiles(out), 4);
  KillLeftovers("sleep 309.25");
}

// 5. A spec's size is known before it is made: 10^4 repetitions x 10^4 sampled starts is
// refused at once with one line (it used to end in std::bad_alloc), and the limit moves.
TEST(ReliabilityTest, ASpecTooLargeIsRefusedBeforeItIsExpanded) {
  const fs::path dir = Scratch("large");
  const fs::path spec = WriteSpec(dir, "spec.json", R"({"format": 1,
    "controllers": [{"name": "blob2d", "gains": [0.1, 0.2]}], "calibration": ["exact"],
    "start": {"sampled": {"count": 10000}}, "repetitions": 10000, "episode": {"perception": "ideal"}})");
  const auto start = Clock::now();
  const Result r = Servobench("sweep " + spec.string() + " --out " + (dir / "out").string());
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 20.0);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("expands to at least 100000000 episodes, more than the limit of 100000 (--max-episodes N raises it)"),
            std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  // the limit is the user's: 4 episodes with a limit of 3, and with 4
  const fs::path small = WriteSpec(dir, "small.json", SmallSpec(0.2, 4));
  EXPECT_THROW(servobench::LoadSweepSpec(small.string(), "v", 3), servobench::UsageError);
  EXPECT_EQ(servobench::LoadSweepSpec(small.string(), "v", 4).episodes.size(), 4u);
  // a law's own product is checked before it is built: 3 lists of 1000 values
  const json laws = json::parse(R"({"format": 1, "calibration": ["exact"], "controllers": [{"name": "blob2d",
      "gains": {"from": 0.01, "to": 1, "count": 1000}, "interaction": ["current", "desired", "mean"]}]})");
  EXPECT_THROW(servobench::ParseSweepSpec(laws, "v", 2000), servobench::UsageError);
}

// 5. The comparisons of a summary are capped: 70 laws on one setting are 2415 pairs.
TEST(ReliabilityTest, ASummaryComparesAtMostTheCappedPairsOfGroupsAndSaysSo) {
  const json spec = json::parse(R"({"format": 1, "calibration": ["exact"], "controllers": [{"name": "blob2d",
      "gains": {"from": 0.01, "to": 0.7, "count": 70}}], "episode": {"perception": "ideal"}})");
  const servobench::SweepSpec parsed = servobench::ParseSweepSpec(spec, "v");
  ASSERT_EQ(parsed.episodes.size(), 70u);
  std::vector<json> records;
  for (const servobench::SweepEpisode& e : parsed.episodes) {
    records.push_back({{"id", e.id},
                       {"metrics", {{"converged", true}, {"reason", "converged"}, {"iterations", 100 + e.index}}}});
  }
  const json summary = servobench::Summarize(parsed, records);
  EXPECT_EQ(summary["comparisons"].size(), static_cast<size_t>(servobench::kMaxComparisons));
  EXPECT_EQ(summary["metadata"]["comparisons_omitted"], 70 * 69 / 2 - servobench::kMaxComparisons);
}

// 6, 7. JSON from outside: nesting too deep, a key twice, an integer past INT64_MAX and a
// NUL byte in a name are each one line and exit 2 (a spec nested 100,000 deep ended with
// signal 11, the integer read as -1, the NUL cut the message short).
TEST(ReliabilityTest, DeepDuplicatedHugeAndNulSpecsAreOneLineEach) {
  const fs::path dir = Scratch("json");
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string base = R"("format": 1, "controllers": [{"name": "blob2d", "gains": [0.2]}])";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{" + base + R"(, "episode": )" + deep + "}", "$.episode[0][0][0]"},
      {deep, "nested deeper than 100 levels"},
      {"{" + base + R"(, "format": 1})", "$: the key 'format' is given twice"},
      {"{" + base + R"(, "episode": {"timeout_s": 5, "timeout_s": 6}})", "$.episode: the key 'timeout_s' is given twice"},
      {"{" + base + R"(, "repetitions": 18446744073709551615})", "$.repetitions: 18446744073709551615 is out of range"},
      {"{" + base + R"(, "episode": {"perturbation": {"latency_cycles": 18446744073709551615}}})",
       "18446744073709551615 is out of range"},
      {"{" + base + R"(, "bad\u0000key": 1})", "$.bad\\x00key: unknown key"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path spec = WriteSpec(dir, "spec.json", cases[i].first);
    const Result r = Servobench("sweep " + spec.string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.exit_code, 2) << i << ": " << r.err.substr(0, 300);
    EXPECT_NE(r.err.find(cases[i].second), std::string::npos) << i << ": " << r.err.substr(0, 300);
    EXPECT_EQ(Lines(r.err), 1) << i;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  EXPECT_THROW(servobench::ParseJsonStrict(R"({"a": {"b": 1, "b": 2}})"), servobench::ConfigError);
  EXPECT_EQ(servobench::ParseJsonStrict(R"({"a": [{"b": 1}, {"b": 2}]})")["a"][1]["b"], 2);   // one key an object
}

TEST(ReliabilityTest, PrintableTextKeepsUtf8AndEscapesTheRest) {
  EXPECT_EQ(servobench::PrintableText("a\nb"), "a\\x0ab");
  EXPECT_EQ(servobench::PrintableText(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(servobench::PrintableText("θu 30°"), "θu 30°");
  EXPECT_EQ(servobench::PrintableText("\xff\xc3"), "\\xff\\xc3");
  EXPECT_EQ(servobench::PrintableText("\xed\xa0\x80"), "\\xed\\xa0\\x80");   // a surrogate is no UTF-8
}

// 7. A record file of zero bytes, or torn, is a missing episode with a warning: summary and
// resume go on (exit 0) and the resume writes it whole.
TEST(ReliabilityTest, AZeroByteOrTornRecordFileIsMissingAndRunsAgain) {
  const fs::path dir = Scratch("torn");
  const fs::path spec = WriteSpec(dir, "spec.json", SmallSpec(0.2));
  const fs::path out = dir / "out";
  ASSERT_EQ(Servobench("sweep " + spec.string() + " --quiet --out " + out.string()).exit_code, 0);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(out / "episodes")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 2u);
  std::ofstream(files[0], std::ios::trunc).close();   // zero bytes
  const std::string text = [&] {
    std::ifstream in(files[1]);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }();
  std::ofstream(files[1], std::ios::trunc) << text.substr(0, text.size() / 2);   // torn
  const Result summary = Servobench("summary " + out.string());
  EXPECT_EQ(summary.exit_code, 0) << summary.err;
  EXPECT_NE(summary.err.find("(0 bytes); its episode counts as missing"), std::string::npos) << summary.err;
  EXPECT_EQ(Read(out / "summary.json")["metadata"]["missing"], 2);
  const Result resumed = Servobench("sweep " + spec.string() + " --quiet --out " + out.string());
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(Read(out / "summary.json")["metadata"]["recorded"], 2);
  for (const fs::path& f : files) EXPECT_NO_THROW(Read(f)) << f;
}

// 7. A full disk's message says why (the errno text), in the files layout too.
TEST(ReliabilityTest, AFullDiskIsOneLineWithItsReason) {
  const fs::path dir = Scratch("full");
  const fs::path spec = WriteSpec(dir, "spec.json", SmallSpec(0.2));
  const fs::path small = dir / "small";
  fs::create_directories(small);
  if (geteuid() != 0 || mount("tmpfs", small.c_str(), "tmpfs", 0, "size=4k") != 0) {
    GTEST_SKIP() << "needs root to mount a 4 KiB tmpfs";
  }
  // a folder of one page: the spec fits, a record after it does not
  const Result r = Servobench("sweep " + spec.string() + " --quiet --out " + (small / "out").string());
  umount(small.c_str());
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
}

// 7. A plug-in whose registration calls exit(0) fails the command instead of ending it
// with 0 and nothing run.
TEST(ReliabilityTest, APluginThatExitsInItsRegistrationFailsTheCommand) {
  const fs::path dir = Scratch("plugin_exit");
  const Result r = Servobench("run --plugin " + std::string(SERVOBENCH_TEST_PLUGIN_DIR) +
                              "/libtest_plugin_exits.so --controller blob2d " + kEpisode + " --out " +
                              (dir / "r.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("its registration called exit() instead of returning"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r.json"));
}

// 7. merge copies only the spec's episodes.
TEST(ReliabilityTest, MergeLeavesOutRecordsOfNoEpisodeOfTheSpec) {
  const fs::path dir = Scratch("merge");
  const fs::path a = WriteSpec(dir, "a.json", SmallSpec(0.2)), b = WriteSpec(dir, "b.json", SmallSpec(0.3));
  ASSERT_EQ(Servobench("sweep " + a.string() + " --quiet --out " + (dir / "a").string()).exit_code, 0);
  ASSERT_EQ(Servobench("sweep " + b.string() + " --quiet --out " + (dir / "b").string()).exit_code, 0);
  for (const auto& e : fs::directory_iterator(dir / "b" / "episodes")) {
    fs::copy_file(e.path(), dir / "a" / "episodes" / e.path().filename());
  }
  const Result merged = Servobench("merge " + (dir / "a").string() + " --out " + (dir / "m").string());
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_NE(merged.out.find("merged 2 records"), std::string::npos) << merged.out;
  EXPECT_NE(merged.err.find("left out 2 records of no episode of the spec"), std::string::npos) << merged.err;
  EXPECT_EQ(RecordFiles(dir / "m"), 2);
}

// 7. A worker SIGKILLed (the OOM killer's signal) leaves a crash that a resume runs once
// more; killed again, the crash stands. The signal is recorded.
TEST(ReliabilityTest, ASigkilledEpisodeRunsOnceMoreOnResume) {
  const fs::path dir = Scratch("sigkill");
  const fs::path spec = WriteSpec(dir, "spec.json", SmallSpec(0.2));
  const fs::path out = dir / "out";
  const servobench::SweepSpec parsed = servobench::LoadSweepSpec(spec.string(), servobench::CodeVersion());
  const std::string victim = parsed.episodes[0].id;
  const std::string kill = "SERVOBENCH_TEST_CRASH_EPISODE=" + victim + " SERVOBENCH_TEST_CRASH_SIGNAL=9";
  const std::string sweep = "sweep " + spec.string() + " --quiet -j 1 --out " + out.string();
  ASSERT_EQ(Servobench(sweep, kill).exit_code, 0);
  json m = Read(out / "episodes" / (victim + ".json"))["metrics"];
  EXPECT_EQ(m["reason"], "crashed");
  EXPECT_EQ(m["signal"], 9);
  EXPECT_EQ(m["retryable"], true);
  // its retry is killed again: now final
  ASSERT_EQ(Servobench(sweep, kill).exit_code, 0);
  m = Read(out / "episodes" / (victim + ".json"))["metrics"];
  EXPECT_EQ(m["retryable"], false);
  EXPECT_NE(m["reason_detail"].get<std::string>().find("again on its retry"), std::string::npos);
  ASSERT_EQ(Servobench(sweep).exit_code, 0);
  EXPECT_EQ(Read(out / "episodes" / (victim + ".json"))["metrics"]["reason"], "crashed");
  // --retry-crashed runs any crash again
  ASSERT_EQ(Servobench(sweep + " --retry-crashed").exit_code, 0);
  EXPECT_EQ(Read(out / "episodes" / (victim + ".json"))["metrics"]["reason"], "converged");
  // in the jsonl layout the retried crash is replaced, not a second line that disagrees
  const fs::path lines = dir / "lines";
  const std::string jsonl = "sweep " + spec.string() + " --quiet -j 1 --layout jsonl --out " + lines.string();
  ASSERT_EQ(Servobench(jsonl, kill).exit_code, 0);
  const Result resumed = Servobench(jsonl);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const json s = Read(lines / "summary.json");
  EXPECT_EQ(s["metadata"]["recorded"], 2);
  for (const json& e : s["episodes"]) EXPECT_EQ(e["reason"], "converged");
}

}  // namespace
