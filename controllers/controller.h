#pragma once
// The controller interface and the image-based law shared by the blob controllers:
// T = −Λ L⁺ (s − s*) / Δt (Cervera et al., eq. 20). The gain Λ is per control cycle, as
// in the paper's 30 Hz loop: each cycle asks for the fraction Λ of the error to go.

#include <memory>
#include <string>

#include <Eigen/Core>

#include "config/config_error.h"
#include "controllers/features.h"
#include "geometry/spatial.h"

namespace servobench {

enum class InteractionAt { kCurrent, kDesired, kMean };
const char* InteractionAtName(InteractionAt at);
/// "current", "desired" or "mean"; throws ConfigError otherwise.
InteractionAt ParseInteractionAt(const std::string& name);

/// What every twist law takes; a law with parameters of its own derives its Params from
/// this and lists them after these in its Describe.
struct TwistLawParams {
  Vector6d gains = Vector6d::Constant(0.1);   // diagonal of Λ, per control cycle, in (0, 2)
  std::string interaction = "current";        // L at the current, desired or mean features

  template <typename V>
  void Describe(V& v) {
    v("gains", gains);
    v("interaction", interaction);
  }
  void Validate() const;   // throws ConfigError naming the bad field
};

struct ControlStep {
  Vector6d twist_E = Vector6d::Zero();   // T = (v, ω) of the end effector, in E
  Eigen::VectorXd features;              // s
  Eigen::VectorXd error;                 // s − s*, angles wrapped, directions aligned
  Eigen::MatrixXd interaction;           // L (rows × 6)
  int rank = 0;                          // of L
  double condition = 0;                  // σ_max / σ_min of L (∞ below rank 6)
};

class Controller {
 public:
  /// control_period_s: Δt of the law, the control period the loop actually runs.
  Controller(const TwistLawParams& params, double control_period_s);
  virtual ~Controller() = default;

  const TwistLawParams& params() const { return params_; }
  double control_period_s() const { return control_period_s_; }

  /// The feature vector s of an observation.
  virtual Eigen::VectorXd Features(const StereoBlobObservation& o) const = 0;
  /// The interaction matrix L (ṡ = L T, T the end-effector twist in E) at an observation.
  virtual Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o,
                                            const StereoCalibration& calibration) const = 0;
  /// s − s*, with angles wrapped and line directions sign-aligned.
  virtual Eigen::VectorXd Error(const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) const = 0;

  /// Resolves sign ambiguities of the current observation against the desired one
  /// (e.g. the direction of an undirected 3D line); the default changes nothing.
  virtual void Align(StereoBlobObservation* current, const StereoBlobObservation& desired) const;

  /// One cycle of the law: T = −Λ L⁺ e / Δt, L⁺ with the rank cut-off the step reports.
  /// A law that computes its twist otherwise (another process: external.h) overrides it.
  virtual ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                              const StereoCalibration& calibration) const;

 private:
  TwistLawParams params_;
  InteractionAt interaction_;
  double control_period_s_;
};

/// Rank and condition number of a matrix with 6 columns, from its singular values: σ_i
/// counts when above RankTolerance(L).
void RankAndCondition(const Eigen::MatrixXd& L, int* rank, double* condition);
/// The singular-value cut-off of rank and pseudo-inverse: σ_max · 1e-9 · max(rows, cols).
double RankTolerance(const Eigen::VectorXd& sigma, const Eigen::MatrixXd& L);
/// The pseudo-inverse that inverts only the singular values RankAndCondition counts.
Eigen::MatrixXd TruncatedPseudoInverse(const Eigen::MatrixXd& L);

}  // namespace servobench
