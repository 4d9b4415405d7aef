// servobench scenes: every scene and its stereo rigs.

#include <cstdio>

#include "bench/commands/subcommand.h"
#include "harness/scenes.h"

namespace servobench {
namespace {

[[maybe_unused]] const bool kRegistered = Subcommands().Register(
    {"scenes", "List every scene and its stereo rigs, one 'scene rig' a line",
     [](CLI::App*, SharedOptions&) -> SubcommandRun {
       return [] {
         for (const auto& scene : Scenes()) {
           for (const auto& rig : scene.rigs) std::printf("%s %s\n", scene.name.c_str(), rig.name.c_str());
         }
         return 0;
       };
     }});

}  // namespace
}  // namespace servobench
