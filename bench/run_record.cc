#include "bench/run_record.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iterator>
#include <sstream>
#include <filesystem>
#include <fstream>
#include <thread>

#include "bench/plugins.h"
#include "bench/sweep_spec.h"
#include "harness/errors.h"
#include "harness/renderer.h"
#include "harness/world.h"

namespace servobench {
namespace {

nlohmann::json Vector(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

// JSON has no infinity: an unbounded condition number is written as null
nlohmann::json Finite(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

std::string Command(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[256];
  while (std::fgets(buffer, sizeof(buffer), pipe)) out += buffer;
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace

nlohmann::json TimingsToJson(const EpisodeMetrics& m) {
  return {
      {"mean_cycle_ms",
       {{"render", m.mean_times.render_ms},
        {"perception", m.mean_times.perception_ms},
        {"control", m.mean_times.control_ms},
        {"physics", m.mean_times.physics_ms},
        {"raw_render", m.mean_times.raw_render_ms},   // of render: MuJoCo's own part
        {"cycle", m.mean_times.cycle_ms}}},           // all of it, the loop's bookkeeping too
      {"wall_time_s", m.wall_time_s},
  };
}

nlohmann::json TraceToJson(const std::vector<CycleRecord>& trace) {
  nlohmann::json rows = nlohmann::json::array();
  for (const CycleRecord& c : trace) {
    nlohmann::json row = {
        {"k", c.k},
        {"t_s", c.t_s},
        {"image_features", Vector(c.image_features)},
        {"image_error", Vector(c.image_error)},
        {"error", Vector(c.error)},
        {"p_WE", Vector(c.p_WE)},
        {"r_WE", Vector(c.r_WE)},
        {"rank", c.rank},
        {"condition", Finite(c.condition)},
        {"speed_scale", c.speed_scale},
        {"limit_guard", c.limit_guard},
        {"ms",
         {{"render", c.times.render_ms},
          {"perception", c.times.perception_ms},
          {"control", c.times.control_ms},
          {"physics", c.times.physics_ms},
          {"raw_render", c.times.raw_render_ms},
          {"cycle", c.times.cycle_ms}}},
    };
    if (!c.phase.empty()) row["phase"] = c.phase;
    if (c.dropped) row["dropped"] = true;   // a lost frame: the features are the last seen
    // the command, of the kind the law gives
    if (c.tcp_step.size()) {
      row["tcp_step"] = Vector(c.tcp_step);
    } else {
      row["twist_E"] = Vector(c.twist_E);
    }
    rows.push_back(row);
  }
  return rows;
}

namespace {

// what a build is made from (CMake's folders, models, figure scripts, tests)
constexpr const char* kSourceFolders =
    "CMakeLists.txt cmake geometry config controllers perception harness bench benchmarks models scripts specs tests";

// asked of git once per process: sweeps write many records
const Json& Build() {
  static const Json build = BuildInfoOf(SERVOBENCH_SOURCE_DIR);
  return build;
}

}  // namespace

Json BuildInfoOf(const std::string& source) {
  const std::string git = "git -C '" + source + "' ";
  const std::string commit = Command(git + "rev-parse HEAD 2>/dev/null");
  if (commit.empty()) return Json{{"commit", "unknown"}, {"dirty", false}, {"diff_hash", ""}, {"id", "unknown"}};
  // the tracked files' changes, and every untracked, not ignored file in the folders a
  // build is made from (a new scenario or law is untracked until committed); scratch
  // files elsewhere (results, notes) are not part of the build
  std::string state = Command(git + "diff HEAD --no-ext-diff 2>/dev/null");
  bool dirty = !Command(git + "status --porcelain --untracked-files=no 2>/dev/null").empty();
  std::istringstream untracked(Command(git + "ls-files --others --exclude-standard -- " + kSourceFolders +
                                       " 2>/dev/null"));
  for (std::string file; std::getline(untracked, file);) {
    std::ifstream in(source + "/" + file, std::ios::binary);
    state += "\nuntracked " + file + "\n" +
             std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    dirty = true;
  }
  const std::string hash = dirty ? StableHash(state) : "";
  return Json{{"commit", commit}, {"dirty", dirty}, {"diff_hash", hash},
              {"id", dirty ? commit + "-dirty-" + hash : commit}};
}

const Json& BuildInfo() { return Build(); }

nlohmann::json RunMetadata(const Renderer& renderer) {
  const Json& build = Build();
  const std::string commit = build["dirty"].get<bool>() ? build["commit"].get<std::string>() + "-dirty"
                                                        : build["commit"].get<std::string>();
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  char started[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(started, sizeof(started), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  Json metadata = {
      {"git_commit", commit},
      {"build", build},
      {"servobench_version", SERVOBENCH_VERSION},
      {"mujoco_version", MujocoVersion()},
      {"gl",
       {{"egl_platform", renderer.egl_platform()},
        {"vendor", renderer.gl_vendor()},
        {"renderer", renderer.gl_renderer()},
        {"version", renderer.gl_version()}}},
      {"machine",
       {{"hostname", host}, {"cpu", CpuModel()}, {"cores", std::thread::hardware_concurrency()}}},
      {"started_utc", started},
  };
  // every plug-in that was loaded, and which file exactly
  if (!LoadedPlugins().empty()) metadata["plugins"] = LoadedPlugins();
  return metadata;
}

nlohmann::json RunRecordJson(const EpisodeConfig& config, const EpisodeRecord& record,
                             const Renderer& renderer, bool with_trace) {
  nlohmann::json j = {
      {"schema", "servobench.run/2"},
      {"config", EpisodeConfigToJson(config)},
      {"metadata", RunMetadata(renderer)},
      {"metrics", MetricsToJson(record.metrics)},
      {"timings", TimingsToJson(record.metrics)},
  };
  j["metadata"].update(record.metadata);   // how the episode ran (an external law's containment)
  // what the scenario recorded of its own: desired features, calibrations, the start as
  // drawn, projection matrices
  for (auto it = record.details.begin(); it != record.details.end(); ++it) j[it.key()] = it.value();
  if (with_trace) j["trace"] = TraceToJson(record.trace);
  return j;
}

AtomicFileWriter::AtomicFileWriter(const std::string& path, bool durable) : path_(path), durable_(durable) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // the host too: tasks on two nodes of a shared file system may have one pid
  char host[256] = "";
  gethostname(host, sizeof(host) - 1);
  tmp_ = (target.parent_path() / (".tmp-" + target.filename().string() + "-" + host + "-" + std::to_string(getpid())))
             .string();
  fd_ = open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw EnvironmentError("cannot write '" + tmp_ + "': " + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    close(fd_);
    std::remove(tmp_.c_str());
  }
}

void AtomicFileWriter::Fail(const char* what, int error) {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  std::remove(tmp_.c_str());
  throw EnvironmentError(std::string("cannot ") + what + " '" + tmp_ + "': " + std::strerror(error));
}

void AtomicFileWriter::Write(std::string_view text) {
  buffer_.append(text);
  if (buffer_.size() >= (size_t{1} << 20)) Flush();
}

void AtomicFileWriter::Flush() {
  for (size_t done = 0; done < buffer_.size();) {
    const ssize_t n = write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail("write", n == 0 ? ENOSPC : errno);
    done += static_cast<size_t>(n);
  }
  buffer_.clear();
}

void AtomicFileWriter::Commit() {
  namespace fs = std::filesystem;
  Flush();
  if (durable_ && fsync(fd_) != 0) Fail("sync", errno);
  const int fd = fd_;
  fd_ = -1;
  if (close(fd) != 0) {
    const int error = errno;
    std::remove(tmp_.c_str());
    throw EnvironmentError("cannot write '" + tmp_ + "': " + std::strerror(error));
  }
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw EnvironmentError("cannot rename '" + tmp_ + "' to '" + path_ + "': " + ec.message());
  }
  if (durable_) {   // the rename itself: the folder's entry
    const fs::path parent = fs::path(path_).parent_path();
    const int dir = open(parent.empty() ? "." : parent.c_str(), O_RDONLY | O_CLOEXEC);
    if (dir >= 0) {
      fsync(dir);
      close(dir);
    }
  }
}

void WriteFileAtomically(const std::string& path, const std::string& text, bool durable) {
  AtomicFileWriter file(path, durable);
  file.Write(text);
  file.Commit();
}

}  // namespace servobench
