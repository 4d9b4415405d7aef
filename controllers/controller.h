#pragma once
// The controller interface and the image-based law shared by the blob controllers:
// T = −Λ L⁺ (s − s*) / Δt (Cervera et al., eq. 20). The gain Λ is per control cycle, as
// in the paper's 30 Hz loop: each cycle asks for the fraction Λ of the error to go.

#include <memory>
#include <string>

#include <Eigen/Core>

#include "controllers/features.h"
#include "geometry/spatial.h"

namespace servobench {

enum class InteractionAt { kCurrent, kDesired, kMean };
const char* InteractionAtName(InteractionAt at);
/// "current", "desired" or "mean"; throws std::invalid_argument otherwise.
InteractionAt ParseInteractionAt(const std::string& name);

struct ControllerConfig {
  std::string name;                                  // registry name
  Vector6d gains = Vector6d::Constant(0.1);          // diagonal of Λ, per cycle, in (0, 2)
  InteractionAt interaction = InteractionAt::kCurrent;
  double control_period_s = 1.0 / 30;
  // the unit of line-angle features (blob2d): "deg" or "rad". It sets how the law's least
  // squares weighs an angle error against pixel errors. The paper's vision boards gave
  // orientations in degrees (±1°), and only degrees reproduce its 2D results: with
  // radians the rotation seen through the line angles alone counts ~57x less.
  std::string angle_unit = "deg";

  void Validate() const;   // throws std::invalid_argument naming the bad field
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
  explicit Controller(const ControllerConfig& config);
  virtual ~Controller() = default;

  const ControllerConfig& config() const { return config_; }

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

  /// One cycle of the law.
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const;

 private:
  ControllerConfig config_;
};

/// Rank and condition number of a matrix with 6 columns, from its singular values.
void RankAndCondition(const Eigen::MatrixXd& L, int* rank, double* condition);

}  // namespace servobench
