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
// goes on. The process runs in a process group of its own, with only stdin, stdout and
// stderr open and SERVOBENCH_CONTROLLER_TOKEN=<token> in its environment; at the end of its
// episode (and on every failure, the handshake's included) its group is killed, and so is
// every process that carries its token (a daemon that left the group), and each is reaped.
// Its stderr is read all along (the last lines kept for a failure's reason), so a law that
// logs never blocks on a full pipe.

#include <memory>
#include <string>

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

/// The process of an external law and everything it starts: started in a process group
/// of its own, with a token in its environment; Stop() (also the destructor) closes its
/// stdin, gives it 0.1 s to exit, then kills its group and every process with its token,
/// and reaps them.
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

  int to = -1, from = -1, errors = -1;   // its stdin, stdout, stderr (ours non-blocking)

 private:
  pid_t pid_ = -1;        // also its process group
  bool reaped_ = false;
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
    LawParams::Validate();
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

/// Shared memory for protocol 2's images: a POSIX shared-memory object made by the
/// harness and named in the first observation that uses it; the process maps it
/// read-only. The name is unlinked once that observation is answered (the mappings
/// stay), so nothing is left behind however either side ends.
class SharedFrames {
 public:
  explicit SharedFrames(size_t bytes);   // throws ControllerProcessError
  ~SharedFrames();
  SharedFrames(const SharedFrames&) = delete;
  SharedFrames& operator=(const SharedFrames&) = delete;
  unsigned char* data() { return data_; }
  size_t size() const { return size_; }
  const std::string& path() const { return path_; }   // /dev/shm/servobench-PID-N
  void Unlink();

 private:
  std::string name_, path_;
  unsigned char* data_ = nullptr;
  size_t size_ = 0;
  bool linked_ = false;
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
