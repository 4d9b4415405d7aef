// servobench summary: DIR/summary.json rebuilt from its records.

#include <cstdio>
#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/summary.h"
#include "bench/sweep.h"

namespace servobench {
namespace {

struct SummaryCommand {
  std::string dir, pool;
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"summary", "Rebuild DIR/summary.json from its records",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto c = std::make_shared<SummaryCommand>();
       command->add_option("dir", c->dir, "sweep output folder")->required();
       command->add_option("--pool", c->pool,
                           "print rows pooled over this field of the groups (e.g. calibration, task, perturbation)");
       shared.AddPluginOptions(command);
       shared.AddMaxEpisodes(command);
       return [c, &shared] {
         const nlohmann::json head = RebuildSummary(c->dir, shared.max_episodes);
         // pooled rows take their medians from the episodes, which only the file holds whole
         std::printf("%s", SummaryTable(c->pool.empty() ? head : ReadSummaryFile(c->dir), c->pool).c_str());
         std::printf("wrote %s/summary.json\n", c->dir.c_str());
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
