#include "controllers/external.h"

#include <cctype>

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>

#include "config/json_archive.h"
#include "controllers/blob2d.h"
#include "controllers/registry.h"

namespace servobench {
namespace {

constexpr const char* kProtocol = "servobench.controller/1";
constexpr const char* kProtocol2 = "servobench.controller/2";

nlohmann::json Vector(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::json Rows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) rows.push_back(Vector(m.row(i)));
  return rows;
}

nlohmann::json Stereo(const StereoBlobObservation& o) {
  nlohmann::json blobs = nlohmann::json::array();
  for (const StereoBlob& b : o.blobs) {
    nlohmann::json image = nlohmann::json::array();
    for (int c = 0; c < 2; ++c) image.push_back({b.image[c].u, b.image[c].v, b.image[c].theta});
    blobs.push_back({{"image", image}, {"p_E", Vector(b.p_E)}, {"d_E", Vector(b.d_E)},
                     {"n_C", {Vector(b.n_C[0]), Vector(b.n_C[1])}}});
  }
  return blobs;
}

}  // namespace

// per camera of the believed calibration: intrinsics and X_EC (rotation by rows)
nlohmann::json CalibrationJson(const StereoCalibration& calibration, int count) {
  nlohmann::json cameras = nlohmann::json::array();
  for (int c = 0; c < count; ++c) {
    const CameraCalibration& cam = calibration.camera[c];
    cameras.push_back({{"fu", cam.intrinsics.fu}, {"fv", cam.intrinsics.fv}, {"u0", cam.intrinsics.u0},
                       {"v0", cam.intrinsics.v0}, {"width", cam.intrinsics.width}, {"height", cam.intrinsics.height},
                       {"X_EC", {{"rotation", Rows(cam.X_EC.linear())}, {"translation", Vector(cam.X_EC.translation())}}}});
  }
  return cameras;
}

namespace {

bool SameCalibration(const StereoCalibration& a, const StereoCalibration& b) {
  for (int c = 0; c < 2; ++c) {
    const PinholeIntrinsics &ka = a.camera[c].intrinsics, &kb = b.camera[c].intrinsics;
    if (ka.fu != kb.fu || ka.fv != kb.fv || ka.u0 != kb.u0 || ka.v0 != kb.v0 || ka.width != kb.width ||
        ka.height != kb.height || a.camera[c].X_EC.matrix() != b.camera[c].X_EC.matrix()) {
      return false;
    }
  }
  return true;
}

}  // namespace

void ExternalCommand::Validate() const {
  Require(label.size() <= 64, "label is " + std::to_string(label.size()) + " characters long, at most 64");
  for (const char c : label) {
    Require(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '+',
            "label: only letters, digits and . _ - + (it names a group)");
  }
}

namespace {

// not in Validate: a spec validates each swept field on its own, command or not
const std::string& CheckedCommand(const std::string& command) {
  Require(!command.empty(), "external: no command (the program that computes the law)");
  CheckCommandAllowed(command, "the external law");
  return command;
}

std::string NewToken() {
  static int counter = 0;
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return std::to_string(getpid()) + "-" + std::to_string(++counter) + "-" + std::to_string(now);
}

struct CommandPolicy {
  std::vector<std::string> allowed;
  bool allow_all = false;
};
CommandPolicy& TheCommandPolicy() {
  static CommandPolicy policy;
  return policy;
}

std::optional<LawContainment>& ContainmentUsed() {
  static std::optional<LawContainment> used;
  return used;
}

// The containments to try, best first: SERVOBENCH_CONTAINMENT's alone, else all three (the
// start skips those the kernel has refused this process for good: Refused).
std::vector<LawContainment> ContainmentsToTry() {
  const char* asked = std::getenv("SERVOBENCH_CONTAINMENT");
  if (asked && *asked) {
    for (const LawContainment c : {LawContainment::kPidNamespace, LawContainment::kUserPidNamespace,
                                   LawContainment::kProcessGroup}) {
      if (std::strcmp(asked, ContainmentName(c)) == 0) return {c};
    }
    throw ControllerProcessError(std::string("external: SERVOBENCH_CONTAINMENT is '") + asked +
                                 "', not pid_namespace, user_pid_namespace or process_group");
  }
  return {LawContainment::kPidNamespace, LawContainment::kUserPidNamespace, LawContainment::kProcessGroup};
}
bool& Refused(LawContainment c) {
  static bool refused[3] = {false, false, false};
  return refused[static_cast<int>(c)];
}

// What the child of a fork (or clone) may call: async-signal-safe system calls only. Makes
// fds 0-2 the law's pipes, closes every other (nothing of the harness's: no pipe, lock or
// file of a sweep), and runs the command through /bin/sh.
[[noreturn]] void ExecLaw(const int pipes[3], const char* command, char* const* envp) {
  dup2(pipes[0], 0);
  dup2(pipes[1], 1);
  dup2(pipes[2], 2);
  close_range(3, ~0U, 0);
  execle("/bin/sh", "sh", "-c", command, static_cast<char*>(nullptr), envp);
  _exit(127);
}

// The init of a law's PID namespace (PID 1 there), in the child of clone(), with the law's
// pipes as fds 0-2, `go` as 3 and `status` as 4 and nothing else open. Once the harness
// says go (a user namespace's maps written) it starts the law, gives up the pipes, reaps
// whatever ends in the namespace, and when the law ends writes its wait status to the
// harness and exits, and with it (the kernel's doing) everything left in the namespace. It
// dies with the harness (PR_SET_PDEATHSIG), so a harness that is killed takes its laws too.
[[noreturn]] void NamespaceInit(const char* command, char* const* envp) {
  constexpr int kGo = 3, kStatus = 4;
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  char byte = 0;
  ssize_t n;
  // EOF: the harness died before it said go (before PR_SET_PDEATHSIG could see it)
  while ((n = read(kGo, &byte, 1)) < 0 && errno == EINTR) {
  }
  if (n != 1) _exit(126);
  close(kGo);
  setpgid(0, 0);
  // a raw clone, not fork(): this copy of a threaded harness may hold a lock some atfork
  // handler takes
  const pid_t law = static_cast<pid_t>(syscall(SYS_clone, SIGCHLD, nullptr, nullptr, nullptr, nullptr));
  if (law < 0) _exit(125);
  if (law == 0) {
    close(kStatus);
    execle("/bin/sh", "sh", "-c", command, static_cast<char*>(nullptr), envp);
    _exit(127);
  }
  // the pipes are the law's alone: when it and what it started close them, the harness sees it
  for (int fd = 0; fd < 3; ++fd) close(fd);
  for (;;) {
    int status = 0;
    const pid_t ended = waitpid(-1, &status, 0);
    if (ended == law) {
      while (write(kStatus, &status, sizeof(status)) < 0 && errno == EINTR) {
      }
      _exit(0);
    }
    if (ended < 0 && errno != EINTR) _exit(124);
  }
}

// In the child of clone() (async-signal-safe calls only): the fds `keep` become 0, 1, 2, ...
// in that order, and every other is closed (nothing of the harness's: no pipe, lock or file
// of a sweep). Each is first copied above them all, so that no dup2 overwrites another.
void KeepOnly(std::initializer_list<int> keep) {
  int high[8];
  int n = 0;
  for (const int fd : keep) high[n++] = fcntl(fd, F_DUPFD, 16);
  for (int i = 0; i < n; ++i) dup2(high[i], i);
  close_range(n, ~0U, 0);
}

// clone() into a new PID (and user) namespace, as fork() returns: 0 in the child, its pid
// in the parent, -1 with errno. No stack is given: the child runs on a copy of this one.
pid_t CloneIntoNamespace(bool user) {
  const unsigned long flags = CLONE_NEWPID | (user ? CLONE_NEWUSER : 0) | SIGCHLD;
  return static_cast<pid_t>(syscall(SYS_clone, flags, nullptr, nullptr, nullptr, nullptr));
}

bool WriteProcFile(pid_t pid, const char* name, const std::string& text) {
  const std::string path = "/proc/" + std::to_string(pid) + "/" + name;
  const int fd = open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  return ok;
}

// Kills every process but this one whose environment holds SERVOBENCH_CONTROLLER_TOKEN=token
// (those of this user: others' environments cannot be read), and reaps those that are this
// process's children (a subreaper's orphans). Returns how many it killed.
int KillByToken(const std::string& token) {
  const std::string needle = "SERVOBENCH_CONTROLLER_TOKEN=" + token;
  int killed = 0;
  DIR* proc = opendir("/proc");
  if (!proc) return 0;
  std::vector<pid_t> ours;
  while (const dirent* entry = readdir(proc)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(entry->d_name));
    if (pid <= 0 || pid == getpid()) continue;
    std::ifstream environ("/proc/" + std::string(entry->d_name) + "/environ", std::ios::binary);
    if (!environ) continue;
    const std::string text((std::istreambuf_iterator<char>(environ)), std::istreambuf_iterator<char>());
    // whole entries: NUL-separated
    size_t at = 0;
    bool found = false;
    while (!found && (at = text.find(needle, at)) != std::string::npos) {
      const size_t end = at + needle.size();
      found = (at == 0 || text[at - 1] == '\0') && (end == text.size() || text[end] == '\0');
      at = end;
    }
    if (!found || kill(pid, SIGKILL) != 0) continue;
    ++killed;
    ours.push_back(pid);
  }
  closedir(proc);
  for (const pid_t pid : ours) waitpid(pid, nullptr, 0);   // ECHILD unless ours: fine
  return killed;
}

}  // namespace

void SetCommandPolicy(const std::vector<std::string>& allowed_commands, bool allow_all) {
  TheCommandPolicy().allowed = allowed_commands;
  TheCommandPolicy().allow_all = allow_all;
}

void CheckCommandAllowed(const std::string& command, const std::string& where) {
  if (command.empty()) throw UsageError(where + ": the external law needs a command (--command)");
  const CommandPolicy& p = TheCommandPolicy();
  if (p.allow_all || std::find(p.allowed.begin(), p.allowed.end(), command) != p.allowed.end()) return;
  throw UsageError(where + " names the command '" + command + "'; it runs only with --allow-commands or --command '" +
                   command + "' (Python: allow_commands=True)");
}

const char* ContainmentName(LawContainment c) {
  switch (c) {
    case LawContainment::kPidNamespace:
      return "pid_namespace";
    case LawContainment::kUserPidNamespace:
      return "user_pid_namespace";
    case LawContainment::kProcessGroup:
      return "process_group";
  }
  return "?";
}

std::optional<LawContainment> TakeContainmentUsed() {
  std::optional<LawContainment> used = ContainmentUsed();
  ContainmentUsed().reset();
  return used;
}

ControllerChild::ControllerChild(const std::string& command) : token_(NewToken()) {
  int in[2], out[2], err[2];
  if (pipe2(in, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) {
    throw ControllerProcessError("external: pipe failed");
  }
  auto close_all = [](std::initializer_list<int> fds) {
    for (int fd : fds) close(fd);
  };
  // the environment is made before fork: the child only calls what is safe after it
  std::vector<std::string> variables;
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "SERVOBENCH_CONTROLLER_TOKEN=", 28) != 0) variables.push_back(*e);
  }
  variables.push_back("SERVOBENCH_CONTROLLER_TOKEN=" + token_);
  std::vector<char*> envp;
  for (std::string& v : variables) envp.push_back(v.data());
  envp.push_back(nullptr);
  const int law_pipes[3] = {in[0], out[1], err[1]};
  std::vector<LawContainment> kinds;
  try {
    kinds = ContainmentsToTry();
  } catch (...) {
    close_all({in[0], in[1], out[0], out[1], err[0], err[1]});
    throw;
  }
  const bool asked = kinds.size() == 1;
  std::string refusal;
  for (const LawContainment kind : kinds) {
    if (!asked && Refused(kind)) continue;
    const int error = kind == LawContainment::kProcessGroup
                          ? StartInGroup(law_pipes, command, envp.data())
                          : StartInNamespace(kind == LawContainment::kUserPidNamespace, law_pipes, command, envp.data());
    if (error == 0) {
      containment_ = kind;
      break;
    }
    refusal = std::string(ContainmentName(kind)) + ": " + std::strerror(error);
    // what the kernel refuses this process for good is not asked again (not a transient
    // shortage: EAGAIN, ENOMEM, ENOSPC)
    if (error == EPERM || error == EINVAL || error == ENOSYS) Refused(kind) = true;
    if (asked || kind == LawContainment::kProcessGroup) break;
  }
  if (pid_ <= 0) {
    close_all({in[0], in[1], out[0], out[1], err[0], err[1]});
    throw ControllerProcessError("external: cannot start the law's process" + (refusal.empty() ? "" : " (" + refusal + ")"));
  }
  ContainmentUsed() = containment_;
  close_all({in[0], out[1], err[1]});
  to = in[1];
  from = out[0];
  errors = err[0];
  for (int fd : {to, from, errors}) fcntl(fd, F_SETFL, O_NONBLOCK);
  signal(SIGPIPE, SIG_IGN);   // a process that died is noticed as such, not as a signal
}

int ControllerChild::StartInGroup(const int law_pipes[3], const std::string& command, char* const* envp) {
  // orphans of the process (a daemon's parent that exits) come to this process, so that
  // they are reaped here rather than left to whoever is init
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  pid_ = fork();
  if (pid_ < 0) return errno;
  if (pid_ == 0) {
    setpgid(0, 0);
    ExecLaw(law_pipes, command.c_str(), envp);
  }
  setpgid(pid_, pid_);   // both sides, so that the group exists before either goes on
  return 0;
}

int ControllerChild::StartInNamespace(bool user, const int law_pipes[3], const std::string& command,
                                      char* const* envp) {
  // go tells the init to start the law (a user namespace's maps written), status brings
  // back the law's end
  int go[2], status[2];
  if (pipe2(go, O_CLOEXEC) != 0) return errno;
  if (pipe2(status, O_CLOEXEC) != 0) {
    const int error = errno;
    for (int fd : go) close(fd);
    return error;
  }
  const uid_t uid = geteuid();
  const gid_t gid = getegid();
  pid_ = CloneIntoNamespace(user);
  if (pid_ == 0) {
    KeepOnly({law_pipes[0], law_pipes[1], law_pipes[2], go[0], status[1]});
    NamespaceInit(command.c_str(), envp);
  }
  const int clone_error = errno;
  close(go[0]);
  close(status[1]);
  bool ready = pid_ > 0;
  if (ready && user) {   // this user is the namespace's only one, as itself
    ready = WriteProcFile(pid_, "uid_map", std::to_string(uid) + " " + std::to_string(uid) + " 1\n") &&
            WriteProcFile(pid_, "setgroups", "deny") &&
            WriteProcFile(pid_, "gid_map", std::to_string(gid) + " " + std::to_string(gid) + " 1\n");
  }
  if (ready) ready = write(go[1], "g", 1) == 1;
  close(go[1]);
  if (ready) {
    status_ = status[0];
    fcntl(status_, F_SETFL, O_NONBLOCK);   // Reap looks, it does not wait
    return 0;
  }
  close(status[0]);
  if (pid_ <= 0) {
    pid_ = -1;
    return clone_error;
  }
  kill(pid_, SIGKILL);   // made, but its maps were refused (it exits on the closed go pipe too)
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
  return EPERM;
}

std::string ControllerChild::Reap() {
  // its stdout closed: it is exiting, or it closed stdout and goes on (then Stop kills it)
  int status = 0;
  for (int i = 0; i < 50 && !law_ended_ && pid_ > 0; ++i) {
    if (status_ >= 0) {   // a namespace's init says how the law ended
      law_ended_ = read(status_, &law_status_, sizeof(law_status_)) == sizeof(law_status_);
    } else if (!reaped_) {
      law_ended_ = reaped_ = waitpid(pid_, &status, WNOHANG) == pid_;
      law_status_ = status;
    }
    if (!law_ended_) usleep(2000);
  }
  if (!law_ended_) return "the process closed its stdout";
  return WIFEXITED(law_status_) ? "the process exited with status " + std::to_string(WEXITSTATUS(law_status_))
                                : "the process was killed by signal " + std::to_string(WTERMSIG(law_status_));
}

void ControllerChild::Stop() {
  if (to >= 0) close(to);   // EOF: a well-behaved process exits
  to = -1;
  if (pid_ > 0) {
    // 0.1 s to end by itself: the shell, or the namespace's init once its law has ended
    for (int i = 0; i < 50 && !reaped_; ++i) {
      reaped_ = waitpid(pid_, nullptr, WNOHANG) == pid_;
      if (!reaped_) usleep(2000);
    }
    if (containment_ == LawContainment::kProcessGroup) {
      kill(-pid_, SIGKILL);   // its group: the shell, the law, whatever they started in it
      if (!reaped_) waitpid(pid_, nullptr, 0);
      // what left the group (setsid) but kept the environment; a fork caught mid-way is
      // found on the next pass
      for (int pass = 0; pass < 3 && KillByToken(token_) > 0; ++pass) {
      }
    } else if (!reaped_) {
      // the init: the kernel kills the rest of its namespace, and the init is reaped only
      // once every process in it has gone
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    reaped_ = true;
    pid_ = -1;
  }
  for (int* fd : {&from, &errors, &status_}) {
    if (*fd >= 0) close(*fd);
    *fd = -1;
  }
}

ExternalProcess::ExternalProcess(const ExternalCommand& command, const char* law, const nlohmann::json& params,
                                 double period_s)
    : command_(command), child_(CheckedCommand(command.command)) {
  // a failed handshake throws from here: child_ is destroyed, and its processes killed
  const char* protocol = params.value("protocol", 1) == 2 ? kProtocol2 : kProtocol;
  nlohmann::json hello = {{"protocol", protocol}, {"law", law}, {"params", params}, {"period_s", period_s}};
  if (protocol == kProtocol2) {
    hello["observation"] = {{"images", params.value("images", false)}, {"depth", params.value("depth", "none")}};
  }
  const nlohmann::json reply = Exchange(hello.dump() + "\n", "handshake");
  if (!reply.is_object() || reply.value("protocol", "") != protocol) {
    Fail("the handshake answered " + reply.dump().substr(0, 80) + ", not {\"protocol\": \"" + protocol + "\"}");
  }
}

ExternalProcess::~ExternalProcess() = default;

void ExternalProcess::DrainErrors() {
  char buf[65536];
  ssize_t n;
  while (child_.errors >= 0 && (n = read(child_.errors, buf, sizeof(buf))) != 0) {
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN) {
        close(child_.errors);
        child_.errors = -1;
      }
      return;
    }
    errors_tail_.append(buf, n);
    if (errors_tail_.size() > 8192) errors_tail_.erase(0, errors_tail_.size() - 4096);
  }
  if (child_.errors >= 0 && n == 0) {   // its stderr closed
    close(child_.errors);
    child_.errors = -1;
  }
}

void ExternalProcess::Fail(const std::string& why) {
  // the process's last line on stderr says what it thought went wrong
  DrainErrors();
  std::string last;
  size_t end = errors_tail_.size();
  while (last.empty() && end > 0) {
    const size_t newline = errors_tail_.rfind('\n', end - 1);
    const size_t start = newline == std::string::npos ? 0 : newline + 1;
    last = errors_tail_.substr(start, end - start);
    if (newline == std::string::npos) break;
    end = newline;
  }
  if (last.size() > 500) last = last.substr(0, 500) + "...";
  throw ControllerProcessError("external '" + command_.command + "': " + why +
                               (last.empty() ? "" : " (its stderr: " + last + ")"));
}

nlohmann::json ExternalProcess::Exchange(const std::string& line, const char* what) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(command_.timeout_s);
  auto late = [&] { Fail(std::string("no ") + what + " reply within " + std::to_string(command_.timeout_s) + " s"); };
  // one wait for stdin to take the line, stdout to answer or stderr to have something:
  // stderr is read all along, so that a process that logs never blocks on it
  auto wait = [&](int fd, short events) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left <= 0) late();
    pollfd p[2] = {{fd, events, 0}, {child_.errors, POLLIN, 0}};
    const int n = poll(p, child_.errors >= 0 ? 2 : 1, static_cast<int>(std::ceil(left * 1000)));
    if (n > 0 && child_.errors >= 0 && p[1].revents) DrainErrors();
    return n > 0 && p[0].revents != 0;
  };
  for (size_t done = 0; done < line.size();) {
    if (child_.to < 0) Fail(std::string("the process is gone (") + what + " not delivered)");
    const ssize_t n = write(child_.to, line.data() + done, line.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      wait(child_.to, POLLOUT);
    } else {
      Fail(std::string("the process is gone (") + what + " not delivered)");
    }
  }
  size_t eol;
  while ((eol = buffer_.find('\n')) == std::string::npos) {
    if (buffer_.size() > kMaxReplyBytes) {
      Fail(std::string("its ") + what + " reply line is longer than " + std::to_string(kMaxReplyBytes) +
           " bytes (the protocol's limit)");
    }
    if (!wait(child_.from, POLLIN)) continue;
    char buf[65536];
    const ssize_t n = read(child_.from, buf, sizeof(buf));
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) Fail(child_.Reap());
    buffer_.append(buf, n);
  }
  const std::string reply = buffer_.substr(0, eol);
  buffer_.erase(0, eol + 1);
  try {
    return ParseJsonStrict(reply);
  } catch (const std::exception&) {
    Fail(std::string("its ") + what + " reply is not JSON: " + reply.substr(0, 80));
  }
}

Eigen::VectorXd ExternalProcess::Numbers(const nlohmann::json& reply, const char* name, int n) {
  if (!reply.is_object() || !reply.contains(name) || !reply[name].is_array() || static_cast<int>(reply[name].size()) != n) {
    Fail("its reply is not {\"" + std::string(name) + "\": [" + std::to_string(n) + " numbers]}: " +
         reply.dump().substr(0, 80));
  }
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) {
    if (!reply[name][i].is_number()) Fail(std::string(name) + "[" + std::to_string(i) + "] is not a number");
    v[i] = reply[name][i].get<double>();
  }
  if (!v.allFinite()) Fail(std::string("its ") + name + " is not finite");
  return v;
}

// --- twist laws ---------------------------------------------------------------------

void ExternalObservation::Validate() const {
  Require(protocol == 2 || !images, "images: images need protocol 2");
  Require(protocol == 2 || depth == "none", "depth: depth " + depth + " needs protocol 2");
}

SharedFrames::SharedFrames(size_t bytes) : size_(bytes) {
  const char* asked = std::getenv("SERVOBENCH_SHARED_FRAMES");
  const bool copied = asked && std::strcmp(asked, "copied") == 0;
  if (asked && *asked && !copied && std::strcmp(asked, "sealed") != 0) {
    throw ControllerProcessError(std::string("external: SERVOBENCH_SHARED_FRAMES is '") + asked +
                                 "', not sealed or copied");
  }
  if (!copied) MakeSealed();
  if (fd_ < 0) {
    if (asked && !copied) throw ControllerProcessError("external: SERVOBENCH_SHARED_FRAMES=sealed: no memfd sealing here");
    MakeCopied();
  }
}

void SharedFrames::MakeSealed() {
  const int fd = memfd_create("servobench-frames", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  if (fd < 0) return;   // an old kernel: copied frames
  auto fail = [&](const char* what) {
    const std::string why = std::strerror(errno);
    close(fd);
    throw ControllerProcessError(std::string("external: cannot ") + what + " shared memory: " + why);
  };
  if (ftruncate(fd, static_cast<off_t>(size_)) != 0) fail("size");
  // its pages now: a page the law's memory cannot get later would fault the harness's write
  if (fallocate(fd, 0, 0, static_cast<off_t>(size_)) != 0 && errno != EOPNOTSUPP) fail("fill");
  void* p = mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED) fail("map");
  if (fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL) != 0) {
    munmap(p, size_);
    if (errno == EINVAL) {   // a kernel without seals
      close(fd);
      return;
    }
    fail("seal");
  }
  data_ = static_cast<unsigned char*>(p);
  fd_ = fd;
  sealed_ = linked_ = true;
  path_ = "/proc/" + std::to_string(getpid()) + "/fd/" + std::to_string(fd);
}

void SharedFrames::MakeCopied() {
  static std::atomic<unsigned> made{0};
  name_ = "/servobench-" + std::to_string(getpid()) + "-" + std::to_string(made++);
  path_ = "/dev/shm" + name_;
  fd_ = shm_open(name_.c_str(), O_CREAT | O_EXCL | O_RDWR | O_CLOEXEC, 0600);
  if (fd_ < 0) throw ControllerProcessError("external: cannot make shared memory " + path_ + ": " + std::strerror(errno));
  linked_ = true;
  if (ftruncate(fd_, static_cast<off_t>(size_)) != 0) {
    const std::string why = std::strerror(errno);
    Unlink();
    throw ControllerProcessError("external: cannot size shared memory " + path_ + ": " + why);
  }
  own_.reset(new unsigned char[size_]);
  data_ = own_.get();
}

SharedFrames::~SharedFrames() {
  if (sealed_ && data_) munmap(data_, size_);
  Unlink();
  if (fd_ >= 0) close(fd_);
}

void SharedFrames::Publish(size_t bytes) {
  if (sealed_) return;   // written in place
  for (size_t done = 0; done < bytes;) {
    const ssize_t n = pwrite(fd_, data_ + done, bytes - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw ControllerProcessError("external: cannot write the frames into " + path_ + ": " +
                                   std::strerror(n < 0 ? errno : ENOSPC));
    }
    done += static_cast<size_t>(n);
  }
}

void SharedFrames::Unlink() {
  if (linked_ && !sealed_) shm_unlink(name_.c_str());   // copied: its fd is still written to
  if (sealed_ && fd_ >= 0) {   // sealed: the path names this fd
    close(fd_);
    fd_ = -1;
  }
  linked_ = false;
}

ExternalController::ExternalController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), params_(params) {
  ValidateConfig(params);
  process_ = std::make_unique<ExternalProcess>(params, "twist", ToJson(params), control_period_s);
}

ExternalController::~ExternalController() = default;

ObservationNeeds ExternalController::Needs(const Params& p) {
  return {p.images, p.depth == "dense" ? DepthNeed::kDense : p.depth == "scalar" ? DepthNeed::kScalar : DepthNeed::kNone};
}

Eigen::VectorXd ExternalController::Features(const StereoBlobObservation& o) const { return StackImageFeatures(o); }

Eigen::MatrixXd ExternalController::InteractionMatrix(const StereoBlobObservation&, const StereoCalibration&) const {
  return Eigen::MatrixXd(0, 6);
}

Eigen::VectorXd ExternalController::Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const {
  return ImageFeatureError(s, s_star);
}

ControlStep ExternalController::Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                                        const StereoCalibration& calibration) const {
  ControlStep step;
  step.features = Features(current);
  step.error = Error(step.features, Features(desired));
  step.interaction = Eigen::MatrixXd(0, 6);
  step.has_interaction = false;   // its L (if any) is not the harness's to know
  // the calibration's text is kept while it stays the same: most of the line, and the
  // same every cycle of an episode
  if (calibration_text_.empty() || !SameCalibration(calibration, calibration_)) {
    calibration_ = calibration;
    // protocol 1 always sends two cameras (a mono rig's twice); 2 the cameras there are
    calibration_text_ = CalibrationJson(calibration, params_.protocol == 2 ? current.cameras : 2).dump();
  }
  if (params_.protocol == 2) {
    step.twist_E = process_->Numbers(process_->Exchange(ObservationV2(current, desired), "cycle"), "twist_E", 6);
    // mapped by now (it answered the line that named it): the name can go
    if (frames_) frames_->Unlink();
    ++cycle_;
    return step;
  }
  const std::string line = "{\"blobs\":" + Stereo(current).dump() + ",\"calibration\":" + calibration_text_ +
                           ",\"cycle\":" + std::to_string(cycle_++) + ",\"desired\":" + Stereo(desired).dump() +
                           ",\"period_s\":" + nlohmann::json(control_period_s()).dump() + "}\n";
  step.twist_E = process_->Numbers(process_->Exchange(line, "cycle"), "twist_E", 6);
  return step;
}

namespace {

// what a scenario's points are in protocol 2: (u, v) per point, per camera
nlohmann::json Points(const StereoBlobObservation& o) {
  nlohmann::json cameras = nlohmann::json::array();
  for (int c = 0; c < o.cameras; ++c) {
    nlohmann::json points = nlohmann::json::array();
    for (const StereoBlob& b : o.blobs) points.push_back({b.image[c].u, b.image[c].v});
    cameras.push_back(points);
  }
  return cameras;
}

// the bytes of an observation's frames: each image RGB8, each depth map float32
size_t FrameBytes(const StereoBlobObservation& o) {
  size_t bytes = 0;
  for (const cv::Mat& image : o.images) bytes += image.total() * 3;
  for (const cv::Mat& depth : o.depth_m) bytes += depth.total() * sizeof(float);
  return bytes;
}

}  // namespace

nlohmann::json ExternalController::WriteFrames(const StereoBlobObservation& o, size_t* offset) const {
  nlohmann::json images = nlohmann::json::array(), depth = nlohmann::json::array();
  for (const cv::Mat& bgr : o.images) {
    // straight into the shared memory, swapping the channels on the way: the one copy
    cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, frames_->data() + *offset);
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    images.push_back({{"offset", *offset}, {"width", bgr.cols}, {"height", bgr.rows}});
    *offset += bgr.total() * 3;
  }
  for (const cv::Mat& d : o.depth_m) {
    cv::Mat view(d.rows, d.cols, CV_32F, frames_->data() + *offset);
    d.copyTo(view);
    depth.push_back({{"offset", *offset}, {"width", d.cols}, {"height", d.rows}});
    *offset += d.total() * sizeof(float);
  }
  nlohmann::json frames = {{"images", images}};
  if (!o.depth_m.empty()) frames["depth_m"] = depth;
  return frames;
}

nlohmann::json ObservationMessage(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                                  int cycle, double period_s, const std::string& depth) {
  nlohmann::json o = {{"cycle", cycle}, {"period_s", period_s}, {"cameras", current.cameras}};
  o["points"] = Points(current);
  o["desired_points"] = Points(desired);
  // the pliers' oriented blobs and their stereo estimates, only where there are such
  if (current.oriented_blobs) {
    o["blobs"] = Stereo(current);
    o["desired_blobs"] = Stereo(desired);
  }
  if (depth == "scalar") o["depth_prior_m"] = current.depth_prior_m;
  if (depth == "dense" && !current.true_p_E.empty()) {
    nlohmann::json points = nlohmann::json::array();
    for (const Eigen::Vector3d& p : current.true_p_E) points.push_back(Vector(p));
    o["true_points_E"] = points;   // privileged, as the depth maps
  }
  return o;
}

std::string ExternalController::ObservationV2(const StereoBlobObservation& current,
                                              const StereoBlobObservation& desired) const {
  nlohmann::json o = ObservationMessage(current, desired, cycle_, control_period_s(), params_.depth);
  const size_t current_bytes = FrameBytes(current);
  if (current_bytes > 0) {
    // the current frames first, then the desired ones (written on the first cycle only)
    const size_t bytes = current_bytes + FrameBytes(desired);
    if (!frames_ || frames_->size() != bytes) {
      frames_ = std::make_unique<SharedFrames>(bytes);
      frames_announced_ = false;
    }
    size_t offset = 0;
    o["frames"] = WriteFrames(current, &offset);
    if (!frames_announced_) {
      o["desired_frames"] = WriteFrames(desired, &offset);
      o["shm"] = {{"path", frames_->path()}, {"bytes", frames_->size()}};
      frames_announced_ = true;
    }
    frames_->Publish(offset);
  }
  std::string line = o.dump();
  line.pop_back();   // the calibration's text, kept from cycle to cycle, spliced in
  return line + ",\"calibration\":" + calibration_text_ + "}\n";
}

// --- TCP-increment laws -------------------------------------------------------------

ExternalTcpLaw::ExternalTcpLaw(const Params& params) : TcpServoLaw(params) {
  ValidateConfig(params);
  process_ = std::make_unique<ExternalProcess>(params, "tcp_increment", ToJson(params), 0.0);
}

TcpServoStep ExternalTcpLaw::Step(const Eigen::VectorXd& Q, const Eigen::VectorXd& Q_star, const Eigen::VectorXd& Sv,
                                  const Eigen::MatrixXd& J_model, const std::vector<bool>& rotational) {
  nlohmann::json flags = nlohmann::json::array();
  for (size_t i = 0; i < static_cast<size_t>(Sv.size()); ++i) flags.push_back(i < rotational.size() && rotational[i]);
  const nlohmann::json observation = {{"Q", Vector(Q)},        {"Q_star", Vector(Q_star)}, {"Sv", Vector(Sv)},
                                      {"J_model", Rows(J_model)}, {"rotational", flags},    {"cycle", cycle_++}};
  const nlohmann::json reply = process_->Exchange(observation.dump() + "\n", "cycle");
  TcpServoStep step;
  step.C = process_->Numbers(reply, "C", static_cast<int>(Sv.size()));
  if (!reply.contains("done") || !reply["done"].is_boolean()) process_->Fail("its reply has no \"done\": true|false");
  step.within_eta = reply["done"].get<bool>();
  step.error = Q - Q_star;   // s − s*, as every law's
  step.J = J_model;
  RankAndCondition(J_model, &step.rank, &step.condition);
  for (int i = 0; i < step.C.size(); ++i) {   // the same limits as every TCP law's
    const double limit = i < static_cast<int>(rotational.size()) && rotational[i] ? config().max_step_rad
                                                                                     : config().max_step_m;
    step.C[i] = std::max(-limit, std::min(limit, step.C[i]));
  }
  return step;
}

namespace {
[[maybe_unused]] const bool kTwistLaw = Controllers().Register(LawEntryFor<ExternalController>(
    "external", "a twist law in another process, any language: JSON Lines on its stdin/stdout"));
[[maybe_unused]] const bool kTcpLaw = TcpServoLaws().Register(LawEntryFor<ExternalTcpLaw>(
    "external", "a TCP-increment law in another process, any language: JSON Lines on its stdin/stdout"));
}  // namespace

}  // namespace servobench
