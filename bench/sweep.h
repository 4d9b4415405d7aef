#pragma once
// `servobench sweep`: every episode of a spec, in N worker processes (each with its own
// renderer, started once), one record per episode named by the hash of its resolved
// configuration, in either layout of record_store.h. Records that exist are skipped, so a
// killed sweep resumes; --force recomputes. A resume onto records of another build (see
// BuildInfo) is refused unless reuse_other_builds, and so is a folder of another spec (its
// spec.json, or records of no episode of this spec) unless --force starts it over.
// `--shard i/N` runs a deterministic slice. A sweep holds DIR/.lock (exclusively; the
// shards of one cluster run share it, each holding DIR/.lock-shard-i-of-N), so two sweeps
// never run one episode into one folder at once.

#include <functional>
#include <map>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "bench/record_store.h"
#include "bench/sweep_spec.h"

namespace servobench {

struct SweepOptions {
  std::string spec;          // path; empty: the embedded default spec
  std::string out_dir;
  int jobs = 0;              // worker processes; 0: DefaultJobs()
  int shard_index = 0;       // --shard i/N: episodes with index % N == i
  int shard_count = 1;
  bool force = false;
  bool reuse_other_builds = false;   // resume onto records another build wrote
  bool quiet = false;        // no progress lines
  RecordLayout layout = RecordLayout::kFiles;
  bool write_summary = true;   // false: the records only (a cluster task; one job summarises)
  bool print_table = true;     // the summary's table on stdout at the end (SummaryTable)
  bool retry_crashed = false;  // run every crashed episode again (SIGKILLed ones are anyway, once)
  int64_t max_episodes = kDefaultMaxEpisodes;   // a larger spec is refused (sweep_spec.h)
};

/// The CPUs this process may use: inside a Slurm allocation the task's
/// (SLURM_CPUS_PER_TASK), else those of its CPU affinity mask, not the node's core count.
int DefaultJobs();

/// Parses "i/N" (0 ≤ i < N); throws UsageError.
void ParseShard(const std::string& text, int* index, int* count);

/// Runs the sweep and writes DIR/spec.json, the records and DIR/summary.json.
void RunSweep(const SweepOptions& options);

/// Rebuilds DIR/summary.json from DIR/spec.json and the records in either layout (also
/// after the shards of a cluster run), with a warning naming records of no episode of the
/// spec; extra_metadata goes into its metadata. It streams: the spec's episodes as it
/// expands, the records one at a time, the episodes list as it is written (10^5 records in
/// a few hundred MB: servobench bench, BM_Summary). Returns the summary without its
/// episodes list (the file has it).
nlohmann::json RebuildSummary(const std::string& dir, int64_t max_episodes = kDefaultMaxEpisodes,
                              const nlohmann::json& extra_metadata = nlohmann::json::object());

/// What a sweep folder (either layout) holds for the episodes of spec's shard i of N: the
/// episodes with a whole record, how many of them each build other than this one wrote, and
/// the crashed ones (whether each may run again, a SIGKILL's); besides, the records of no
/// episode of the spec at all (another spec's, another code version's).
struct RecordedEpisodes {
  std::set<std::string> ids;
  std::map<std::string, int> other_builds;
  std::map<std::string, bool> crashed;   // id → retryable
  std::set<std::string> foreign;
  std::string foreign_example;           // where the first foreign record is
};
RecordedEpisodes ScanRecords(const std::string& dir, const SweepSpec& spec, int shard_index = 0, int shard_count = 1);

/// A sweep never silently mixes builds: records of another build are a UsageError
/// naming both (command: "sweep", "slurm").
void RefuseOtherBuilds(const RecordedEpisodes& recorded, const std::string& dir, const std::string& command);

/// DIR/spec.json of a sweep folder; EnvironmentError when missing or not JSON.
nlohmann::json LoadSweepFolderSpec(const std::string& dir);

/// The build that wrote a record: metadata.build.id, or for records older than it the
/// git commit they name ("unknown" when they name none).
std::string RecordBuild(const nlohmann::json& record);

/// The code version that enters every episode's identity.
std::string CodeVersion();

}  // namespace servobench
