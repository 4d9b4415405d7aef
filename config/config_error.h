#pragma once
// The one exception type of configuration checks: every Validate() throws it, naming the
// field and its value; readers prefix the JSON path or the command-line option.

#include <stdexcept>
#include <string>

namespace servobench {

/// text as one whole printable line: control characters (NUL, newlines, escapes) and bytes
/// that are not UTF-8 written as \xNN. Error messages quote input (a key, a value), and a
/// NUL in it would cut the message short where it is printed, a newline split it in two.
std::string PrintableText(const std::string& text);

class ConfigError : public std::invalid_argument {
 public:
  explicit ConfigError(const std::string& what) : std::invalid_argument(PrintableText(what)) {}
};

/// Throws ConfigError(what) unless ok.
inline void Require(bool ok, const std::string& what) {
  if (!ok) throw ConfigError(what);
}

}  // namespace servobench
