#include "bench/sweep.h"

#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <thread>

#include "bench/plugins.h"
#include "bench/run_record.h"
#include "bench/summary.h"
#include "bench/sweep_spec.h"
#include "harness/errors.h"
#include "harness/renderer.h"

namespace servobench {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

nlohmann::json EpisodeRecordJson(const SweepEpisode& e, const EpisodeRecord* record,
                                 const Renderer* renderer, const std::string& failure) {
  nlohmann::json j = {{"schema", "servobench.episode/2"},
                      {"id", e.id},
                      {"index", e.index},
                      {"config", EpisodeConfigToJson(e.config)}};
  if (record) {
    j["metrics"] = MetricsToJson(record->metrics);
    j["timings"] = TimingsToJson(record->metrics);
    j["metadata"] = RunMetadata(*renderer);
    // the start as drawn, the calibrations, the desired features: what replays check
    for (auto it = record->details.begin(); it != record->details.end(); ++it) j[it.key()] = it.value();
  } else {
    // the episode could not run at all: still a record, with its reason and the build
    j["metrics"] = {{"converged", false}, {"reason", "crashed"}, {"reason_detail", failure}};
    j["metadata"] = {{"build", BuildInfo()}};
  }
  return j;
}

// the worker: says "ready\n" once its renderer works (or "error <why>\n" and exits), then
// reads episode indices from fd_in and answers "record <index> <record JSON>\n" for each;
// the coordinator writes the records, so that one process appends to a task's file
[[noreturn]] void Worker(const SweepSpec& spec, int fd_in, int fd_out) {
  auto say = [&](const std::string& line) {
    for (size_t done = 0; done < line.size();) {
      const ssize_t n = write(fd_out, line.data() + done, line.size() - done);
      if (n <= 0) return false;
      done += static_cast<size_t>(n);
    }
    return true;
  };
  std::unique_ptr<Renderer> renderer_holder;
  try {
    RenderOptions render_options;
    render_options.width = spec.width;
    render_options.height = spec.height;
    render_options.multisamples = spec.multisamples;
    renderer_holder = std::make_unique<Renderer>(render_options);
  } catch (const std::exception& ex) {
    std::string why = ex.what();
    for (char& c : why) c = c == '\n' ? ' ' : c;
    say("error " + why + "\n");
    _exit(3);
  }
  Renderer& renderer = *renderer_holder;
  say("ready\n");
  int code = 0;
  try {
    const char* crash_id = std::getenv("SERVOBENCH_TEST_CRASH_EPISODE");   // fault injection for tests
    FILE* in = fdopen(fd_in, "r");
    int index;
    while (std::fscanf(in, "%d", &index) == 1) {
      const SweepEpisode& e = spec.episodes[index];
      if (crash_id && e.id == crash_id) std::abort();
      nlohmann::json j;
      try {
        const EpisodeRecord record = RunEpisode(e.config, renderer);
        j = EpisodeRecordJson(e, &record, &renderer, "");
      } catch (const std::exception& ex) {
        j = EpisodeRecordJson(e, nullptr, nullptr, std::string("error: ") + ex.what());
      }
      if (!say("record " + std::to_string(index) + " " + j.dump() + "\n")) break;
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "servobench sweep worker: %s\n", ex.what());
    code = 3;
  }
  _exit(code);
}

struct WorkerProcess {
  pid_t pid = -1;
  int to_worker = -1, from_worker = -1;
  int in_flight = -1;   // episode index being run, -1 when idle
  bool ready = false;   // its renderer works
  std::string buffer;
};

WorkerProcess Spawn(const SweepSpec& spec) {
  int down[2], up[2];
  if (pipe(down) != 0 || pipe(up) != 0) throw EnvironmentError("sweep: pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw EnvironmentError("sweep: fork failed");
  if (pid == 0) {
    close(down[1]);
    close(up[0]);
    Worker(spec, down[0], up[1]);
  }
  close(down[0]);
  close(up[1]);
  WorkerProcess w;
  w.pid = pid;
  w.to_worker = down[1];
  w.from_worker = up[0];
  return w;
}

class Progress {
 public:
  // already: episodes that had their record before this run (not in its rate)
  Progress(int total, int already, bool quiet)
      : total_(total), already_(already), quiet_(quiet), tty_(isatty(2)), start_(Clock::now()) {}
  void Update(int done, bool final = false) {
    if (quiet_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    if (!final && !tty_ && elapsed - last_print_ < 5.0) return;
    last_print_ = elapsed;
    const double rate = elapsed > 0 ? (done - already_) / elapsed : 0;
    const double eta = rate > 0 ? (total_ - done) / rate : 0;
    std::fprintf(stderr, "%ssweep: %d/%d episodes, %.2f/s, ETA %.0f s%s", tty_ ? "\r" : "", done,
                 total_, rate, eta, tty_ && !final ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  int total_, already_;
  bool quiet_, tty_;
  Clock::time_point start_;
  double last_print_ = -1e9;
};

// Runs the episodes of todo in `jobs` worker processes, each with its own renderer,
// until every one has a record; a worker that dies costs its one episode (a record with
// reason "crashed") and a fresh one takes over. Throws EnvironmentError when a worker
// cannot render at all. on_ready runs once, when the first worker's renderer works (what
// --force removes goes only then). Whatever ends it early, every worker is killed and
// reaped. One poll loop, kept whole (about 100 lines) so that every way a worker can
// answer (ready, error, record) or end (crash, outside signal, EOF) is handled in one place.
void RunWorkers(const SweepSpec& spec, RecordWriter& writer, const std::vector<int>& todo, int jobs,
                const std::function<void()>& on_ready, Progress* progress, int* done) {
  signal(SIGPIPE, SIG_IGN);
  std::vector<WorkerProcess> workers;
  size_t next = 0;
  auto dispatch = [&](WorkerProcess& w) {
    if (next >= todo.size()) {
      close(w.to_worker);   // no more work: the worker sees EOF and exits
      w.to_worker = -1;
      return;
    }
    w.in_flight = todo[next++];
    const std::string line = std::to_string(w.in_flight) + "\n";
    if (write(w.to_worker, line.data(), line.size()) < 0) { /* noticed at EOF */ }
  };
  bool any_ready = false;
  try {
  if (!todo.empty()) {
    for (int i = 0; i < jobs; ++i) workers.push_back(Spawn(spec));
    for (WorkerProcess& w : workers) dispatch(w);
  }
  while (!workers.empty()) {
    std::vector<pollfd> fds;
    for (const WorkerProcess& w : workers) fds.push_back({w.from_worker, POLLIN, 0});
    if (poll(fds.data(), fds.size(), -1) < 0) continue;
    for (size_t i = 0; i < workers.size(); ++i) {
      if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      WorkerProcess& w = workers[i];
      char buf[1 << 16];
      const ssize_t n = read(w.from_worker, buf, sizeof(buf));
      if (n > 0) {
        w.buffer.append(buf, n);
        size_t eol;
        while ((eol = w.buffer.find('\n')) != std::string::npos) {
          const std::string line = w.buffer.substr(0, eol);
          w.buffer.erase(0, eol + 1);
          if (line == "ready") {
            w.ready = true;
            if (!any_ready) on_ready();
            any_ready = true;
            continue;
          }
          if (line.rfind("error ", 0) == 0) {
            // the environment, not the episode: stop the sweep, record nothing
            throw EnvironmentError("sweep worker: " + line.substr(6));
          }
          // "record <index> <json>"
          const size_t space = line.find(' ', 7);
          if (line.rfind("record ", 0) != 0 || space == std::string::npos) {
            throw std::runtime_error("sweep: a worker said '" + line.substr(0, 40) + "'");
          }
          const SweepEpisode& e = spec.episodes[std::stoi(line.substr(7, space - 7))];
          writer.Write(e.id, nlohmann::json::parse(line.substr(space + 1)));
          w.in_flight = -1;
          ++*done;
          progress->Update(*done);
          dispatch(w);
        }
        continue;
      }
      // the worker is gone
      close(w.from_worker);
      if (w.to_worker >= 0) close(w.to_worker);
      int status = 0;
      waitpid(w.pid, &status, 0);
      const int lost = w.in_flight;
      const bool was_ready = w.ready;
      workers.erase(workers.begin() + i);
      if (!was_ready) throw EnvironmentError("sweep: a worker died before its renderer was ready");
      if (WIFSIGNALED(status) && (WTERMSIG(status) == SIGTERM || WTERMSIG(status) == SIGINT ||
                                  WTERMSIG(status) == SIGHUP)) {
        // stopped from outside (scancel, Ctrl-C), not by its episode: no record, so that a
        // resume runs the episode again
        throw EnvironmentError("sweep: interrupted (a worker got signal " + std::to_string(WTERMSIG(status)) +
                               "); episodes without a record run on resume");
      }
      if (lost >= 0) {
        const SweepEpisode& e = spec.episodes[lost];
        const std::string why = WIFSIGNALED(status) ? "worker killed by signal " + std::to_string(WTERMSIG(status))
                                                    : "worker exited with status " + std::to_string(WEXITSTATUS(status));
        writer.Write(e.id, EpisodeRecordJson(e, nullptr, nullptr, why));
        ++*done;
        progress->Update(*done);
        if (next < todo.size()) {   // a fresh worker takes over the rest
          workers.push_back(Spawn(spec));
          dispatch(workers.back());
        }
      }
      break;   // fds no longer matches workers
    }
  }
  } catch (...) {
    // no worker outlives the sweep: it would finish its episode with nobody to record it
    for (WorkerProcess& w : workers) kill(w.pid, SIGKILL);
    for (WorkerProcess& w : workers) waitpid(w.pid, nullptr, 0);
    throw;
  }
}

}  // namespace

std::string RecordBuild(const nlohmann::json& record) {
  if (!record.contains("metadata") || !record["metadata"].is_object()) return "unknown";
  const nlohmann::json& m = record["metadata"];
  if (m.contains("build") && m["build"].is_object() && m["build"].contains("id")) return m["build"]["id"].get<std::string>();
  if (m.contains("git_commit") && m["git_commit"].is_string()) return m["git_commit"].get<std::string>();
  return "unknown";
}

std::string CodeVersion() { return std::string("servobench ") + SERVOBENCH_VERSION; }

void ParseShard(const std::string& text, int* index, int* count) {
  const size_t slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument(text);
    size_t a = 0, b = 0;
    *index = std::stoi(text.substr(0, slash), &a);
    *count = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw UsageError("--shard '" + text + "' is not i/N");
  }
  if (*count < 1 || *index < 0 || *index >= *count) {
    throw UsageError("--shard " + text + ": need 0 <= i < N");
  }
}

RecordedEpisodes ScanRecords(const std::string& dir, const std::function<bool(const std::string&)>& wanted) {
  RecordedEpisodes out;
  if (!fs::exists(dir)) return out;
  static const std::set<std::string> kept = {"id", "metrics", "metadata"};
  const std::string this_build = BuildInfo()["id"].get<std::string>();
  ForEachRecord(dir, [&](nlohmann::json&& r, const std::string&) {
    if (!r.contains("id") || !r["id"].is_string() || !r.contains("metrics") || !r["metrics"].contains("reason")) return;
    const std::string id = r["id"].get<std::string>();
    if (wanted && !wanted(id)) return;
    if (out.ids.insert(id).second && RecordBuild(r) != this_build) ++out.other_builds[RecordBuild(r)];
  }, &kept);
  return out;
}

void RefuseOtherBuilds(const RecordedEpisodes& recorded, const std::string& dir, const std::string& command) {
  if (recorded.other_builds.empty()) return;
  const auto& [build, count] = *recorded.other_builds.begin();
  throw UsageError(command + ": '" + dir + "' holds " + std::to_string(count) + " record" + (count == 1 ? "" : "s") +
                   " of build " + build + ", this is build " + BuildInfo()["id"].get<std::string>() +
                   " (--reuse-other-builds keeps them" + (command == "sweep" ? ", --force reruns them)" : ")"));
}

int DefaultJobs() {
  if (const char* slurm = std::getenv("SLURM_CPUS_PER_TASK")) {
    const int n = std::atoi(slurm);
    if (n > 0) return n;
  }
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void RunSweep(const SweepOptions& options) {
  if (options.out_dir.empty()) throw UsageError("--out is required");
  if (options.jobs < 0 || options.jobs > 256) throw UsageError("-j must be in 1..256");
  // everything is validated before anything is written
  const SweepSpec spec =
      options.spec.empty()
          ? ParseSweepSpec(nlohmann::json::parse(DefaultSweepSpec()), CodeVersion())
          : LoadSweepSpec(options.spec, CodeVersion());
  for (const std::string& w : spec.warnings) std::fprintf(stderr, "sweep: warning: %s\n", w.c_str());
  const fs::path dir(options.out_dir);
  const bool created = !fs::exists(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw EnvironmentError("cannot create '" + dir.string() + "': " + ec.message());
  // leftovers of a killed run: temporary files that never got their rename
  for (const char* folder : {"episodes", "records"}) {
    if (!fs::is_directory(dir / folder)) continue;
    for (const auto& entry : fs::directory_iterator(dir / folder)) {
      if (entry.path().filename().string().rfind(".tmp-", 0) == 0) fs::remove(entry.path(), ec);
    }
  }

  // what is left to run; records of another build are not silently taken as this one's
  std::map<std::string, int> in_shard;   // id → episode index
  for (const SweepEpisode& e : spec.episodes) {
    if (e.index % options.shard_count == options.shard_index) in_shard[e.id] = e.index;
  }
  std::set<std::string> superseded;   // --force: removed once a worker can render
  RecordedEpisodes recorded;
  if (options.force) {
    for (const auto& [id, index] : in_shard) superseded.insert(id);
  } else {
    recorded = ScanRecords(dir.string(), [&](const std::string& id) { return in_shard.count(id) > 0; });
    if (!options.reuse_other_builds) RefuseOtherBuilds(recorded, dir.string(), "sweep");
  }
  std::vector<int> todo;
  for (const SweepEpisode& e : spec.episodes) {
    if (in_shard.count(e.id) && !recorded.ids.count(e.id)) todo.push_back(e.index);
  }
  // every task of a cluster run writes the same spec: only the first needs to
  const std::string spec_text = spec.source.dump(2) + "\n";
  std::ifstream existing(dir / "spec.json");
  const std::string before((std::istreambuf_iterator<char>(existing)), std::istreambuf_iterator<char>());
  if (before != spec_text) WriteFileAtomically((dir / "spec.json").string(), spec_text);
  const auto wall_start = Clock::now();
  const int total = static_cast<int>(in_shard.size());
  int done = total - static_cast<int>(todo.size());
  Progress progress(total, done, options.quiet);
  progress.Update(done);

  const int jobs = std::max(1, std::min<int>(options.jobs > 0 ? options.jobs : DefaultJobs(),
                                             static_cast<int>(todo.size())));
  if (!options.quiet && !todo.empty()) {
    std::fprintf(stderr, "sweep: %zu episodes to run in %d worker%s\n", todo.size(), jobs, jobs == 1 ? "" : "s");
  }
  try {
    RecordWriter writer(dir, options.layout, ShardTaskName(options.shard_index, options.shard_count));
    RunWorkers(spec, writer, todo, jobs, [&] { RemoveRecords(dir, superseded); }, &progress, &done);
  } catch (const EnvironmentError&) {
    // nothing ran: leave no folder behind that the user did not have
    if (created && done == 0) fs::remove_all(dir, ec);
    throw;
  }
  progress.Update(done, true);
  if (!options.write_summary) return;
  nlohmann::json summary = RebuildSummary(dir.string());
  summary["metadata"]["wall_time_s"] = std::chrono::duration<double>(Clock::now() - wall_start).count();
  summary["metadata"]["shard"] = std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count);
  WriteFileAtomically((dir / "summary.json").string(), summary.dump(2) + "\n");
}

nlohmann::json LoadSweepFolderSpec(const std::string& dir_text) {
  const fs::path path = fs::path(dir_text) / "spec.json";
  std::ifstream spec_in(path);
  if (!spec_in) throw EnvironmentError("no sweep spec at '" + path.string() + "'");
  nlohmann::json spec;
  try {
    spec = nlohmann::json::parse(spec_in);
  } catch (const std::exception&) {
    throw EnvironmentError("'" + path.string() + "' is not valid JSON");
  }
  LoadSpecPlugins(spec, dir_text);   // a folder is data too: its plug-ins run only when allowed
  return spec;
}

nlohmann::json RebuildSummary(const std::string& dir) {
  const SweepSpec parsed = ParseSweepSpec(LoadSweepFolderSpec(dir), CodeVersion());
  SummaryBuilder builder(parsed);
  static const std::set<std::string> kept = {"id", "metrics", "metadata"};   // what a summary reads
  ForEachRecord(dir, [&](nlohmann::json&& r, const std::string& where) { builder.Add(r, where); }, &kept);
  const nlohmann::json summary = builder.Finish();
  WriteFileAtomically((fs::path(dir) / "summary.json").string(), summary.dump(2) + "\n");
  return summary;
}

}  // namespace servobench
