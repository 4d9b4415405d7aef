#pragma once

namespace servobench {

/// Runs the stage benchmarks; argv holds Google Benchmark's own flags.
int RunMicrobenchmarks(int argc, char** argv);

}  // namespace servobench
