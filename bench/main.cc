// servobench: the command line, built from the subcommands that register themselves
// (bench/commands/, one file each) after the plug-ins it names are loaded. Exceptions
// become one line on stderr and an exit code: 2 for usage errors (bad spec, unknown name,
// out-of-range value), 3 for environment errors (missing model, no EGL, unwritable
// output), 4 for anything else (a bug).

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "bench/commands/subcommand.h"
#include "bench/plugins.h"
#include "controllers/external.h"
#include "harness/errors.h"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitEnvironment = 3;
constexpr int kExitInternal = 4;

// The plug-ins the command line names as `--plugin PATH` or `--plugin=PATH`, loaded before
// the command line is built, so that their laws, scenarios and flags are in it; the rest
// of what --plugin takes is loaded once it is parsed, as before
void LoadNamedPlugins(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--plugin" && i + 1 < argc) {
      servobench::LoadPlugin(argv[++i]);
    } else if (arg.rfind("--plugin=", 0) == 0) {
      servobench::LoadPlugin(arg.substr(9));
    }
  }
}

// runs f, its exceptions as one line and an exit code
template <typename F>
int Guarded(F f) {
  try {
    return f();
  } catch (const servobench::UsageError& e) {   // and ConfigError: the user's input
    std::fprintf(stderr, "servobench: %s\n", e.what());
    return kExitUsage;
  } catch (const servobench::EnvironmentError& e) {
    std::fprintf(stderr, "servobench: %s\n", e.what());
    return kExitEnvironment;
  } catch (const std::exception& e) {
    // a bug, still one line and an exit code rather than an abort
    std::fprintf(stderr, "servobench: internal error: %s\n", servobench::PrintableText(e.what()).c_str());
    return kExitInternal;
  }
}

}  // namespace

int main(int argc, char** argv) {
  // one episode at a time per process, one process per core: OpenCV's own worker threads
  // (TBB) only contend with the other workers for the cores (measured: 6% of a rendered
  // episode of the default scenario in TBB and sched_yield). An explicit OPENCV_FOR_THREADS_NUM wins.
  if (!std::getenv("OPENCV_FOR_THREADS_NUM")) cv::setNumThreads(0);
  if (const int failed = Guarded([&] {
        LoadNamedPlugins(argc, argv);
        return 0;
      })) {
    return failed;
  }

  CLI::App app{"servobench: a benchmark harness for stereo visual servoing on MuJoCo"};
  app.require_subcommand(1);
  servobench::SharedOptions shared;
  std::vector<std::pair<CLI::App*, servobench::SubcommandRun>> commands;
  try {
    for (const servobench::Subcommand& s : servobench::Subcommands().entries()) {
      CLI::App* command = app.add_subcommand(s.name, s.description);
      commands.emplace_back(command, s.setup(command, shared));
    }
  } catch (const CLI::ConstructionError& e) {
    // a flag a plug-in's law or scenario defines that a subcommand has already (or a bad name)
    std::fprintf(stderr, "servobench: the command line cannot be built: %s (a plug-in's flag?)\n",
                 servobench::PrintableText(e.what()).c_str());
    return kExitUsage;
  } catch (const servobench::UsageError& e) {   // a flag under a name another already has
    std::fprintf(stderr, "servobench: the command line cannot be built: %s\n", servobench::PrintableText(e.what()).c_str());
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "servobench: %s (see --help)\n", servobench::PrintableText(e.what()).c_str());
    return kExitUsage;
  }

  return Guarded([&] {
    servobench::SetPluginPolicy(shared.plugins, shared.allow_plugins);
    servobench::SetCommandPolicy(shared.commands, shared.allow_commands);
    for (const std::string& p : shared.plugins) servobench::LoadPlugin(p);   // loaded ones are skipped
    for (const auto& [command, run] : commands) {
      if (command->parsed()) return run();
    }
    return 0;
  });
}
