#pragma once
// Where a sweep folder keeps its episode records, in either of two layouts, both read by
// everything that reads records (sweep's resume, summary, merge):
//   files  DIR/episodes/<id>.json: one file per episode, written through a rename;
//   jsonl  DIR/records/<task>.jsonl: each task (shard) appends one line per episode,
//          flushed as it ends, so that 10^5-10^6 episodes are a few files on a parallel
//          file system instead of as many metadata operations.
// A task killed while appending leaves a torn last line: readers skip it, and the next
// writer of that file cuts it off before it appends, so its episode simply runs again.

#include <filesystem>
#include <functional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace servobench {

enum class RecordLayout { kFiles, kJsonLines };

/// "files" or "jsonl"; anything else is a UsageError.
RecordLayout ParseRecordLayout(const std::string& name);

/// The JSON Lines file of shard i of N: "shard-<i>-of-<N>".
std::string ShardTaskName(int shard_index, int shard_count);

/// Calls visit(record, where) for every record under dir, both layouts, in a fixed order
/// (episodes/*.json by name, then records/*.jsonl by name, line by line); where names the
/// file (and line). A torn last line of a .jsonl file is skipped, and so is a record file
/// that is not a whole record (zero bytes, torn), with a warning naming it: its episode
/// counts as missing. Any other record that is not valid JSON is an EnvironmentError
/// naming its file and line.
/// keep: the top-level keys to parse into record; a record written by RecordText is read
/// only up to them (much faster for 10^5 records); nullptr: all.
void ForEachRecord(const std::filesystem::path& dir,
                   const std::function<void(nlohmann::json&& record, const std::string& where)>& visit,
                   const std::set<std::string>* keep = nullptr);

/// A record as written: compact (indent -1) or indented, led by the keys summaries and
/// resumes read (schema, id, index, metrics, metadata), so that they can stop there.
std::string RecordText(const nlohmann::json& record, int indent);

/// A record without what differs from run to run (timings, metadata: host, date, build):
/// two records of one episode must agree on the rest.
nlohmann::json RecordOutcome(const nlohmann::json& record);

/// Appends (jsonl) or writes (files) records into dir.
class RecordWriter {
 public:
  /// jsonl: DIR/records/<task>.jsonl, opened for appending at the first Write (after
  /// whatever rewrote it, --force's removals), first cutting off a torn last line.
  /// Throws EnvironmentError when the folder or file cannot be written.
  /// durable: each jsonl line is also fdatasync'ed, each file synced before its rename (a
  /// sweep's default; a synthetic benchmark's many tiny records skip it).
  RecordWriter(const std::filesystem::path& dir, RecordLayout layout, const std::string& task, bool durable = true);
  ~RecordWriter();
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;

  /// One record, whole or not at all as far as readers can tell: a file through a rename,
  /// or one line written by one write(2) and flushed to the file system.
  void Write(const std::string& id, const nlohmann::json& record);

 private:
  void Open();

  std::filesystem::path dir_;
  RecordLayout layout_;
  bool durable_;
  std::filesystem::path path_;   // jsonl: the task's file
  int fd_ = -1;
};

/// Removes the records of these episodes from dir, in both layouts (what --force reruns):
/// record files are deleted, .jsonl files rewritten without those lines.
void RemoveRecords(const std::filesystem::path& dir, const std::set<std::string>& ids);

}  // namespace servobench
