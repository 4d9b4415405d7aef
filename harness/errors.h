#pragma once
// The two kinds of failure the command line tells apart (exit 2 and exit 3). Everything
// else that throws is a bug and surfaces as such.

#include <stdexcept>
#include <string>

namespace servobench {

/// Bad input from the user: unknown name, malformed or out-of-range value.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The environment let us down: missing or broken model file, no EGL, unwritable output.
class EnvironmentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace servobench
