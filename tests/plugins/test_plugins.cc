// Test plug-ins, one per TEST_PLUGIN value: a working one (blob2d under another name, so
// that its episodes must equal blob2d's), one built for another ABI, one whose name
// clashes with a built-in law, one without the entry point, one whose registration
// calls exit(0) instead of returning, and one whose law's flag takes a name the episode's
// flags have (--rate) with another meaning.

#if TEST_PLUGIN == 1 || TEST_PLUGIN == 3 || TEST_PLUGIN == 6   // the others include nothing: quick to build
#include "controllers/blob2d.h"
#include "harness/plugin.h"
#endif

#if TEST_PLUGIN == 1
SERVOBENCH_PLUGIN(registries) {
  registries.controllers.Register(servobench::LawEntryFor<servobench::Blob2dController>(
      "test_plugin_blob2d", "test only: blob2d registered by a plug-in"));
}
#elif TEST_PLUGIN == 2
// kPluginAbiVersion + 1000, by hand: this one is compiled without the headers
extern "C" int servobench_plugin_abi() { return 1001; }
extern "C" void servobench_plugin_register(void*) {}
#elif TEST_PLUGIN == 3
SERVOBENCH_PLUGIN(registries) {
  registries.controllers.Register(servobench::LawEntryFor<servobench::Blob2dController>("blob2d", "a clash"));
}
#elif TEST_PLUGIN == 6
namespace {
struct FlagClashLaw : servobench::Blob2dController {
  struct Params : servobench::Blob2dController::Params {
    static std::vector<servobench::FlagAlias> Flags() {
      return {servobench::PathFlag("--rate", "controller.gains", "not the control rate: this law's gains")};
    }
  };
  FlagClashLaw(const Params& p, double period) : Blob2dController(p, period) {}
};
}  // namespace
SERVOBENCH_PLUGIN(registries) {
  registries.controllers.Register(
      servobench::LawEntryFor<FlagClashLaw>("test_plugin_flag_clash", "test only: a law whose flag takes --rate"));
}
#elif TEST_PLUGIN == 5
#include <cstdlib>

#include "harness/plugin.h"
SERVOBENCH_PLUGIN(registries) {
  (void)registries;
  std::exit(0);
}
#else
extern "C" int not_a_servobench_plugin() { return 0; }
#endif
