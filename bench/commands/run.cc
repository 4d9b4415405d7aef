// servobench run: one episode and its record.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/describe_command.h"
#include "bench/run_command.h"
#include "harness/errors.h"
#include "harness/scenario.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"run", "Run one servoing episode and write its record (JSON)",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto run = std::make_shared<RunCommandOptions>();
       command->add_option("--from", run->from,
                           "replay the configuration of a run or sweep-episode record (flags below override it)");
       command->add_option("--scenario", run->scenario,
                           "a scenario (listed below; default: the record's, else " + std::string(kDefaultScenario) + ")");
       command->add_option("--controller", run->controller,
                           "a law of the kind the scenario takes (listed below; default: the scenario's)");
       command->footer([] { return RegistryOverview(); });
       command->add_option("--param", run->params,
                           "PATH=VALUE: set any field of the configuration, e.g. controller.angle_unit=rad, "
                           "scenario_params.start.rotation_deg=30, episode.timeout_s=20 (repeatable)");
       // the flag aliases the episode, the laws and the scenarios define (config/flag_alias.h),
       // a plug-in's among them: plug-ins are loaded before the command line is built
       for (const FlagAlias& flag : RunFlags()) {
         std::vector<std::string>& values = run->flags[flag.name];
         if (flag.arity == 0) {
           command->add_flag_callback(flag.name, [&values] { values = {"true"}; }, flag.help);
         } else {
           command->add_option(flag.name, values, flag.help)->expected(flag.arity);
         }
       }
       command->add_option("--video", run->video, "record both views with features drawn (.avi)");
       command->add_option("--out", run->out, "the run record (JSON)")->required();
       shared.AddPluginOptions(command);
       shared.AddCommandOptions(command);
       return [run, &shared] {
         if (shared.commands.size() > 1) throw UsageError("run: give --command once");
         if (!shared.commands.empty()) run->command = shared.commands.front();
         for (auto it = run->flags.begin(); it != run->flags.end();) {
           it = it->second.empty() ? run->flags.erase(it) : ++it;
         }
         RunRunCommand(*run);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
