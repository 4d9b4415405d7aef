#include "bench/figures_command.h"

#include <filesystem>

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "harness/errors.h"

namespace servobench {

int RunFiguresCommand(const std::vector<std::string>& runs, const std::string& out_dir) {
  if (runs.empty()) throw UsageError("figures: give at least one run record");
  // Debian's interpreter, where python3-matplotlib lives (not a virtualenv's python3)
  const std::string python = "/usr/bin/python3";
  // an installed executable's PREFIX/share/servoscripts/figures.py, else the source tree's
  std::string script = std::string(SERVOBENCH_SOURCE_DIR) + "/scripts/figures.py";
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "servobench" / "figures.py";
  if (!ec && std::filesystem::is_regular_file(installed, ec)) script = installed.string();
  std::vector<std::string> args = {python, script, "--out", out_dir};
  args.insert(args.end(), runs.begin(), runs.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw EnvironmentError(std::string("figures: fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    execv(python.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (code == 127) throw EnvironmentError("figures: cannot run " + python + " (apt-get install python3)");
  return code;
}

}  // namespace servobench
