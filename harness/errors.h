#pragma once
// The two kinds of failure the command line tells apart (exit 2 and exit 3). Everything
// else that throws is a bug and surfaces as such. Both keep their message one printable
// line (PrintableText), whatever input it quotes.

#include <stdexcept>
#include <string>

#include "config/config_error.h"

namespace servobench {

/// Bad input from the user: unknown name, malformed or out-of-range value.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& what) : std::runtime_error(PrintableText(what)) {}
};

/// The environment let us down: missing or broken model file, no EGL, unwritable output.
class EnvironmentError : public std::runtime_error {
 public:
  explicit EnvironmentError(const std::string& what) : std::runtime_error(PrintableText(what)) {}
};

}  // namespace servobench
