// servobench figures: run records or a sweep drawn as PNG.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/figures_command.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"figures",
     "Draw run records (Cervera et al.'s Fig. 6/7, the head scenarios' phases) or a sweep's success and "
     "convergence against gain (PNG)",
     [](CLI::App* command, SharedOptions&) -> SubcommandRun {
       auto runs = std::make_shared<std::vector<std::string>>();
       auto out = std::make_shared<std::string>();
       command->add_option("runs", *runs, "run records (JSON), or one sweep folder or summary.json")->required();
       command->add_option("--out", *out, "output folder")->required();
       return [runs, out] { return RunFiguresCommand(*runs, *out); };
     }});

}  // namespace
}  // namespace servobench
