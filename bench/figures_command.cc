#include "bench/figures_command.h"

#include "bench/python_script.h"
#include "harness/errors.h"

namespace servobench {

int RunFiguresCommand(const std::vector<std::string>& runs, const std::string& out_dir) {
  if (runs.empty()) throw UsageError("figures: give at least one run record");
  std::vector<std::string> args = {"--out", out_dir};
  args.insert(args.end(), runs.begin(), runs.end());
  return RunProjectScriptWithDeclarations("figures.py", args);
}

}  // namespace servobench
