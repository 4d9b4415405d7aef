#pragma once
// Command-line flags as thin aliases for configuration paths, each defined next to what it
// configures: the loop's (LoopConfig), a law's (its Params) and a scenario's (its entry).
// `servobench run` offers every registered one and applies those given in that order,
// before --param; bench/ itself names none of them.

#include <functional>
#include <string>
#include <vector>

#include "config/json_archive.h"

namespace servobench {

struct FlagAlias {
  std::string name;    // "--peg"
  std::string help;    // one line, with the values it takes
  int arity = 1;       // the values it takes; 0: a switch
  /// Writes the values into an episode configuration as records carry it ({scenario,
  /// controller, seed, episode, scenario_params}); throws ConfigError naming the flag.
  std::function<void(const std::vector<std::string>& values, Json* config)> apply;
};

/// A flag that sets one dotted path of the configuration to its value (JSON if it parses
/// as JSON, else a string): PathFlag("--peg", "scenario_params.peg", "cylinder | cuboid").
FlagAlias PathFlag(std::string name, std::string path, std::string help);

/// A number given to a flag; throws ConfigError "FLAG: 'TEXT' is not a number".
double FlagNumber(const std::string& flag, const std::string& text);

/// The flags a described struct declares (a static Flags()), or none.
template <typename T, typename = void>
struct HasFlags : std::false_type {};
template <typename T>
struct HasFlags<T, std::void_t<decltype(T::Flags())>> : std::true_type {};
template <typename T>
std::vector<FlagAlias> FlagsOf() {
  if constexpr (HasFlags<T>::value) {
    return T::Flags();
  } else {
    return {};
  }
}

}  // namespace servobench
