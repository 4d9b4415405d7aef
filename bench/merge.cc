#include "bench/merge.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "bench/run_record.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "harness/errors.h"

namespace servobench {
namespace fs = std::filesystem;

int RunMergeCommand(const std::vector<std::string>& dirs, const std::string& out_dir, RecordLayout layout,
                    int64_t max_episodes) {
  if (dirs.empty()) throw UsageError("merge: no sweep folders given");
  if (out_dir.empty()) throw UsageError("merge: --out is required");
  const fs::path out(out_dir);
  if (fs::exists(out) && !(fs::is_directory(out) && fs::is_empty(out))) {
    throw UsageError("merge: '" + out_dir + "' exists; merge into a new folder");
  }
  const nlohmann::json spec = LoadSweepFolderSpec(dirs.front());
  for (const std::string& d : dirs) {
    if (fs::weakly_canonical(d) == fs::weakly_canonical(out)) throw UsageError("merge: --out is one of the inputs");
    if (LoadSweepFolderSpec(d) != spec) {
      throw UsageError("merge: '" + d + "' is a sweep of another spec than '" + dirs.front() + "'");
    }
  }
  // a folder's spec that no longer parses is refused here
  const SweepSpec parsed = ParseSweepSpec(spec, CodeVersion(), max_episodes);
  std::set<std::string> in_spec;
  for (const SweepEpisode& e : parsed.episodes) in_spec.insert(e.id);
  int foreign = 0;
  std::string first_foreign;

  // first pass: every episode's outcome agrees wherever it was recorded
  std::map<std::string, std::pair<std::string, std::string>> seen;   // id → (outcome hash, where)
  for (const std::string& d : dirs) {
    ForEachRecord(d, [&](nlohmann::json&& r, const std::string& where) {
      if (!r.contains("id") || !r["id"].is_string()) throw UsageError("merge: a record without an id at '" + where + "'");
      if (!in_spec.count(r["id"].get<std::string>())) {   // another spec's: not copied
        if (foreign++ == 0) first_foreign = where;
        return;
      }
      const std::string hash = StableHash(RecordOutcome(r).dump());
      const auto [it, fresh] = seen.emplace(r["id"].get<std::string>(), std::make_pair(hash, where));
      if (!fresh && it->second.first != hash) {
        throw UsageError("merge: two records of episode " + it->first + " differ: '" + it->second.second +
                         "' and '" + where + "'");
      }
    });
  }
  // second pass: written into a temporary folder that becomes out only when whole
  const fs::path tmp = out.parent_path() / (".tmp-merge-" + out.filename().string() + "-" + std::to_string(getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  int written = 0;
  try {
    fs::create_directories(tmp);
    WriteFileAtomically((tmp / "spec.json").string(), spec.dump(2) + "\n");
    RecordWriter writer(tmp, layout, "merged", /*durable=*/false);   // the rename below is what commits it
    std::map<std::string, bool> done;
    for (const std::string& d : dirs) {
      ForEachRecord(d, [&](nlohmann::json&& r, const std::string&) {
        const std::string id = r["id"].get<std::string>();
        if (done[id] || !in_spec.count(id)) return;
        done[id] = true;
        writer.Write(id, r);
        ++written;
      });
    }
    RebuildSummary(tmp.string(), max_episodes);
    if (fs::exists(out)) fs::remove(out);
    fs::rename(tmp, out);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    throw EnvironmentError(std::string("merge: ") + e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  if (foreign > 0) {
    std::fprintf(stderr, "merge: warning: left out %d record%s of no episode of the spec (first: '%s')\n", foreign,
                 foreign == 1 ? "" : "s", PrintableText(first_foreign).c_str());
  }
  return written;
}

}  // namespace servobench
