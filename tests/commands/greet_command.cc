// A test-only subcommand, from this one file and nothing else: `greet NAME [--times N]`
// prints a greeting and exits with the number of greetings mod 256 when asked to
// (--exit-with-count). It reaches the command line of servobench_test_commands (the
// executable built from bench/main.cc, bench/commands/ and tests/commands/), its --help
// and its exit code; tests/bench/subcommand_test.cc runs it.

#include <cstdio>
#include <memory>

#include "bench/commands/subcommand.h"
#include "harness/errors.h"

namespace servobench {
namespace {

struct Greet {
  std::string name;
  int times = 1;
  bool exit_with_count = false;
};

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"test-greet", "test only: greet NAME, --times N", [](CLI::App* command, SharedOptions&) -> SubcommandRun {
       auto greet = std::make_shared<Greet>();
       command->add_option("name", greet->name, "who")->required();
       command->add_option("--times", greet->times, "how often (1..10)");
       command->add_flag("--exit-with-count", greet->exit_with_count, "exit with the count");
       return [greet] {
         if (greet->times < 1 || greet->times > 10) throw UsageError("test-greet: --times must be in [1, 10]");
         for (int i = 0; i < greet->times; ++i) std::printf("hello %s\n", greet->name.c_str());
         return greet->exit_with_count ? greet->times : 0;
       };
     }});

}  // namespace
}  // namespace servobench
