#pragma once
// Measurement-based laws that move the tool centre point by increments (Pauli et al.,
// eqs. 1–3 and 7): Sv(t+1) = Sv(t) + C(t), C(t) = s J†(Q* − Q(t)) while the error is above
// η. With as many measurements as controls that is the paper's ‖Q* − Q‖ > η; with more
// (the 4×3 stereo case) η is applied to J J†(Q* − Q), the part of the error a motion can
// remove, since measured points that are not exactly one scene point leave a residual
// no motion reaches (and the paper's test would then never stop the servo).
// The task (optical axis, insertion) says what Q and Sv are and supplies, every cycle,
// the Jacobian its projection matrices give at the current state (eq. 6, 8); a law decides
// which Jacobian it uses. Each registers itself (registry.h), like the twist laws. Its
// error is s − s* = Q − Q*, as every law's; the paper's C uses Q* − Q = −(s − s*).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "config/flag_alias.h"

namespace servobench {

/// What every TCP-increment law takes (a law with parameters of its own derives from it).
struct TcpServoConfig {
  double servo_factor = 0.5;                  // s, in (0, 2]
  double eta_px = 0.5;                        // η: no step while ‖Q* − Q‖ ≤ η (pixels)
  double max_step_m = 0.02;                   // each translation component of C is clipped
  double max_step_rad = 0.05;                 // each rotation component of C is clipped

  template <typename V>
  void Describe(V& v) {
    v("servo_factor", servo_factor, "s, the fraction of the step J†(Q* − Q) taken each cycle; (0, 2]");
    v("eta_px", eta_px, "η: no step while the removable error ‖J J†(Q* − Q)‖ ≤ η, px; [0, 50]");
    v("max_step_m", max_step_m, "each translation component of the increment C clipped to this, m; (0, 0.2]");
    v("max_step_rad", max_step_rad, "each rotation component of the increment C clipped to this, rad; (0, 0.5]");
  }
  /// --servo-factor, --eta (every TCP-increment law's).
  /// A summary's group key always names s and η, first in its brackets.
  static std::vector<GroupKeyField> KeyFields() { return {{"servo_factor", "s", false}, {"eta_px", "eta", false}}; }
  static std::vector<FlagAlias> Flags() {
    return {PathFlag("--servo-factor", "controller.servo_factor", "the law's s (default 0.5)"),
            PathFlag("--eta", "controller.eta_px", "the law's stop threshold η in px (default 0.5)")};
  }
};

struct TcpServoStep {
  Eigen::VectorXd C;        // the increment of Sv (zero once within η)
  Eigen::VectorXd error;    // Q − Q* (s − s*, the sign of every law's error)
  Eigen::MatrixXd J;        // the Jacobian the law used
  double condition = 0;     // of J
  int rank = 0;             // of J (matrix_rank.h: the tolerance of every law)
  double residual = 0;      // ‖(I − J J†)(Q − Q*)‖: the error no increment can remove
  bool within_eta = false;  // ‖J J† (Q* − Q)‖ ≤ η
};

class TcpServoLaw {
 public:
  explicit TcpServoLaw(const TcpServoConfig& config);
  virtual ~TcpServoLaw() = default;

  /// One cycle. J_model: ∂Q/∂Sv from the projection matrices at the current Sv (m × n,
  /// m ≥ n); rotational components of Sv are those flagged in rotational (may be empty).
  /// Throws std::domain_error when the Jacobian used is rank deficient.
  /// A law that computes its increment otherwise (another process: external.h) overrides it.
  virtual TcpServoStep Step(const Eigen::VectorXd& Q, const Eigen::VectorXd& Q_star,
                    const Eigen::VectorXd& Sv, const Eigen::MatrixXd& J_model,
                    const std::vector<bool>& rotational = {});
  const TcpServoConfig& config() const { return config_; }

 protected:
  /// The Jacobian this law uses this cycle.
  virtual Eigen::MatrixXd Jacobian(const Eigen::VectorXd& Q, const Eigen::VectorXd& Sv,
                                   const Eigen::MatrixXd& J_model) = 0;

 private:
  TcpServoConfig config_;
};

/// The paper's law: J from the projection matrices at the current state, every cycle.
class ProjectionJacobianLaw : public TcpServoLaw {
 public:
  using Params = TcpServoConfig;
  using TcpServoLaw::TcpServoLaw;

 protected:
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd&, const Eigen::VectorXd&,
                           const Eigen::MatrixXd& J_model) override { return J_model; }
};

/// Baseline: the Jacobian of the first cycle, kept (a constant image Jacobian).
class InitialJacobianLaw : public TcpServoLaw {
 public:
  using Params = TcpServoConfig;
  using TcpServoLaw::TcpServoLaw;

 protected:
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd&, const Eigen::VectorXd&,
                           const Eigen::MatrixXd& J_model) override;

 private:
  Eigen::MatrixXd J0_;
};

/// Baseline, uncalibrated servoing (Jägersand; Hosoda and Asada): the first cycle's model
/// Jacobian, then Broyden's rank-one updates from the measured ΔQ and the executed ΔSv
/// only; the projection matrices are never consulted again.
class BroydenLaw : public TcpServoLaw {
 public:
  using Params = TcpServoConfig;
  using TcpServoLaw::TcpServoLaw;

 protected:
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd& Q, const Eigen::VectorXd& Sv,
                           const Eigen::MatrixXd& J_model) override;

 private:
  Eigen::MatrixXd J_;
  Eigen::VectorXd last_Q_, last_Sv_;
};

}  // namespace servobench
