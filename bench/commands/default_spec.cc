// servobench default-spec: the embedded default sweep spec.

#include <cstdio>

#include "bench/commands/subcommand.h"
#include "bench/sweep_spec.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"default-spec", "Print the embedded default sweep spec", [](CLI::App*, SharedOptions&) -> SubcommandRun {
       return [] {
         std::printf("%s\n", DefaultSweepSpec());
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
