// servobench merge: sweep folders of one spec into a new folder.

#include <cstdio>
#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/merge.h"
#include "bench/record_store.h"

namespace servobench {
namespace {

struct MergeCommand {
  std::vector<std::string> dirs;
  std::string out, layout = "files";
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"merge", "Merge sweep folders of one spec into a new folder (refuses records of one episode that differ)",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto c = std::make_shared<MergeCommand>();
       command->add_option("dirs", c->dirs, "sweep output folders")->required();
       command->add_option("--out", c->out, "the new folder")->required();
       command->add_option("--layout", c->layout, "files (default) | jsonl");
       shared.AddPluginOptions(command);
       shared.AddMaxEpisodes(command);
       return [c, &shared] {
         const int n = RunMergeCommand(c->dirs, c->out, ParseRecordLayout(c->layout), shared.max_episodes);
         std::printf("merged %d records into %s\n", n, c->out.c_str());
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
