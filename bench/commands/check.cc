// servobench check: a twist law's set-up checks before a suite run.

#include <memory>

#include "bench/check_command.h"
#include "bench/commands/subcommand.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"check",
     "A twist law's set-up checks before a suite run: zero twist and holding at the goal, the restoring direction "
     "along and about each axis; exit 1 when one fails",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto check = std::make_shared<CheckOptions>();
       command->add_option("--controller", check->controller, "the law: its name or a spec's controller entry (JSON)")
           ->required();
       command->add_option("--scenario", check->scenario, "free_camera (default), dots, poster or clutter");
       command->add_flag("--ideal", check->ideal, "ideal perception (the law alone) instead of rendered images");
       shared.AddPluginOptions(command);
       shared.AddCommandOptions(command);
       return [check] { return RunCheckCommand(*check); };
     }});

}  // namespace
}  // namespace servobench
