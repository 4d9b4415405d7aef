#pragma once
// The command line's subcommands. Each is one file here that registers itself, as a law
// or a scenario does: its name, one line of help, and a setup that declares its options on
// its CLI11 App and returns what runs it. main.cc loads the plug-ins `--plugin` names
// first, then builds the command line from the registry, so that a plug-in's laws,
// scenarios and their flags appear in --help and describe.
//
//   [[maybe_unused]] const bool kRegistered = Subcommands().Register({"hello", "Say hello",
//       [](CLI::App* command, SharedOptions&) -> SubcommandRun {
//         auto name = std::make_shared<std::string>();
//         command->add_option("name", *name, "who")->required();
//         return [name] { std::printf("hello %s\n", name->c_str()); return 0; };
//       }});
//
// What a setup declares lives as long as the run it returns (a shared_ptr it captures):
// the options are parsed after every setup has run.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/sweep_spec.h"
#include "config/registry.h"

namespace servobench {

/// The options several subcommands share, read by main once the command line is parsed.
struct SharedOptions {
  std::vector<std::string> plugins;
  bool allow_plugins = false;
  std::vector<std::string> commands;
  bool allow_commands = false;
  int64_t max_episodes = kDefaultMaxEpisodes;

  /// --plugin, --allow-plugins: a command that may meet a law or scenario from a plug-in.
  void AddPluginOptions(CLI::App* command);
  /// --command, --allow-commands: a command that may start an external law.
  void AddCommandOptions(CLI::App* command);
  /// --max-episodes: a command that expands a spec.
  void AddMaxEpisodes(CLI::App* command);
};

/// A parsed subcommand's run: its exit code. Errors are exceptions (main.cc's exit codes).
using SubcommandRun = std::function<int()>;

struct Subcommand {
  std::string name;
  std::string description;
  std::function<SubcommandRun(CLI::App* command, SharedOptions& shared)> setup;
};

/// Every subcommand, each registered from its file.
Registry<Subcommand>& Subcommands();

}  // namespace servobench
