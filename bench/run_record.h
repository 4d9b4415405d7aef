#pragma once
// JSON for run records (schema "servobench.run/2", documented in docs/command-line.md): the
// episode's configuration (EpisodeConfigToJson), run metadata, metrics, what the scenario
// recorded of its own and the per-cycle trace.

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "harness/episode.h"

namespace servobench {

class Renderer;

/// How long it took (differs run to run).
nlohmann::json TimingsToJson(const EpisodeMetrics& metrics);
nlohmann::json TraceToJson(const std::vector<CycleRecord>& trace);

/// The build that is running: {commit, dirty, diff_hash (FNV-1a of `git diff HEAD` and of
/// every untracked source file, name and content), id}: id is the commit, or
/// "<commit>-dirty-<diff_hash>" for a tree with uncommitted changes or untracked source
/// files, so two different uncommitted states are two builds.
const nlohmann::json& BuildInfo();
/// The same of any git checkout (BuildInfo: this executable's source folder, once).
nlohmann::json BuildInfoOf(const std::string& source_dir);

/// Git commit of the source tree (with "-dirty" when it has uncommitted changes), the
/// build (BuildInfo), the versions, the GL renderer and the machine.
nlohmann::json RunMetadata(const Renderer& renderer);

/// The whole record of one run.
nlohmann::json RunRecordJson(const EpisodeConfig& config, const EpisodeRecord& record,
                             const Renderer& renderer, bool with_trace = true);

/// Writes text to path through a temporary file and a rename: all or nothing, and (durable)
/// on the disk before the rename, so that a crash of the machine leaves the old file or the
/// new one, never an empty one. Errors name the file and the system's reason (errno).
void WriteFileAtomically(const std::string& path, const std::string& text, bool durable = true);

/// A file written in pieces that is whole at its path or not there: written beside it
/// (.tmp-NAME-HOST-PID), then synced and renamed by Commit(); what fails (a full disk) is
/// an EnvironmentError naming the file and errno's text, and the file beside it is
/// removed, as it is when the writer is destroyed without Commit().
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path, bool durable = true);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void Write(std::string_view text);   // buffered: written by the MiB
  void Commit();

 private:
  void Flush();
  [[noreturn]] void Fail(const char* what, int error);

  std::string path_, tmp_;
  bool durable_;
  int fd_ = -1;
  std::string buffer_;
};

}  // namespace servobench
