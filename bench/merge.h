#pragma once
// `servobench merge DIR... --out OUT [--layout files|jsonl]`: the union of several sweep
// folders of one spec (the shards of a cluster run, say) into a new folder, with its
// summary. Folders of different specs, or two records of one episode whose outcomes differ
// (RecordOutcome: another build, another machine), are refused with one line, and nothing
// is left behind. Records of one episode that agree are kept once; records of no episode
// of the spec are left out, with a warning.

#include <string>
#include <vector>

#include "bench/record_store.h"
#include "bench/sweep_spec.h"

namespace servobench {

/// Returns the number of records written.
int RunMergeCommand(const std::vector<std::string>& dirs, const std::string& out_dir, RecordLayout layout,
                    int64_t max_episodes = kDefaultMaxEpisodes);

}  // namespace servobench
