#pragma once
// `servobench figures RUN.json... --out DIR`: the paper's Fig. 6/7 panels, drawn by
// scripts/figures.py with Debian's python3-matplotlib.

#include <string>
#include <vector>

namespace servobench {

/// Returns the script's exit status; throws EnvironmentError when python3 cannot run.
int RunFiguresCommand(const std::vector<std::string>& runs, const std::string& out_dir);

}  // namespace servobench
