// servobench slurm: a sweep as a Slurm job array of shards and a summary job after it.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/slurm.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"slurm", "Run a sweep on a Slurm cluster: a job array of shards and a summary job after it (sbatch)",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto slurm = std::make_shared<SlurmOptions>();
       command->add_option("spec", slurm->spec, "sweep spec (JSON, format 1; default: the embedded spec)");
       command->add_option("--out", slurm->out_dir, "output folder on a file system every node sees")->required();
       command->add_option("--tasks", slurm->tasks, "array tasks, one shard each (default: min(episodes, 32))");
       command->add_option("--max-concurrent", slurm->max_concurrent, "tasks running at once (%M; default: no limit)");
       command->add_option("--cpus-per-task", slurm->cpus_per_task, "CPUs (workers) per task (default 1)");
       command->add_option("--partition", slurm->partition, "sbatch --partition");
       command->add_option("--time", slurm->time, "sbatch --time, per task");
       command->add_option("--summary-time", slurm->summary_time,
                           "sbatch --time of the summary job (default: none given)");
       command->add_option("--sbatch-arg", slurm->sbatch_args,
                           "one more sbatch option for both jobs, e.g. --sbatch-arg=--account=A "
                           "--sbatch-arg=--mem=4G; repeat it");
       command->add_option("--setup", slurm->setup,
                           "a shell line both jobs run before servobench, e.g. --setup 'module load mujoco'; repeat it");
       command->add_flag("--dry-run", slurm->dry_run,
                         "write the spec and scripts into DIR and print them with the commands that submit them; "
                         "submit nothing");
       command->add_flag("--reuse-other-builds", slurm->reuse_other_builds,
                         "rerun onto records that another build wrote (passed on to the tasks)");
       shared.AddPluginOptions(command);
       shared.AddMaxEpisodes(command);
       shared.AddCommandOptions(command);
       return [slurm, &shared] {
         slurm->max_episodes = shared.max_episodes;
         RunSlurmCommand(*slurm);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
