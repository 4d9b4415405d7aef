#pragma once
// The two kinds of failure the command line tells apart: the user's (UsageError and its
// ConfigError, config/config_error.h: exit 2) and the machine's (EnvironmentError: exit
// 3). Everything else that throws is a bug and surfaces as such (exit 4). Each keeps its
// message one printable line (PrintableText), whatever input it quotes.

#include <stdexcept>
#include <string>

#include "config/config_error.h"

namespace servobench {

/// The environment let us down: missing or broken model file, no EGL, unwritable output.
class EnvironmentError : public std::runtime_error {
 public:
  explicit EnvironmentError(const std::string& what) : std::runtime_error(PrintableText(what)) {}
};

}  // namespace servobench
