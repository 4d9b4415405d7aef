#pragma once
// The control laws by name, one registry per kind of command (config/registry.h's one
// template): twist laws (Controller: Cervera et al.'s and any other end-effector or
// camera twist law) and TCP-increment laws (TcpServoLaw: Pauli et al.'s and its
// baselines). A law is one file (CMake picks it up) that registers itself:
//
//   [[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<MyLaw>(
//       "my_law", "who, what, which equations"));
//
// where MyLaw has a nested `Params` (TwistLawParams or TcpServoConfig, or a struct derived
// from one that lists its own fields in Describe) and a constructor from it. Its
// parameters then reach `run --param`, sweep specs, records and summary group keys.

#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "config/json_archive.h"
#include "config/registry.h"
#include "controllers/controller.h"
#include "controllers/observables.h"
#include "controllers/tcp_servo.h"

namespace servobench {

/// A law by name with its parameters, as JSON: the fields of the law's Params.
struct ControllerConfig {
  std::string name;
  Json params = Json::object();
};

template <typename Law>
struct LawEntry {
  std::string name;
  std::string description;
  Json defaults;   // the law's parameters at their defaults, in their described order
  std::vector<ParameterDoc> parameters;   // each leaf of them, for describe
  std::vector<FlagAlias> flags;           // its run flags (its Params' Flags())
  /// The defaults overridden by params, type- and range-checked; ConfigError with path.
  std::function<Json(const Json& params, const std::string& path)> resolve;
  /// Why the law with resolved parameters cannot work on what a scenario observes
  /// (observables.h), or nullopt; never for a law that declares no Refuses.
  std::function<std::optional<std::string>(const Json& params, const Observables&)> refuses;
  /// What the law with resolved parameters sees besides features (observables.h).
  std::function<ObservationNeeds(const Json& params)> needs;
  /// The law from resolved parameters; the period is the control period the loop runs.
  std::function<std::unique_ptr<Law>(const Json& params, double control_period_s)> make;
  /// The fields its summary group key always names (its Params' KeyFields()).
  std::vector<GroupKeyField> key_fields;
};

/// The entry of law class T (T::Params described, T constructible from it and, for twist
/// laws, the control period).
template <typename T>
auto LawEntryFor(std::string name, std::string description) {
  using Base = std::conditional_t<std::is_base_of_v<Controller, T>, Controller, TcpServoLaw>;
  using Params = typename T::Params;
  LawEntry<Base> e;
  e.name = std::move(name);
  e.description = std::move(description);
  e.defaults = ToJson(Params{});
  e.parameters = DocumentParameters<Params>();
  e.flags = FlagsOf<Params>();
  e.resolve = [](const Json& params, const std::string& path) {
    return ToJson(ConfigFromJson<Params>(params, path));
  };
  e.refuses = [](const Json& params, const Observables& o) {
    const Params p = ConfigFromJson<Params>(params);
    return RefusalOf<T>(p, o);
  };
  e.needs = [](const Json& params) { return NeedsOf<T>(ConfigFromJson<Params>(params)); };
  e.key_fields = Params::KeyFields();
  e.make = [](const Json& params, double control_period_s) -> std::unique_ptr<Base> {
    const Params p = ConfigFromJson<Params>(params);
    if constexpr (std::is_base_of_v<Controller, T>) {
      return std::make_unique<T>(p, control_period_s);
    } else {
      (void)control_period_s;
      return std::make_unique<T>(p);
    }
  };
  return e;
}

using ControllerRegistry = Registry<LawEntry<Controller>>;
using TcpServoRegistry = Registry<LawEntry<TcpServoLaw>>;

/// A twist law by name from (some of) its parameters; throws ConfigError.
std::unique_ptr<Controller> MakeController(const std::string& name, const Json& params = Json::object(),
                                           double control_period_s = 1.0 / 30);
/// A TCP-increment law by name from (some of) its parameters; throws ConfigError.
std::unique_ptr<TcpServoLaw> MakeTcpServoLaw(const std::string& name, const Json& params = Json::object());

/// Every twist law, each registered from its own file (a test's or a plug-in's too).
ControllerRegistry& Controllers();
/// Every TCP-increment law, likewise.
TcpServoRegistry& TcpServoLaws();

}  // namespace servobench
