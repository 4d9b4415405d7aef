// servobench describe: the registries (scenarios, laws, metrics), or one's parameters.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/describe_command.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"describe", "List the scenarios, laws and metrics, or one's parameters (path, type, default, doc)",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto name = std::make_shared<std::string>();
       command->add_option("name", *name, "a scenario, a law, 'episode' or 'metrics'");
       shared.AddPluginOptions(command);
       return [name] {
         RunDescribeCommand(*name);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
