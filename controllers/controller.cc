#include "controllers/controller.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/SVD>

namespace servobench {

const char* InteractionAtName(InteractionAt at) {
  switch (at) {
    case InteractionAt::kCurrent: return "current";
    case InteractionAt::kDesired: return "desired";
    case InteractionAt::kMean: return "mean";
  }
  return "unknown";
}

InteractionAt ParseInteractionAt(const std::string& name) {
  if (name == "current") return InteractionAt::kCurrent;
  if (name == "desired") return InteractionAt::kDesired;
  if (name == "mean") return InteractionAt::kMean;
  throw std::invalid_argument("unknown interaction matrix choice '" + name +
                              "' (known: current, desired, mean)");
}

void ControllerConfig::Validate() const {
  for (int i = 0; i < 6; ++i) {
    if (!(gains[i] > 0 && gains[i] < 2)) {
      throw std::invalid_argument("gain " + std::to_string(i + 1) + " = " +
                                  std::to_string(gains[i]) +
                                  " is out of range (0, 2) (gains are per control cycle)");
    }
  }
  if (angle_unit != "deg" && angle_unit != "rad") {
    throw std::invalid_argument("unknown angle unit '" + angle_unit + "' (known: deg, rad)");
  }
  if (!(control_period_s > 0 && control_period_s <= 1)) {
    throw std::invalid_argument("control period " + std::to_string(control_period_s) +
                                " s is out of range (0, 1]");
  }
}

Controller::Controller(const ControllerConfig& config) : config_(config) { config_.Validate(); }

void RankAndCondition(const Eigen::MatrixXd& L, int* rank, double* condition) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(L);
  const Eigen::VectorXd sigma = svd.singularValues();
  const double tolerance =
      sigma.size() ? sigma[0] * 1e-9 * std::max(L.rows(), L.cols()) : 0.0;
  *rank = 0;
  for (int i = 0; i < sigma.size(); ++i) *rank += sigma[i] > tolerance;
  *condition = sigma.size() >= 6 && sigma[5] > tolerance
                   ? sigma[0] / sigma[5]
                   : std::numeric_limits<double>::infinity();
}

void Controller::Align(StereoBlobObservation*, const StereoBlobObservation&) const {}

ControlStep Controller::Compute(const StereoBlobObservation& observed,
                                const StereoBlobObservation& desired,
                                const StereoCalibration& calibration) const {
  StereoBlobObservation current = observed;
  Align(&current, desired);
  ControlStep step;
  step.features = Features(current);
  step.error = Error(step.features, Features(desired));
  switch (config_.interaction) {
    case InteractionAt::kCurrent:
      step.interaction = InteractionMatrix(current, calibration);
      break;
    case InteractionAt::kDesired:
      step.interaction = InteractionMatrix(desired, calibration);
      break;
    case InteractionAt::kMean:
      step.interaction = 0.5 * (InteractionMatrix(current, calibration) +
                                InteractionMatrix(desired, calibration));
      break;
  }
  RankAndCondition(step.interaction, &step.rank, &step.condition);
  const Eigen::MatrixXd L_pinv =
      step.interaction.completeOrthogonalDecomposition().pseudoInverse();
  step.twist_E = -(config_.gains.asDiagonal() * (L_pinv * step.error)) / config_.control_period_s;
  return step;
}

}  // namespace servobench
