// servobench suite: a standard suite (tasks x conditions x pinned starts).

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/suite.h"

namespace servobench {
namespace {

struct SuiteCommand {
  SuiteCommandOptions suite;
  std::string target;
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"suite",
     "A standard suite (tasks x conditions x pinned starts): list | describe [NAME] | run [NAME] --controller X "
     "--out DIR [--quick] | spec [NAME] --controller X [--quick] | score DIR",
     [](CLI::App* command, SharedOptions& shared) -> SubcommandRun {
       auto c = std::make_shared<SuiteCommand>();
       SuiteCommandOptions& suite = c->suite;
       command->add_option("action", suite.action, "list, describe, spec (print the sweep spec it runs as), run or score")
           ->required();
       command->add_option("target", c->target, "the suite (name or file; default servobench-v1), or score's folder");
       command->add_option("--controller", suite.controllers,
                           "a law to run: its name or a spec's controller entry as JSON; give it again for more laws");
       command->add_flag("--quick", suite.quick, "the quick form: the first start of each rotation third");
       command->add_option("--out", suite.sweep.out_dir, "run: the sweep folder");
       command->add_option("-j,--jobs", suite.sweep.jobs, "run: worker processes (default: the CPUs this process may use)");
       command->add_flag("--quiet", suite.sweep.quiet, "run: no progress lines");
       command->add_flag("--reuse-other-builds", suite.sweep.reuse_other_builds,
                         "run: resume onto records that another build wrote");
       shared.AddPluginOptions(command);
       shared.AddCommandOptions(command);
       return [c] {
         if (c->suite.action == "score") {
           c->suite.sweep.out_dir = c->target;
         } else if (!c->target.empty()) {
           c->suite.suite = c->target;
         }
         RunSuiteCommand(c->suite);
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
