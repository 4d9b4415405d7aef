#include "bench/python_script.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "bench/describe_command.h"
#include "harness/errors.h"

namespace servobench {

int RunProjectScript(const std::string& name, const std::vector<std::string>& script_args) {
  const std::string python = "/usr/bin/python3";
  std::string script = std::string(SERVOBENCH_SOURCE_DIR) + "/scripts/" + name;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "servobench" / name;
  if (!ec && std::filesystem::is_regular_file(installed, ec)) script = installed.string();
  std::vector<std::string> args = {python, script};
  args.insert(args.end(), script_args.begin(), script_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) throw EnvironmentError(name + ": fork failed: " + std::strerror(errno));
  if (pid == 0) {
    execv(python.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (code == 127) throw EnvironmentError(name + ": cannot run " + python + " (apt-get install python3)");
  return code;
}

int RunProjectScriptWithDeclarations(const std::string& name, const std::vector<std::string>& script_args) {
  std::error_code ec;
  std::string path_template = (std::filesystem::temp_directory_path(ec) / "servobench-declarations-XXXXXX").string();
  std::vector<char> path(path_template.begin(), path_template.end());
  path.push_back('\0');
  const int fd = mkstemp(path.data());
  if (fd < 0) throw EnvironmentError(name + ": cannot write a temporary file: " + std::strerror(errno));
  struct Remove {
    const char* path;
    ~Remove() { unlink(path); }
  } remove{path.data()};
  const std::string text = Declarations().dump();
  const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  if (!written) throw EnvironmentError(name + ": cannot write the declarations");
  std::vector<std::string> args = {"--declarations", path.data()};
  args.insert(args.end(), script_args.begin(), script_args.end());
  return RunProjectScript(name, args);
}

}  // namespace servobench
