// servobench bench: the microbenchmarks (Google Benchmark), or the Python module's costs.

#include <memory>

#include "bench/commands/subcommand.h"
#include "bench/python_script.h"
#include "benchmarks/microbenchmarks.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"bench", "Time the stages of a control cycle (Google Benchmark; its flags follow)",
     [](CLI::App* command, SharedOptions&) -> SubcommandRun {
       command->allow_extras();
       auto python = std::make_shared<bool>(false);
       command->add_flag("--python", *python,
                         "time the Python module instead: env.step against the loop's cycle, in-process laws against "
                         "the subprocess protocol, vector(2) (/usr/bin/python3 -m servobench bench; its flags follow: "
                         "--cycles N, --rounds N, --out FILE)");
       return [command, python] {
         std::vector<std::string> extras = command->remaining();
         if (*python) return RunPythonBenchmark(extras);
         std::string program = "servobench bench";
         std::vector<char*> args = {program.data()};
         for (std::string& e : extras) args.push_back(e.data());
         int n = static_cast<int>(args.size());
         return RunMicrobenchmarks(n, args.data());
       };
     }});

}  // namespace
}  // namespace servobench
