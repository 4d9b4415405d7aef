// servobench sweep: every episode of a spec, in worker processes, into a folder.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/record_store.h"
#include "bench/sweep.h"

namespace servobench {
namespace {

struct SweepCommand {
  SweepOptions sweep;
  std::string shard;
  std::string layout = "files";
  bool no_summary = false;
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"sweep", "Run every episode of a sweep spec (default: the embedded Cervera 2D vs 3D spec)",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto c = std::make_shared<SweepCommand>();
       command->add_option("spec", c->sweep.spec, "sweep spec (JSON, format 1)");
       command->add_option("--out", c->sweep.out_dir, "output folder")->required();
       command->add_option("-j,--jobs", c->sweep.jobs,
                           "worker processes (default: the CPUs this process may use: SLURM_CPUS_PER_TASK, "
                           "else its CPU affinity)");
       command->add_option("--shard", c->shard, "i/N: run the episodes whose index % N == i");
       command->add_flag("--force", c->sweep.force, "recompute episodes that already have a record");
       command->add_flag("--reuse-other-builds", c->sweep.reuse_other_builds,
                         "resume onto records that another build (commit or uncommitted change) wrote");
       command->add_flag("--quiet", c->sweep.quiet, "no progress lines");
       command->add_option("--layout", c->layout,
                           "records as files (default: episodes/<id>.json) | jsonl (records/<shard>.jsonl, "
                           "one line per episode: for clusters)");
       command->add_flag("--no-summary", c->no_summary, "write the records only (a cluster task; summary DIR later)");
       command->add_flag("--retry-crashed", c->sweep.retry_crashed,
                         "run crashed episodes again (those a SIGKILL ended, the OOM killer's, run again anyway, once)");
       shared.AddPluginOptions(command);
       shared.AddMaxEpisodes(command);
       shared.AddCommandOptions(command);
       return [c, &shared] {
         if (!c->shard.empty()) ParseShard(c->shard, &c->sweep.shard_index, &c->sweep.shard_count);
         c->sweep.layout = ParseRecordLayout(c->layout);
         c->sweep.write_summary = !c->no_summary;
         c->sweep.max_episodes = shared.max_episodes;
         RunSweep(c->sweep);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
