#pragma once
// `servobench run`: one episode, its record written as JSON (and optionally a video).
// The episode comes from the scenario's and the law's defaults, a record's configuration
// (--from), the flag aliases (the episode's, the law's, the scenario's: defined next to
// each, config/flag_alias.h), and --param overrides of any described field, in that order.

#include <map>
#include <string>
#include <vector>

#include "config/flag_alias.h"
#include "harness/episode.h"

namespace servobench {

struct RunCommandOptions {
  std::string from;              // a record (run or sweep episode) whose configuration to replay
  std::string scenario;          // empty: the record's, else the default scenario
  std::string controller;
  std::string command;           // external: the law's command (allowed: it is on the command line)
  // the flag aliases given (RunFlags()), by name: their values
  std::map<std::string, std::vector<std::string>> flags;
  std::vector<std::string> params;   // "path=value" over the configuration's JSON
  std::string video;
  std::string out;
};

/// Every flag alias `run` offers: the episode's, then every registered law's and
/// scenario's, each name once (names that several define mean the same thing).
std::vector<FlagAlias> RunFlags();

/// Turns the command line into an episode configuration; throws UsageError or ConfigError.
EpisodeConfig EpisodeConfigFromOptions(const RunCommandOptions& options);

/// Runs and writes the record; prints a one-line summary on stdout.
void RunRunCommand(const RunCommandOptions& options);

}  // namespace servobench
