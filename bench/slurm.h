#pragma once
// `servobench slurm SPEC --out DIR [--tasks N] [--max-concurrent M] [--cpus-per-task C]
// [--partition P] [--time T] [--summary-time T] [--sbatch-arg ARG]... [--setup LINE]...
// [--dry-run]`: runs a sweep on a Slurm cluster. It writes two
// sbatch scripts under DIR/slurm/: a job array whose task i runs
// `servobench sweep DIR/spec.json --out DIR --shard i/N --layout jsonl --no-summary`
// (SLURM_ARRAY_TASK_ID; at most M at once, "%M"; a log per task in DIR/slurm/logs), and a
// summary job that runs `servobench summary DIR` once every task has ended
// (--dependency=afterany). It submits both unless --dry-run, which writes the spec and
// both scripts all the same and prints them with the two sbatch commands that submit them.
// A rerun into the same DIR submits only the shards that still have episodes without a
// record, with the same N; when none has, it only rebuilds the summary.

#include <cstdint>
#include <string>
#include <vector>

#include "bench/sweep_spec.h"

namespace servobench {

struct SlurmOptions {
  std::string spec;            // path; empty: the embedded default spec
  std::string out_dir;         // shared by every node: records, logs, scripts
  int tasks = 0;               // array tasks (shards); 0: as before in DIR, else min(episodes, 32)
  int max_concurrent = 0;      // "%M": tasks running at once; 0: no limit
  int cpus_per_task = 1;       // each task's workers (-j follows SLURM_CPUS_PER_TASK)
  std::string partition, time; // passed to sbatch when given (time: each array task's)
  std::string summary_time;    // the summary job's --time (it only reads records); empty: none given
  std::vector<std::string> sbatch_args;   // more #SBATCH lines for both jobs: --account=A, --mem=4G, --gres=…
  std::vector<std::string> setup;         // shell lines run before servobench in both jobs (module load …)
  bool dry_run = false;
  bool reuse_other_builds = false;   // rerun onto records of another build (the tasks' sweep too)
  int64_t max_episodes = kDefaultMaxEpisodes;   // passed on to the tasks and the summary job
};

void RunSlurmCommand(const SlurmOptions& options);

}  // namespace servobench
