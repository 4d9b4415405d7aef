// servobench compare: two summaries, episode by episode or as populations; exit 1 on a
// regression. With --pair, what a change did instead of a gate.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/compare.h"

namespace servobench {
namespace {

struct CompareCommand {
  std::string base, now;
  CompareOptions options;
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"compare", "Compare two sweep summaries episode by episode (or as populations); exit 1 on a regression",
     [](CLI::App* command, SharedOptions&) -> SubcommandRun {
       auto c = std::make_shared<CompareCommand>();
       command->add_option("base", c->base, "baseline summary.json")->required();
       command->add_option("new", c->now, "new summary.json")->required();
       command->add_option("--tolerances", c->options.tolerances_path, "JSON: {metric: {abs, rel}}");
       command->add_flag("--allow-spec-change", c->options.allow_spec_change, "compare summaries of different specs");
       command->add_flag("--population", c->options.population,
                         "test the groups as populations (Fisher, Mann-Whitney) even where episodes pair up");
       command->add_option("--alpha", c->options.alpha, "significance level of the population test (default 0.05)");
       command->add_option("--pair", c->options.pair,
                           "what a change did instead of a gate: FIELD=A:FIELD=B (e.g. gains=0.1:gains=0.2) or a "
                           "FIELD alone; each paired difference with its interval and p-value");
       return [c] {
         if (!c->options.pair.empty()) return RunPairedAnalysis(c->base, c->now, c->options);
         return RunCompareCommand(c->base, c->now, c->options);
       };
     }});

}  // namespace
}  // namespace servobench
