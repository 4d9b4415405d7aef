#pragma once
// The controller interface and the image-based law shared by the blob controllers:
// T = −Λ L⁺ (s − s*) / Δt (Cervera et al., eq. 20). The gain Λ is per control cycle, as
// in the paper's 30 Hz loop: each cycle asks for the fraction Λ of the error to go.
// Optionally Λ adapts to the error's size (ViSP's vpAdaptiveGain, AdaptiveGain below).

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "config/config_error.h"
#include "config/flag_alias.h"
#include "controllers/features.h"
#include "controllers/matrix_rank.h"
#include "geometry/spatial.h"

namespace servobench {

enum class InteractionAt { kCurrent, kDesired, kMean };
const char* InteractionAtName(InteractionAt at);
/// "current", "desired" or "mean"; throws ConfigError otherwise.
InteractionAt ParseInteractionAt(const std::string& name);

/// ViSP's adaptive gain (vpAdaptiveGain::initStandard): a gain high near the goal, where
/// the error is small and the linearisation good, and lower far from it, where a constant
/// gain asks for fast, badly predicted motion:
///   λ(x) = (λ0 − λ∞) exp(−λ'0 x / (λ0 − λ∞)) + λ∞,   x = ‖e‖∞ (as ViSP: the largest
/// |error component|, in the law's feature units), so λ(0) = λ0, λ(x → ∞) = λ∞ and
/// λ'(0) = −λ'0 (λ'0 is the magnitude of the slope at zero, which is negative).
/// All three 0 (the default): off, the gains are constant.
/// How it acts: it *scales* the configured diagonal Λ, Λ_eff = Λ · λ(‖e‖∞) / λ0. So the
/// gains stay the gains at zero error, their ratios (per-axis gains, the partitioned
/// law's γ_z, γ_ωz) are kept, and since λ ≤ λ0 no cycle ever asks for more than the
/// validated Λ < 2. With all gains equal to λ0 it is ViSP's law exactly.
struct AdaptiveGain {
  double zero = 0;       // λ0, the gain at zero error, in (0, 2)
  double infinity = 0;   // λ∞, the gain as the error grows without bound, in (0, zero]
  double slope = 0;      // λ'0 > 0, the magnitude of λ's slope at zero error (per feature unit)

  template <typename V>
  void Describe(V& v) {
    v("zero", zero, "λ0, the gain at zero error, per control cycle (0 with the other two: off, Λ constant); "
                    "0 or (0, 2), with infinity in (0, zero] and slope > 0");
    v("infinity", infinity, "λ∞, the gain as the error grows without bound (0 with the other two: off); "
                            "0 or (0, 2), at most zero");
    v("slope", slope, "λ'0, the magnitude of λ's slope at zero error, per feature unit (0 with the other two: off); "
                      "0 or (0, inf), with zero and infinity set");
  }
  void Validate() const;   // off (all 0), or 0 < infinity ≤ zero < 2 and slope > 0
  bool enabled() const { return zero != 0 || infinity != 0 || slope != 0; }
  /// λ(x) for an error of size x ≥ 0 (λ0 when equal to λ∞: a constant gain).
  double At(double x) const;
};

/// What every twist law takes; a law with parameters of its own derives its Params from
/// this and lists them after these in its Describe.
struct TwistLawParams {
  Vector6d gains = Vector6d::Constant(0.1);   // diagonal of Λ, per control cycle, in (0, 2)
  std::string interaction = "current";        // L at the current, desired or mean features
  AdaptiveGain adaptive_gain;                 // off by default: Λ constant

  template <typename V>
  void Describe(V& v) {
    v("gains", gains, "diagonal of the gain Λ, per control cycle; (0, 2)");
    v("interaction", interaction, "the features the interaction matrix L is taken at; current | desired | mean");
    v("adaptive_gain", adaptive_gain);
  }
  void Validate() const;   // throws ConfigError naming the bad field
  /// --gain, --gains, --interaction (every twist law's; a law adds its own to these).
  static std::vector<FlagAlias> Flags();
  /// A summary's group key always names the gains, after the other differing fields.
  static std::vector<GroupKeyField> KeyFields() { return {{"gains", "gains", true}}; }
};

/// What a law throws when it cannot go on for a reason of its own (feature_ibvs: too few
/// RANSAC inliers): the loop ends the episode with reason() and what() as its detail.
class LawFailure : public std::runtime_error {
 public:
  LawFailure(std::string reason, const std::string& detail) : std::runtime_error(detail), reason_(std::move(reason)) {}
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
};

struct ControlStep {
  Vector6d twist_E = Vector6d::Zero();   // T = (v, ω) of the end effector, in E
  Eigen::VectorXd features;              // s
  Eigen::VectorXd error;                 // s − s*, angles wrapped, directions aligned
  Eigen::MatrixXd interaction;           // L (rows × 6)
  int rank = 0;                          // of L
  double condition = 0;                  // σ_max / σ_min of L (∞ below rank 6)
  bool has_interaction = true;           // false: L is not the harness's to know (another
                                         // process's law): no rank, no condition recorded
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

  /// One cycle of the law: T = −Λ L⁺ e / Δt, L⁺ = Inverse(L).
  /// A law that computes its twist otherwise (another process: external.h) overrides it.
  virtual ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                              const StereoCalibration& calibration) const;

  /// The diagonal of Λ this cycle for error e: the gains, scaled by the adaptive gain
  /// λ(‖e‖∞)/λ0 when that is on.
  Vector6d Gains(const Eigen::VectorXd& error) const;

  /// The inverse of L the twist uses: the pseudo-inverse with the rank cut-off
  /// (TruncatedPseudoInverse) unless a law changes it, e.g. damped least squares:
  ///   return (L.transpose() * L + μ² I).inverse() * L.transpose();
  virtual Eigen::MatrixXd Inverse(const Eigen::MatrixXd& L) const;

 protected:
  /// L at the configured choice (current, desired or their mean), from the law's L at one
  /// observation; only the observations the choice needs are evaluated.
  Eigen::MatrixXd ChosenInteraction(
      const std::function<Eigen::MatrixXd(const StereoBlobObservation&)>& interaction_at,
      const StereoBlobObservation& current, const StereoBlobObservation& desired) const;
  /// The same from L at the current and at the desired observation, both computed.
  Eigen::MatrixXd ChosenInteraction(const Eigen::MatrixXd& at_current,
                                    const Eigen::MatrixXd& at_desired) const;
  /// The end of every cycle of the law, for a step whose error and interaction are set:
  /// rank, condition and T = −Λ_eff Inverse(L) e / Δt.
  void SolveTwist(ControlStep* step) const;

 private:
  TwistLawParams params_;
  InteractionAt interaction_;
  double control_period_s_;
};

}  // namespace servobench
