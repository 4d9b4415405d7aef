#include "bench/figures_command.h"

#include <filesystem>

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "config/json_archive.h"
#include "harness/errors.h"
#include "harness/metrics.h"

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
  // the declared metrics (name, unit, better, meaning), so that what figures prints of each
  // run and group comes from the declarations, not from a list of its own
  std::string path_template = (std::filesystem::temp_directory_path(ec) / "servobench-metrics-XXXXXX").string();
  std::vector<char> metrics_path(path_template.begin(), path_template.end());
  metrics_path.push_back('\0');
  const int fd = mkstemp(metrics_path.data());
  if (fd < 0) throw EnvironmentError(std::string("figures: cannot write a temporary file: ") + std::strerror(errno));
  Json metrics = Json::array();
  for (const MetricSpec& m : DeclaredMetrics()) {
    metrics.push_back({{"name", m.name}, {"unit", m.unit}, {"better", BetterName(m.better)}, {"description", m.description}});
  }
  const std::string text = metrics.dump();
  const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  struct Remove {
    const char* path;
    ~Remove() { unlink(path); }
  } remove{metrics_path.data()};
  if (!written) throw EnvironmentError("figures: cannot write the metric declarations");
  std::vector<std::string> args = {python, script, "--out", out_dir, "--metrics", metrics_path.data()};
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
