// servobench report: one self-contained HTML page of sweep folders (scripts/report.py).

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/python_script.h"
#include "harness/errors.h"

namespace servobench {
namespace {

struct ReportCommand {
  std::vector<std::string> folders;
  std::string out;
  int courses = 300, inline_episodes = 5000;
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"report",
     "One self-contained HTML page of sweep folders: scorecard, success against condition, performance profiles, "
     "the scenarios' headline metrics, comparison, a drill-down to each episode",
     [](CLI::App* command, SharedOptions&) -> SubcommandRun {
       auto c = std::make_shared<ReportCommand>();
       command->add_option("folders", c->folders, "sweep folders (their summary.json, scorecard.json)")->required();
       command->add_option("--out", c->out, "the page (HTML)")->required();
       command->add_option("--max-courses", c->courses, "episodes per folder whose course is inlined (default 300)");
       command->add_option("--max-inline", c->inline_episodes,
                           "episodes per folder whose metrics the drill-down inlines; the others link their record "
                           "(default 5000)");
       return [c] {
         if (c->courses < 0 || c->inline_episodes < 0) {
           throw UsageError("report: --max-courses and --max-inline must be at least 0");
         }
         std::vector<std::string> args = c->folders;
         args.insert(args.end(), {"--out", c->out, "--max-courses", std::to_string(c->courses), "--max-inline",
                                  std::to_string(c->inline_episodes)});
         return RunProjectScriptWithDeclarations("report.py", args);
       };
     }});

}  // namespace
}  // namespace servobench
