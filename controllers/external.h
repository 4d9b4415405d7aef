#pragma once
// external: a twist law computed by another process, in any language. The harness starts
// `command` (through /bin/sh) once per episode and speaks JSON Lines on its stdin and
// stdout, protocol "servobench.controller/1" (README, "External controllers"):
//   harness → {"protocol": "servobench.controller/1", "params": {...}, "period_s": Δt}
//   process → {"protocol": "servobench.controller/1"}
// then every control cycle one observation line and one reply,
//   harness → {"blobs": [{"image": [[u, v, θ], [u, v, θ]], "p_E", "d_E", "n_C": [l, r]}],
//              "calibration": [{fu, fv, u0, v0, width, height, X_EC}, {...}],
//              "cycle": k, "desired": [...as blobs], "period_s": Δt}
//   process → {"twist_E": [vx, vy, vz, wx, wy, wz]}
// (θ in rad, the believed calibration, X_EC as {rotation: rows, translation}).
// A reply that is late (timeout_s), not JSON, of the wrong size or not finite, or a
// process that exits, throws ControllerProcessError with the process's last stderr line:
// the loop ends the episode with reason controller_error, and a sweep goes on.

#include <string>

#include <nlohmann/json.hpp>

#include "controllers/controller.h"

namespace servobench {

/// The external law failed; what() names how, and its last line on stderr.
class ControllerProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ExternalController : public Controller {
 public:
  struct Params : TwistLawParams {
    std::string command;      // run by /bin/sh -c; it must be allowed (--allow-commands)
    double timeout_s = 1.0;   // for the handshake and each reply
    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("command", command);
      v("timeout_s", timeout_s);
    }
    void Validate() const;   // the timeout; the command is checked where it runs
  };
  /// Starts the process and checks its handshake; throws ControllerProcessError.
  ExternalController(const Params& params, double control_period_s);
  ~ExternalController() override;

  /// (u, v, θ) per blob, left camera then right (θ in rad), for the trace.
  Eigen::VectorXd Features(const StereoBlobObservation& o) const override;
  /// Unused: the process computes the twist. An empty matrix.
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o, const StereoCalibration& c) const override;
  Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const override;
  /// One observation out, one twist back.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override;

 private:
  nlohmann::json Exchange(const std::string& line, const char* what) const;
  [[noreturn]] void Fail(const std::string& why) const;

  Params params_;
  int pid_ = -1, to_ = -1, from_ = -1, errors_ = -1;
  mutable std::string buffer_;   // stdout read but not yet a whole line
  mutable int cycle_ = 0;
  mutable StereoCalibration calibration_;   // the last one sent, and its JSON text
  mutable std::string calibration_text_;
};

}  // namespace servobench
