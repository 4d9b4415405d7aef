#include "bench/figures_command.h"

#include <filesystem>

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "bench/python_script.h"
#include "config/json_archive.h"
#include "harness/errors.h"
#include "harness/metrics.h"

namespace servobench {

int RunFiguresCommand(const std::vector<std::string>& runs, const std::string& out_dir) {
  if (runs.empty()) throw UsageError("figures: give at least one run record");
  // the declared metrics (name, unit, better, meaning), so that what figures prints of each
  // run and group comes from the declarations, not from a list of its own
  std::error_code ec;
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
  std::vector<std::string> args = {"--out", out_dir, "--metrics", metrics_path.data()};
  args.insert(args.end(), runs.begin(), runs.end());
  return RunProjectScript("figures.py", args);
}

}  // namespace servobench
