#pragma once
// The one exception type of configuration checks: every Validate() throws it, naming the
// field and its value; readers prefix the JSON path or the command-line option.

#include <stdexcept>
#include <string>

namespace servobench {

class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Throws ConfigError(what) unless ok.
inline void Require(bool ok, const std::string& what) {
  if (!ok) throw ConfigError(what);
}

}  // namespace servobench
