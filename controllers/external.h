#pragma once
// external: a law computed by another process, in any language. The harness starts
// `command` (through /bin/sh) once per episode and speaks JSON Lines on its stdin and
// stdout, protocol "servobench.controller/1" (README, "External controllers"):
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
// A reply that is late (timeout_s), not JSON, of the wrong size or not finite, or a
// process that exits, throws ControllerProcessError with the process's last stderr line:
// the loop ends the episode with reason controller_error, and a sweep goes on.

#include <string>

#include <nlohmann/json.hpp>

#include "controllers/controller.h"
#include "controllers/tcp_servo.h"

namespace servobench {

/// The external law failed; what() names how, and its last line on stderr.
class ControllerProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What an external law takes besides its kind's own parameters.
struct ExternalCommand {
  std::string command;      // run by /bin/sh -c; it must be allowed (--allow-commands)
  double timeout_s = 1.0;   // for the handshake and each reply
  template <typename V>
  void Describe(V& v) {
    v("command", command);
    v("timeout_s", timeout_s);
  }
  void Validate() const;   // the timeout; the command is checked where it runs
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
  ExternalCommand command_;
  int pid_ = -1, to_ = -1, from_ = -1, errors_ = -1;
  std::string buffer_;   // stdout read but not yet a whole line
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

/// A twist law in another process (the pliers).
class ExternalController : public Controller {
 public:
  using Params = ExternalParams<TwistLawParams>;
  ExternalController(const Params& params, double control_period_s);

  /// (u, v, θ) per blob, left camera then right (θ in rad), for the trace.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// Unused: the process computes the twist. An empty matrix.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o, const StereoCalibration& c) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// One observation out, one twist back.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  std::unique_ptr<ExternalProcess> process_;
  mutable int cycle_ = 0;
  mutable StereoCalibration calibration_;   // the last one sent, and its JSON text
  mutable std::string calibration_text_;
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
