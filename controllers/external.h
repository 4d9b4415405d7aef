#pragma once
// external: a law computed by another process, in any language. The harness starts
// `command` (through /bin/sh) once per episode and speaks JSON Lines on its stdin and
// stdout. Protocol "servobench.controller/2" (twist laws with `protocol` 2) sends what the
// scenario has and the law declares, images in shared memory (SharedFrames; the full
// grammar in docs/extending.md, python/servobench_client.py a client). Protocol
// "servobench.controller/1" (docs/extending.md, "In any language: external controllers"):
//   harness → {"protocol": "servobench.controller/1", "law": "twist" | "tcp_increment",
//              "params": {...}, "period_s": Δt}
//   process → {"protocol": "servobench.controller/1"}
// then every control cycle one observation line and one reply. Twist laws (the pliers):
//   harness → {"blobs": [{"image": [[u, v, θ], [u, v, θ]], "p_E", "d_E", "n_C": [l, r]}],
//              "calibration": [{fu, fv, u0, v0, width, height, X_EC}, {...}],
//              "cycle": k, "desired": [...as blobs], "period_s": Δt}
//   process → {"twist_E": [vx, vy, vz, wx, wy, wz]}
// (θ in rad, the believed calibration, X_EC as {rotation: rows, translation}).
// TCP-increment laws (the head scenarios, Pauli et al.):
//   harness → {"Q": [...], "Q_star": [...], "Sv": [...], "J_model": [rows], "rotational":
//              [bools], "cycle": k}
//   process → {"C": [n numbers], "done": bool}   (done: the error is within the law's η)
// A reply that is late (timeout_s), not JSON, longer than kMaxReplyBytes, of the wrong size
// or not finite, or a process that exits, throws ControllerProcessError with the process's
// last stderr line: the loop ends the episode with reason controller_error, and a sweep
// goes on. The process has only stdin, stdout and stderr open and
// SERVOBENCH_CONTROLLER_TOKEN=<token> in its environment. Nothing it starts outlives its
// episode (LawContainment): where the kernel allows, it runs in a PID namespace of its own
// under a small init of the harness's, and when that init goes (the law exited, the
// episode ended, or the harness died) the kernel kills everything left in the namespace,
// whatever it did (double fork, setsid, env -i); elsewhere it runs in a process group of
// its own, and its group and every process with its token are killed at the end of the
// episode. Its stderr is read all along (the last lines kept for a failure's reason), so a
// law that logs never blocks on a full pipe. Its command runs only where the command line
// (or Python's allow_commands) allowed it (CheckCommandAllowed).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "controllers/controller.h"
#include "controllers/observables.h"
#include "controllers/tcp_servo.h"

namespace servobench {

/// The external law failed; what() names how, and its last line on stderr.
class ControllerProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The longest reply line a process may send (1 MiB): a reply is a few numbers, and an
/// endless line would otherwise grow without bound until the timeout.
constexpr size_t kMaxReplyBytes = 1 << 20;

/// What the command line allows specs and records to run as external laws' commands: the
/// commands it gives itself (--command) and, with allow_all (--allow-commands, Python's
/// allow_commands=True), any. The default allows none.
void SetCommandPolicy(const std::vector<std::string>& allowed_commands, bool allow_all);
/// Refuses (UsageError) a command the policy does not allow; where: what names it. Every
/// entry calls it before anything runs, and every external law's process start calls it
/// again, so that no path runs a command the policy refused.
void CheckCommandAllowed(const std::string& command, const std::string& where);

/// How an external law's processes are held to its episode:
/// - kPidNamespace: a PID namespace of its own (as root, or with CAP_SYS_ADMIN);
/// - kUserPidNamespace: the same inside a user namespace of its own that maps only this
///   user (unprivileged, where the kernel allows user namespaces);
/// - kProcessGroup: a process group of its own, and what carries its token (the fallback:
///   a daemon that also drops its environment, `setsid env -i ...`, escapes it).
/// The first that works here is used; SERVOBENCH_CONTAINMENT=process_group|pid_namespace|
/// user_pid_namespace asks for one (tests; a kind that fails here is a ControllerProcessError).
enum class LawContainment { kPidNamespace, kUserPidNamespace, kProcessGroup };
const char* ContainmentName(LawContainment c);
/// The containment of the law processes started since the last call, if any were (each
/// episode's record names it: harness/episode.cc), and forgets it.
std::optional<LawContainment> TakeContainmentUsed();

/// The process of an external law and everything it starts (LawContainment), with a token
/// in its environment; Stop() (also the destructor) closes its stdin, gives it 0.1 s to
/// exit, then kills what is left of it and reaps it.
class ControllerChild {
 public:
  explicit ControllerChild(const std::string& command);
  ~ControllerChild() { Stop(); }
  ControllerChild(const ControllerChild&) = delete;
  ControllerChild& operator=(const ControllerChild&) = delete;
  void Stop();
  /// Reaps the process after its stdout closed, waiting 0.1 s at most: "exited with status
  /// N", "killed by signal N", or "closed its stdout" when it goes on without it.
  std::string Reap();
  LawContainment containment() const { return containment_; }

  int to = -1, from = -1, errors = -1;   // its stdin, stdout, stderr (ours non-blocking)

 private:
  // each starts the law as its containment says: 0, or the errno of what refused it
  int StartInGroup(const int law_pipes[3], const std::string& command, char* const* envp);
  int StartInNamespace(bool user, const int law_pipes[3], const std::string& command, char* const* envp);

  // the namespace's init, or (process group) the shell: also its group
  pid_t pid_ = -1;
  bool reaped_ = false;
  LawContainment containment_ = LawContainment::kProcessGroup;
  int status_ = -1;         // namespaces: the init writes the law's wait status here when it ends
  bool law_ended_ = false;  // namespaces: that status has been read into law_status_
  int law_status_ = 0;
  std::string token_;
};

/// What an external law takes besides its kind's own parameters.
struct ExternalCommand {
  std::string command;      // run by /bin/sh -c; it must be allowed (--allow-commands)
  double timeout_s = 1.0;   // for the handshake and each reply
  std::string label;        // the law's name in group keys and scorecards; empty: its command
  template <typename V>
  void Describe(V& v) {
    v("command", command, "the program computing the law, run by /bin/sh -c (allowed by --allow-commands)");
    v("timeout_s", timeout_s, "longest wait for the handshake and for each reply, s; (0, 60]");
    v("label", label, "the law's name in group keys and scorecards (letters, digits, . _ - +; at most 64), "
                      "instead of its command; empty: the command");
  }
  void Validate() const;   // the timeout and label; the command is checked where it runs
};

/// The process of an external law: started with its handshake, one line out and one back
/// per Exchange, killed when it is destroyed. Throws ControllerProcessError.
class ExternalProcess {
 public:
  ExternalProcess(const ExternalCommand& command, const char* law, const nlohmann::json& params, double period_s);
  ~ExternalProcess();
  ExternalProcess(const ExternalProcess&) = delete;
  ExternalProcess& operator=(const ExternalProcess&) = delete;

  /// Writes line (one JSON object and its newline), returns the reply parsed.
  nlohmann::json Exchange(const std::string& line, const char* what);
  /// Throws ControllerProcessError: why, with the process's last stderr line.
  [[noreturn]] void Fail(const std::string& why);
  /// A reply's field name as n finite numbers, else Fail.
  Eigen::VectorXd Numbers(const nlohmann::json& reply, const char* name, int n);

 private:
  void DrainErrors();      // what stderr holds now, into errors_tail_

  ExternalCommand command_;
  ControllerChild child_;
  std::string buffer_;        // stdout read but not yet a whole line
  std::string errors_tail_;   // the end of what it wrote on stderr
};

/// A law's own parameters and the command's: what an external law of either kind takes.
template <typename LawParams>
struct ExternalParams : LawParams, ExternalCommand {
  template <typename V>
  void Describe(V& v) {
    LawParams::Describe(v);
    ExternalCommand::Describe(v);
  }
  void Validate() const {
    ValidateIfAny(static_cast<const LawParams&>(*this), 0);
    ExternalCommand::Validate();
  }
};

/// What a twist law in another process asks to see, and so which protocol it speaks: 1
/// (features only, the pliers' blob fields) or 2 (what the scenario has: points, the
/// pliers' blobs only where they are, the images and depth declared, in shared memory).
struct ExternalObservation {
  int protocol = 1;
  bool images = false;          // protocol 2: each camera's RGB image, and the desired ones
  std::string depth = "none";   // protocol 2: none | scalar | dense (privileged)

  template <typename V>
  void Describe(V& v) {
    v("protocol", protocol, "servobench.controller/1 (features) or /2 (what the scenario has, images in shared memory); "
                            "1 | 2, 2 for images or depth");
    v("images", images, "protocol 2: send each camera's RGB image and the desired ones, in shared memory");
    v("depth", depth, "protocol 2: the depth sent: none, the scalar prior, or the dense depth maps and true points "
                      "(privileged); none | scalar | dense, scalar and dense with protocol 2");
  }
  void Validate() const;
};

/// What protocol 2 says of a cycle's observation but its frames and calibration (docs/
/// extending.md): the cycle, the period, the cameras, each camera's points and the desired
/// ones, the pliers' blobs only where blobs have axes, the prior with depth "scalar", the
/// true points with depth "dense". The in-process Python law (python/) gets the same.
nlohmann::json ObservationMessage(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                                  int cycle, double period_s, const std::string& depth);
/// The calibration of the first `count` cameras, as protocol 2 sends it.
nlohmann::json CalibrationJson(const StereoCalibration& calibration, int count);

/// Shared memory for protocol 2's images, named by a path in the first observation that
/// uses it; the process maps it read-only. The law can never make the harness's writes
/// fault (a SIGBUS, had it shrunk the memory under a mapping of the harness's):
/// - sealed: a memfd sized, filled with pages and sealed against shrinking and growing
///   (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL), named /proc/PID/fd/N; the harness writes
///   into its mapping;
/// - copied (where memfd sealing is not there, or SERVOBENCH_SHARED_FRAMES=copied): a
///   POSIX shared-memory object /dev/shm/servobench-PID-N that the harness never maps: it
///   writes each frame into memory of its own and copies it in with pwrite, which a
///   truncated object takes (it grows again) and cannot fault on.
/// The name is given up once that observation is answered (the mappings stay), so nothing
/// is left behind however either side ends.
class SharedFrames {
 public:
  explicit SharedFrames(size_t bytes);   // throws ControllerProcessError
  ~SharedFrames();
  SharedFrames(const SharedFrames&) = delete;
  SharedFrames& operator=(const SharedFrames&) = delete;
  /// Where the frames are written (then Publish()).
  unsigned char* data() { return data_; }
  size_t size() const { return size_; }
  const std::string& path() const { return path_; }
  bool sealed() const { return sealed_; }
  /// What data() holds in [0, bytes), where the law reads it (copied: a pwrite; sealed:
  /// nothing to do). Throws ControllerProcessError.
  void Publish(size_t bytes);
  void Unlink();   // gives up the name (sealed: closes the fd the path names)

 private:
  void MakeSealed();   // false-free: throws, or leaves fd_ < 0 where memfd sealing is not there
  void MakeCopied();

  std::string name_, path_;
  unsigned char* data_ = nullptr;   // sealed: the mapping; copied: memory of the harness's
  std::unique_ptr<unsigned char[]> own_;
  size_t size_ = 0;
  int fd_ = -1;
  bool sealed_ = false, linked_ = false;
};

/// A twist law in another process: the pliers' laws (protocol 1), or any twist law on
/// any scenario with what it declares (protocol 2).
class ExternalController : public Controller {
 public:
  struct Params : ExternalParams<TwistLawParams>, ExternalObservation {
    template <typename V>
    void Describe(V& v) {
      ExternalParams<TwistLawParams>::Describe(v);
      ExternalObservation::Describe(v);
    }
    void Validate() const {
      ExternalParams<TwistLawParams>::Validate();
      ExternalObservation::Validate();
    }
  };
  ExternalController(const Params& params, double control_period_s);
  ~ExternalController() override;
  static ObservationNeeds Needs(const Params& params);

  /// (u, v, θ) per blob, left camera then right (θ in rad), for the trace.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// Unused: the process computes the twist. An empty matrix.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o, const StereoCalibration& c) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// One observation out, one twist back.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  // protocol 2's observation line (the frames written into shared memory first)
  std::string ObservationV2(const StereoBlobObservation& current, const StereoBlobObservation& desired) const;
  // writes images (RGB) and depth maps from `offset` on; their layout as JSON
  nlohmann::json WriteFrames(const StereoBlobObservation& o, size_t* offset) const;

  Params params_;
  std::unique_ptr<ExternalProcess> process_;
  mutable int cycle_ = 0;
  mutable StereoCalibration calibration_;   // the last one sent, and its JSON text
  mutable std::string calibration_text_;
  mutable std::unique_ptr<SharedFrames> frames_;   // protocol 2 with images or depth maps
  mutable bool frames_announced_ = false;
};

/// A TCP-increment law in another process (the head scenarios). Its C is clipped to
/// max_step_m / max_step_rad like every TCP law's.
class ExternalTcpLaw : public TcpServoLaw {
 public:
  using Params = ExternalParams<TcpServoConfig>;
  explicit ExternalTcpLaw(const Params& params);

  TcpServoStep Step(const Eigen::VectorXd& Q, const Eigen::VectorXd& Q_star, const Eigen::VectorXd& Sv,
                    const Eigen::MatrixXd& J_model, const std::vector<bool>& rotational) override;

 protected:
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd&, const Eigen::VectorXd&, const Eigen::MatrixXd& J_model) override {
    return J_model;   // what the process is given
  }

 private:
  std::unique_ptr<ExternalProcess> process_;
  int cycle_ = 0;
};

}  // namespace servobench
