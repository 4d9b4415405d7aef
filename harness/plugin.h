#pragma once
// The one entry point of a servobench plug-in: a shared library that registers laws (and
// scenarios) through the same registries and parameter descriptions as the built-in ones.
// A plug-in is one file plus a build against the installed package:
//
//   #include "harness/plugin.h"
//   class MyLaw : public servobench::Controller { ... };         // with its Params
//   SERVOBENCH_PLUGIN(registries) {
//     registries.controllers.Register(servobench::LawEntryFor<MyLaw>("my_law", "what it is"));
//   }
//
// `servobench run|sweep --plugin libmine.so` loads it before anything is parsed, checks
// that it was built for this ABI, and calls it once. Its symbols resolve against the
// servobench executable (which exports them), so that it shares the host's registries.

#include "controllers/registry.h"
#include "harness/scenario.h"

namespace servobench {

/// Bumped whenever a registry, LawEntry, ScenarioEntry, Controller, TcpServoLaw or
/// Scenario changes in a way a compiled plug-in would not survive.
// 2: ScenarioEntry::metrics; 3: Scenario::Initialize (the episode as a state machine),
// ScenarioEntry::figures, LawEntry::key_fields
constexpr int kPluginAbiVersion = 3;

/// What a plug-in may register into.
struct PluginRegistries {
  ControllerRegistry& controllers;   // twist laws
  TcpServoRegistry& tcp_servo_laws;  // TCP-increment laws
  ScenarioRegistry& scenarios;
};

}  // namespace servobench

/// Defines the plug-in's two C symbols: servobench_plugin_abi (the kPluginAbiVersion it
/// was compiled against) and servobench_plugin_register (the body that follows).
#define SERVOBENCH_PLUGIN(registries)                                                    \
  extern "C" int servobench_plugin_abi() { return servobench::kPluginAbiVersion; }       \
  extern "C" void servobench_plugin_register(servobench::PluginRegistries& registries)
