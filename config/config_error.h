#pragma once
// User errors: UsageError and, for a configuration's checks, ConfigError (one family:
// catching UsageError catches both). The machine's failures are harness/errors.h's.

#include <stdexcept>
#include <string>

namespace servobench {

/// text as one whole printable line: control characters (NUL, newlines, escapes) and bytes
/// that are not UTF-8 written as \xNN. Error messages quote input (a key, a value), and a
/// NUL in it would cut the message short where it is printed, a newline split it in two.
std::string PrintableText(const std::string& text);

/// The one family of user errors: bad input from the user (an unknown name, a malformed or
/// out-of-range value, a file the user named that cannot be used). The command line prints
/// it as one line and exits 2 (bench/main.cc); an episode never ends on one, it is refused
/// before it runs. Its message is one printable line, whatever input it quotes.
class UsageError : public std::invalid_argument {
 public:
  explicit UsageError(const std::string& what) : std::invalid_argument(PrintableText(what)) {}
};

/// A UsageError found reading a configuration: every Validate() throws it naming the field
/// and its value, and the readers prefix the JSON path or the command-line option.
class ConfigError : public UsageError {
 public:
  using UsageError::UsageError;
};

/// Throws ConfigError(what) unless ok.
inline void Require(bool ok, const std::string& what) {
  if (!ok) throw ConfigError(what);
}

}  // namespace servobench
