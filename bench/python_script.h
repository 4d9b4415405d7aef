#pragma once
// The project's Python scripts that commands run (figures.py, report.py): found beside an
// installed executable (PREFIX/share/servobench/NAME) or in the source tree's scripts/, run
// by Debian's /usr/bin/python3 (where python3-matplotlib and numpy live, not a virtualenv's).

#include <string>
#include <vector>

namespace servobench {

/// Runs scripts/NAME with these arguments and returns its exit status; EnvironmentError
/// where the interpreter cannot run.
int RunProjectScript(const std::string& name, const std::vector<std::string>& args);

/// The same with `--declarations FILE` first: every declaration (describe --json's, a
/// loaded plug-in's included) in a temporary file removed afterwards, so that the script
/// reads what scenarios, laws and metrics declare rather than naming any.
int RunProjectScriptWithDeclarations(const std::string& name, const std::vector<std::string>& args);

}  // namespace servobench
