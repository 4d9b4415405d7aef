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
       auto as_json = std::make_shared<bool>(false);
       command->add_option("name", *name, "a scenario, a law, 'episode' or 'metrics'");
       command->add_flag("--json", *as_json,
                         "every declaration as JSON (scenarios with their parameters and metrics, laws, metrics, the "
                         "episode's parameters), or the named one's: what scripts read");
       shared.AddPluginOptions(command);
       return [name, as_json] {
         RunDescribeCommand(*name, *as_json);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
