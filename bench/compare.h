#pragma once
// `servobench compare BASE NEW [--tolerances FILE]`: matches the groups of two sweep
// summaries, prints each metric's base, new and delta, marks regressions beyond
// tolerance. Returns 1 when there is any, 0 otherwise.

#include <string>

namespace servobench {

int RunCompareCommand(const std::string& base_path, const std::string& new_path,
                      const std::string& tolerances_path);

}  // namespace servobench
