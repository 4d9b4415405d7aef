#include "bench/sweep.h"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <sys/file.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstring>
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
#include "config/json_archive.h"
#include "harness/errors.h"
#include "harness/renderer.h"

namespace servobench {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

// A crash: what killed the worker (signal, 0 when none did), and whether a resume should
// run the episode again (retryable: SIGKILL, the OOM killer's, on a first try)
struct Crash {
  std::string why;
  int signal = 0;
  bool retryable = false;
};

// The episode's course in a few rows (a sweep record keeps no trace): kCourseRows cycles
// evenly spaced, the first and the last among them, each its time, image features (px,
// to 0.01) and tool position (m, to 0.1 mm). What the report draws of an episode.
constexpr int kCourseRows = 24;
nlohmann::json Course(const std::vector<CycleRecord>& trace) {
  nlohmann::json rows = nlohmann::json::array();
  const int n = static_cast<int>(trace.size());
  auto rounded = [](double v, double step) { return std::round(v / step) * step; };
  int last = -1;
  for (int r = 0; r < std::min(n, kCourseRows); ++r) {
    const int i = n <= kCourseRows ? r : static_cast<int>(std::lround(double(r) * (n - 1) / (kCourseRows - 1)));
    if (i == last) continue;
    last = i;
    const CycleRecord& c = trace[i];
    nlohmann::json features = nlohmann::json::array();
    for (Eigen::Index f = 0; f < c.image_features.size(); ++f) features.push_back(rounded(c.image_features[f], 0.01));
    rows.push_back({{"t_s", rounded(c.t_s, 1e-4)},
                    {"image_features", features},
                    {"p_WE", {rounded(c.p_WE.x(), 1e-4), rounded(c.p_WE.y(), 1e-4), rounded(c.p_WE.z(), 1e-4)}}});
  }
  return rows;
}

nlohmann::json EpisodeRecordJson(const SweepEpisode& e, const EpisodeRecord* record,
                                 const Renderer* renderer, const Crash& crash) {
  nlohmann::json j = {{"schema", "servobench.episode/2"},
                      {"id", e.id},
                      {"index", e.index},
                      {"config", EpisodeConfigToJson(e.config)},
                      // what its summary groups it by: a summary can be made from the records
                      // alone, where the laws that ran them (a plug-in's) are not loaded
                      {"group", e.group_key},
                      {"setting", e.setting}};
  if (!e.part.empty()) {
    j["part"] = e.part;
    if (!e.tags.is_null()) j["tags"] = e.tags;
  }
  if (record) {
    j["metrics"] = MetricsToJson(record->metrics);
    j["timings"] = TimingsToJson(record->metrics);
    j["metadata"] = RunMetadata(*renderer);
    j["metadata"].update(record->metadata);   // how the episode ran (an external law's containment)
    // the start as drawn, the calibrations, the desired features: what replays check
    for (auto it = record->details.begin(); it != record->details.end(); ++it) j[it.key()] = it.value();
    j["course"] = Course(record->trace);
  } else {
    // the episode could not run at all: still a record, with its reason and the build
    j["metrics"] = {{"converged", false}, {"reason", "crashed"}, {"reason_detail", crash.why},
                    {"retryable", crash.retryable}};
    if (crash.signal) j["metrics"]["signal"] = crash.signal;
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
  say("ready\n");
  int code = 0;
  try {
    // fault injection for tests: the worker dies on this episode, by abort() or the signal
    const char* crash_id = std::getenv("SERVOBENCH_TEST_CRASH_EPISODE");
    const char* crash_signal = std::getenv("SERVOBENCH_TEST_CRASH_SIGNAL");
    FILE* in = fdopen(fd_in, "r");
    int index;
    while (std::fscanf(in, "%d", &index) == 1) {
      const SweepEpisode& e = spec.episodes[index];
      if (crash_id && e.id == crash_id) {
        if (crash_signal) raise(std::atoi(crash_signal));
        std::abort();
      }
      nlohmann::json j;
      try {
        // a spec of parts may render parts at other sizes: the renderer made again for them
        // (a process holds one renderer at a time)
        const LoopConfig& loop = e.config.episode;
        const RenderOptions& held = renderer_holder->options();
        if (held.width != loop.width || held.height != loop.height || held.multisamples != loop.multisamples) {
          RenderOptions options = held;
          options.width = loop.width, options.height = loop.height, options.multisamples = loop.multisamples;
          renderer_holder.reset();
          renderer_holder = std::make_unique<Renderer>(options);
        }
        Renderer& renderer = *renderer_holder;
        const EpisodeRecord record = RunEpisode(e.config, renderer);
        j = EpisodeRecordJson(e, &record, &renderer, {});
      } catch (const std::exception& ex) {
        j = EpisodeRecordJson(e, nullptr, nullptr, {std::string("error: ") + ex.what()});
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

// Closes every descriptor but 0, 1, 2 and keep (ascending).
void CloseDescriptorsBut(std::vector<int> keep) {
  keep.insert(keep.begin(), {0, 1, 2});
  std::sort(keep.begin(), keep.end());
  unsigned first = 0;
  for (int fd : keep) {
    if (static_cast<unsigned>(fd) > first) close_range(first, fd - 1, 0);
    first = fd + 1;
  }
  close_range(first, ~0U, 0);
}

WorkerProcess Spawn(const SweepSpec& spec) {
  int down[2], up[2];
  // close-on-exec: an external law's process, and whatever it forks, must not hold a
  // worker's pipe open, or the coordinator would wait for its end as long as they live
  if (pipe2(down, O_CLOEXEC) != 0 || pipe2(up, O_CLOEXEC) != 0) throw EnvironmentError("sweep: pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw EnvironmentError("sweep: fork failed");
  if (pid == 0) {
    // only its own pipes: not the other workers' (whose end it would hold back), nor the
    // folder's lock (which would outlive a killed coordinator)
    CloseDescriptorsBut({down[0], up[1]});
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
// reaped. One poll loop, kept whole (about 110 lines) so that every way a worker can
// answer (ready, error, record) or end (crash, outside signal, EOF) is handled in one place.
// retries: the episodes of todo that run again after a retryable crash (a second SIGKILL
// is recorded as final).
void RunWorkers(const SweepSpec& spec, RecordWriter& writer, const std::vector<int>& todo, const std::set<int>& retries,
                int jobs, const std::function<void()>& on_ready, Progress* progress, int* done) {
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
        Crash crash;
        if (WIFSIGNALED(status)) {
          crash.signal = WTERMSIG(status);
          crash.why = "worker killed by signal " + std::to_string(crash.signal) + " (" + strsignal(crash.signal) + ")";
          // SIGKILL is the OOM killer's (or an operator's), not the episode's own doing
          crash.retryable = crash.signal == SIGKILL && !retries.count(lost);
          if (crash.signal == SIGKILL && retries.count(lost)) crash.why += ", again on its retry";
        } else {
          crash.why = "worker exited with status " + std::to_string(WEXITSTATUS(status));
        }
        writer.Write(e.id, EpisodeRecordJson(e, nullptr, nullptr, crash));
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

RecordedEpisodes ScanRecords(const std::string& dir, const SweepSpec& spec, int shard_index, int shard_count) {
  RecordedEpisodes out;
  if (!fs::exists(dir)) return out;
  std::map<std::string, int> index_of;
  for (const SweepEpisode& e : spec.episodes) index_of[e.id] = e.index;
  static const std::set<std::string> kept = {"id", "metrics", "metadata"};
  const std::string this_build = BuildInfo()["id"].get<std::string>();
  ForEachRecord(dir, [&](nlohmann::json&& r, const std::string& where) {
    if (!r.contains("id") || !r["id"].is_string() || !r.contains("metrics") || !r["metrics"].is_object() ||
        !r["metrics"].contains("reason")) {
      return;
    }
    const std::string id = r["id"].get<std::string>();
    const auto it = index_of.find(id);
    if (it == index_of.end()) {
      if (out.foreign.insert(id).second && out.foreign.size() == 1) out.foreign_example = where;
      return;
    }
    if (it->second % shard_count != shard_index) return;
    if (!out.ids.insert(id).second) return;
    if (RecordBuild(r) != this_build) ++out.other_builds[RecordBuild(r)];
    const nlohmann::json& m = r["metrics"];
    if (m["reason"] == "crashed") out.crashed[id] = m.value("retryable", false);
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

namespace {

// DIR/.lock, held while a sweep writes into DIR: exclusively by a whole sweep, shared by
// the shards of a cluster run, each of which also holds DIR/.lock-shard-i-of-N
// exclusively. flock(2) locks go with their process, so a killed sweep leaves none.
class FolderLock {
 public:
  FolderLock(const fs::path& dir, int shard_index, int shard_count) {
    const bool whole = shard_count == 1;
    whole_ = Take(dir / ".lock", whole ? LOCK_EX : LOCK_SH, dir);
    if (!whole) shard_ = Take(dir / (".lock-" + ShardTaskName(shard_index, shard_count)), LOCK_EX, dir);
    exclusive_ = whole;
  }
  ~FolderLock() {
    for (int fd : {shard_, whole_}) {
      if (fd >= 0) close(fd);
    }
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  bool exclusive() const { return exclusive_; }

 private:
  int Take(const fs::path& path, int mode, const fs::path& dir) {
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw EnvironmentError("sweep: cannot open '" + path.string() + "': " + std::strerror(errno));
    if (flock(fd, mode | LOCK_NB) != 0) {
      const int error = errno;
      close(fd);
      if (error == EWOULDBLOCK) {
        throw EnvironmentError("sweep: another sweep is writing into '" + dir.string() + "' (" +
                               path.filename().string() + " is locked); wait for it, or sweep into another --out");
      }
      throw EnvironmentError("sweep: cannot lock '" + path.string() + "': " + std::strerror(error));
    }
    return fd;
  }
  int whole_ = -1, shard_ = -1;
  bool exclusive_ = false;
};

// Leftovers of a killed run: temporary files that never got their rename. Under the
// exclusive lock nobody else writes here; a shard removes only those of this host's
// processes that are gone, since another shard's may be mid-write.
void RemoveLeftoverTemporaries(const fs::path& dir, bool exclusive) {
  char host_name[256] = "";
  gethostname(host_name, sizeof(host_name) - 1);
  const std::string host = std::string("-") + host_name + "-";
  std::error_code ec;
  for (const char* folder : {"episodes", "records"}) {
    if (!fs::is_directory(dir / folder)) continue;
    for (const auto& entry : fs::directory_iterator(dir / folder)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind(".tmp-", 0) != 0) continue;
      bool gone = exclusive;
      const size_t at = name.rfind(host);
      if (!gone && at != std::string::npos) {
        const std::string pid = name.substr(at + host.size());
        gone = !pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos &&
               kill(std::atoi(pid.c_str()), 0) != 0 && errno == ESRCH;
      }
      if (gone) fs::remove(entry.path(), ec);
    }
  }
}

// The first top-level field where two specs differ, for a refusal
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b) {
  if (!a.is_object() || !b.is_object()) return "the whole spec";
  nlohmann::json keys = a;
  keys.update(b);
  for (auto it = keys.begin(); it != keys.end(); ++it) {
    if (!a.contains(it.key()) || !b.contains(it.key()) || a[it.key()] != b[it.key()]) return "'" + it.key() + "'";
  }
  return "the whole spec";
}

// A folder holds one spec's records: refuses another spec's folder unless force starts it
// over. Returns the records to remove before this sweep writes (force: the foreign ones).
std::set<std::string> CheckFolderHoldsThisSpec(const fs::path& dir, const SweepSpec& spec,
                                               const RecordedEpisodes& recorded, bool force) {
  const fs::path spec_path = dir / "spec.json";
  if (fs::exists(spec_path) && !force) {
    nlohmann::json before;
    bool readable = true;
    try {
      before = LoadSweepFolderSpec(dir.string());
    } catch (const std::exception&) {
      readable = false;
    }
    if (!readable || before != spec.source) {
      throw UsageError("sweep: '" + dir.string() + "' holds a sweep of another spec (its spec.json differs in " +
                       (readable ? FirstDifference(before, spec.source) : std::string("being unreadable")) +
                       "); --force starts the folder over with this spec, or sweep into another --out");
    }
  }
  if (!recorded.foreign.empty() && !force) {
    const size_t n = recorded.foreign.size();
    throw UsageError("sweep: '" + dir.string() + "' holds " + std::to_string(n) + " record" + (n == 1 ? "" : "s") +
                     " of no episode of this spec (first: '" + recorded.foreign_example +
                     "'): another spec's or another version's; --force starts the folder over");
  }
  return recorded.foreign;
}

// What a sweep into dir runs: the episodes of its shard without a standing record (a
// crash the OOM killer caused, or with retry_crashed any crash, runs once more), the
// records to remove once a worker can render (--force's, another spec's, retried
// crashes'), after refusing a folder of another spec or build.
struct SweepPlan {
  std::vector<int> todo;          // episode indices, in the spec's order
  std::set<int> retries;          // of those: crashed before
  std::set<std::string> superseded;
  int in_shard = 0;               // the shard's episodes
};

SweepPlan PlanSweep(const fs::path& dir, const SweepSpec& spec, const SweepOptions& options) {
  SweepPlan plan;
  std::set<std::string> in_shard;
  for (const SweepEpisode& e : spec.episodes) {
    if (e.index % options.shard_count == options.shard_index) in_shard.insert(e.id);
  }
  plan.in_shard = static_cast<int>(in_shard.size());
  const RecordedEpisodes recorded = ScanRecords(dir.string(), spec, options.shard_index, options.shard_count);
  plan.superseded = CheckFolderHoldsThisSpec(dir, spec, recorded, options.force);
  std::set<std::string> done_ids;   // episodes whose record stands
  if (options.force) {
    plan.superseded.insert(in_shard.begin(), in_shard.end());
  } else {
    if (!options.reuse_other_builds) RefuseOtherBuilds(recorded, dir.string(), "sweep");
    done_ids = recorded.ids;
    for (const auto& [id, retryable] : recorded.crashed) {
      if (!retryable && !options.retry_crashed) continue;
      done_ids.erase(id);
      plan.superseded.insert(id);
    }
  }
  for (const SweepEpisode& e : spec.episodes) {
    if (!in_shard.count(e.id) || done_ids.count(e.id)) continue;
    plan.todo.push_back(e.index);
    if (recorded.crashed.count(e.id) && !options.force) plan.retries.insert(e.index);
  }
  return plan;
}

}  // namespace

void RunSweep(const SweepOptions& options) {
  if (options.out_dir.empty()) throw UsageError("--out is required");
  if (options.jobs < 0 || options.jobs > 256) throw UsageError("-j must be in 1..256");
  // everything is validated before anything is written
  const SweepSpec spec =
      options.spec.empty()
          ? ParseSweepSpec(nlohmann::json::parse(DefaultSweepSpec()), CodeVersion(), options.max_episodes)
          : LoadSweepSpec(options.spec, CodeVersion(), options.max_episodes);
  for (const std::string& w : spec.warnings) std::fprintf(stderr, "sweep: warning: %s\n", w.c_str());
  const fs::path dir(options.out_dir);
  const bool created = !fs::exists(dir);
  if (!created && !fs::is_directory(dir)) throw UsageError("sweep: --out '" + dir.string() + "' is not a folder");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw EnvironmentError("cannot create '" + dir.string() + "': " + ec.message());
  std::unique_ptr<FolderLock> lock;
  try {
    lock = std::make_unique<FolderLock>(dir, options.shard_index, options.shard_count);
  } catch (...) {
    if (created) fs::remove_all(dir, ec);
    throw;
  }
  RemoveLeftoverTemporaries(dir, lock->exclusive());

  const SweepPlan plan = PlanSweep(dir, spec, options);
  const std::vector<int>& todo = plan.todo;
  const std::set<int>& retries = plan.retries;
  if (!retries.empty() && !options.quiet) {
    std::fprintf(stderr, "sweep: running %zu crashed episode%s again\n", retries.size(), retries.size() == 1 ? "" : "s");
  }
  // every task of a cluster run writes the same spec: only the first needs to
  const std::string spec_text = spec.source.dump(2) + "\n";
  std::ifstream existing(dir / "spec.json");
  const std::string before((std::istreambuf_iterator<char>(existing)), std::istreambuf_iterator<char>());
  if (before != spec_text) WriteFileAtomically((dir / "spec.json").string(), spec_text);
  const auto wall_start = Clock::now();
  const int total = plan.in_shard;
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
    RunWorkers(spec, writer, todo, retries, jobs, [&] { RemoveRecords(dir, plan.superseded); }, &progress, &done);
  } catch (const EnvironmentError&) {
    // nothing ran: leave no folder behind that the user did not have
    lock.reset();
    if (created && done == 0) fs::remove_all(dir, ec);
    throw;
  }
  progress.Update(done, true);
  if (!options.write_summary) return;
  const nlohmann::json summary = RebuildSummary(
      dir.string(), options.max_episodes,
      {{"wall_time_s", std::chrono::duration<double>(Clock::now() - wall_start).count()},
       {"shard", std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count)}});
  if (options.print_table) std::printf("%s", SummaryTable(summary).c_str());
}

nlohmann::json LoadSweepFolderSpec(const std::string& dir_text) {
  const fs::path path = fs::path(dir_text) / "spec.json";
  std::ifstream spec_in(path, std::ios::binary);
  if (!spec_in) throw EnvironmentError("no sweep spec at '" + path.string() + "'");
  nlohmann::json spec;
  try {
    spec = ParseJsonStrict(std::string(std::istreambuf_iterator<char>(spec_in), std::istreambuf_iterator<char>()));
  } catch (const ConfigError& e) {
    throw EnvironmentError("'" + path.string() + "' is not valid JSON: " + e.what());
  }
  LoadSpecPlugins(spec, dir_text);   // a folder is data too: its plug-ins run only when allowed
  return spec;
}

namespace {

// The episodes a folder's records say they are (their configuration, group and setting),
// for a summary where the spec cannot be expanded: it names a law or scenario this build
// does not have (a plug-in's, not loaded). Throws the expansion's error where a record does
// not say its group (written before records did).
SweepSpec SpecFromRecords(const std::string& dir, const nlohmann::json& source, const UsageError& why) {
  SweepSpec spec;
  spec.source = source;
  spec.name = source.value("name", "sweep");
  ForEachRecord(dir, [&](nlohmann::json&& r, const std::string& where) {
    if (!r.contains("id") || !r.contains("config") || !r.contains("group") || !r["group"].is_string()) {
      throw UsageError(std::string(why.what()) + " (and the record '" + where +
                       "' does not say its group: summarise it where the law is loaded)");
    }
    const nlohmann::json& c = r["config"];
    SweepEpisode e;
    e.index = r.value("index", static_cast<int>(spec.episodes.size()));
    e.id = r["id"].get<std::string>();
    e.group_key = r["group"].get<std::string>();
    e.setting = r.value("setting", 0);
    e.part = r.value("part", std::string());
    if (r.contains("tags")) e.tags = r["tags"];
    e.config.scenario = c.value("scenario", std::string());
    e.config.seed = c.value("seed", uint64_t{1});
    e.config.scenario_params = c.value("scenario_params", nlohmann::json::object());
    e.config.controller.name = c.contains("controller") ? c["controller"].value("name", std::string()) : "";
    e.config.controller.params = c.value("controller", nlohmann::json::object());
    e.config.controller.params.erase("name");
    try {   // the loop's settings, the perturbation among them (no law or scenario in them)
      FromJson(c.value("episode", nlohmann::json::object()), "$.episode", &e.config.episode);
    } catch (const ConfigError&) {
    }
    spec.episodes.push_back(std::move(e));
  });
  std::sort(spec.episodes.begin(), spec.episodes.end(),
            [](const SweepEpisode& a, const SweepEpisode& b) { return a.index < b.index; });
  return spec;
}

}  // namespace

nlohmann::json RebuildSummary(const std::string& dir, int64_t max_episodes, const nlohmann::json& extra_metadata) {
  const nlohmann::json source = LoadSweepFolderSpec(dir);
  std::unique_ptr<SummaryBuilder> builder;
  nlohmann::json extra = extra_metadata;
  try {   // the spec's episodes as it expands: what a summary keeps of each, not each whole
    builder = std::make_unique<SummaryBuilder>(source, CodeVersion(), max_episodes);
  } catch (const UsageError& e) {
    builder = std::make_unique<SummaryBuilder>(SpecFromRecords(dir, source, e));
    extra["from_records"] = true;
    std::fprintf(stderr, "summary: warning: %s; summarised from the %lld records' own groups (episodes without a "
                 "record are not counted as missing)\n", PrintableText(e.what()).c_str(),
                 static_cast<long long>(builder->episodes()));
  }
  static const std::set<std::string> kept = {"id", "metrics", "metadata"};   // what a summary reads
  ForEachRecord(dir, [&](nlohmann::json&& r, const std::string& where) { builder->Add(r, where); }, &kept);
  const nlohmann::json summary = WriteSummaryFile(*builder, (fs::path(dir) / "summary.json").string(), extra);
  if (summary["metadata"].contains("foreign_records")) {
    const nlohmann::json& foreign = summary["metadata"]["foreign_records"];
    std::fprintf(stderr, "summary: warning: %d record%s in '%s' belong%s to no episode of its spec.json (first: '%s'): "
                 "left out\n", foreign["count"].get<int>(), foreign["count"] == 1 ? "" : "s",
                 PrintableText(dir).c_str(), foreign["count"] == 1 ? "s" : "",
                 PrintableText(foreign["first"].get<std::string>()).c_str());
  }
  if (summary["metadata"].contains("comparisons_omitted")) {
    std::fprintf(stderr, "summary: warning: compared the first %d pairs of groups, not the %d more the spec's groups "
                 "make (summary.h, kMaxComparisons)\n", kMaxComparisons,
                 summary["metadata"]["comparisons_omitted"].get<int>());
  }
  return summary;
}

}  // namespace servobench
