#pragma once

#include <string>
#include <vector>

namespace servobench {

/// Runs the stage benchmarks; argv holds Google Benchmark's own flags.
int RunMicrobenchmarks(int argc, char** argv);

/// Runs the Python module's benchmark (/usr/bin/python3 -m servobench bench, with these
/// flags) and returns its exit status; EnvironmentError where that Python cannot import
/// servobench (built without pybind11, or not installed).
int RunPythonBenchmark(const std::vector<std::string>& flags);

}  // namespace servobench
