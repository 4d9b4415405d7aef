#include "bench/commands/subcommand.h"

namespace servobench {

void SharedOptions::AddPluginOptions(CLI::App* command) {
  command->add_option("--plugin", plugins, "load a plug-in (a shared library, harness/plugin.h) first (repeatable)");
  command->add_flag("--allow-plugins", allow_plugins, "load the plug-ins a spec or sweep folder names");
}

void SharedOptions::AddCommandOptions(CLI::App* command) {
  command->add_option("--command", commands, "the external law's command (run: sets it; sweep, slurm: allows the spec's)");
  command->add_flag("--allow-commands", allow_commands, "run the external laws' commands a spec or record names");
}

void SharedOptions::AddMaxEpisodes(CLI::App* command) {
  command->add_option("--max-episodes", max_episodes,
                      "refuse a spec that expands to more episodes than this (default " +
                          std::to_string(kDefaultMaxEpisodes) + ")");
}

Registry<Subcommand>& Subcommands() {
  static auto* registry = new Registry<Subcommand>("subcommand");
  return *registry;
}

}  // namespace servobench
