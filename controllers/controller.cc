#include "controllers/controller.h"

#include <cmath>
#include <limits>
#include <algorithm>
#include <stdexcept>

#include <Eigen/SVD>

#include "config/json_archive.h"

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
  throw ConfigError("unknown interaction matrix choice '" + name +
                    "' (known: current, desired, mean)");
}

void AdaptiveGain::Validate() const {
  if (!enabled()) return;
  Require(zero > 0 && zero < 2,
          "zero = " + FormatNumber(zero) +
              " is out of range (0, 2) (adaptive gain λ0, the gain at zero error)");
  Require(infinity > 0 && infinity <= zero,
          "infinity = " + FormatNumber(infinity) + " is out of range (0, zero = " +
              FormatNumber(zero) + "] (adaptive gain λ∞, the gain at infinite error)");
  Require(slope > 0,
          "slope = " + FormatNumber(slope) +
              " must be > 0 (adaptive gain λ'0, the magnitude of the slope at zero error)");
}

double AdaptiveGain::At(double x) const {
  const double a = zero - infinity;
  // λ0 = λ∞ is a constant gain (ViSP: coefficient b = 0)
  if (a <= 0) return zero;
  return a * std::exp(-slope * x / a) + infinity;
}

void TwistLawParams::Validate() const {
  adaptive_gain.Validate();
}

std::vector<FlagAlias> TwistLawParams::Flags() {
  FlagAlias gain{"--gain", "scalar gain λ per control cycle: every entry of Λ (paper: 0.1 for 2D)", 1, nullptr};
  gain.apply = [](const std::vector<std::string>& v, Json* config) {
    (*config)["controller"]["gains"] = std::vector<double>(6, FlagNumber("--gain", v[0]));
  };
  FlagAlias gains{"--gains", "diagonal gains g1,...,g6 per cycle (paper 3D: 0.025 x3, 0.0025 x3)", 1, nullptr};
  gains.apply = [](const std::vector<std::string>& v, Json* config) {
    std::vector<double> g;
    size_t start = 0;
    while (start <= v[0].size()) {
      const size_t comma = std::min(v[0].find(',', start), v[0].size());
      g.push_back(FlagNumber("--gains", v[0].substr(start, comma - start)));
      start = comma + 1;
    }
    if (g.size() != 6) throw ConfigError("--gains needs 6 comma-separated values, got " + std::to_string(g.size()));
    (*config)["controller"]["gains"] = g;
  };
  return {gain, gains,
          PathFlag("--interaction", "controller.interaction", "interaction matrix at current (default) | desired | mean features")};
}

Controller::Controller(const TwistLawParams& params, double control_period_s)
    : params_(params), control_period_s_(control_period_s) {
  ValidateConfig(params_);
  interaction_ = ParseInteractionAt(params_.interaction);
  Require(control_period_s > 0 && control_period_s <= 1,
          "control period " + std::to_string(control_period_s) + " s is out of range (0, 1]");
}

void Controller::Align(StereoBlobObservation*, const StereoBlobObservation&) const {}

// the same cut-off as the rank: a direction the trace calls missing gets no motion
Eigen::MatrixXd Controller::Inverse(const Eigen::MatrixXd& L) const { return TruncatedPseudoInverse(L); }

ControlStep Controller::Compute(const StereoBlobObservation& observed,
                                const StereoBlobObservation& desired,
                                const StereoCalibration& calibration) const {
  StereoBlobObservation current = observed;
  Align(&current, desired);
  ControlStep step;
  step.features = Features(current);
  step.error = Error(step.features, Features(desired));
  step.interaction = ChosenInteraction(
      [&](const StereoBlobObservation& o) { return InteractionMatrix(o, calibration); }, current,
      desired);
  SolveTwist(&step);
  return step;
}

Eigen::MatrixXd Controller::ChosenInteraction(
    const std::function<Eigen::MatrixXd(const StereoBlobObservation&)>& interaction_at,
    const StereoBlobObservation& current, const StereoBlobObservation& desired) const {
  switch (interaction_) {
    case InteractionAt::kCurrent: return interaction_at(current);
    case InteractionAt::kDesired: return interaction_at(desired);
    case InteractionAt::kMean: return 0.5 * (interaction_at(current) + interaction_at(desired));
  }
  throw std::logic_error("unknown interaction matrix choice");
}

Eigen::MatrixXd Controller::ChosenInteraction(const Eigen::MatrixXd& at_current,
                                              const Eigen::MatrixXd& at_desired) const {
  switch (interaction_) {
    case InteractionAt::kCurrent: return at_current;
    case InteractionAt::kDesired: return at_desired;
    case InteractionAt::kMean: return 0.5 * (at_current + at_desired);
  }
  throw std::logic_error("unknown interaction matrix choice");
}

Vector6d Controller::Gains(const Eigen::VectorXd& error) const {
  const AdaptiveGain& adaptive = params_.adaptive_gain;
  if (!adaptive.enabled()) return params_.gains;
  const double size = error.size() ? error.cwiseAbs().maxCoeff() : 0.0;
  return params_.gains * (adaptive.At(size) / adaptive.zero);
}

void Controller::SolveTwist(ControlStep* step) const {
  RankAndCondition(step->interaction, &step->rank, &step->condition);
  const Eigen::MatrixXd L_pinv = Inverse(step->interaction);
  step->twist_E =
      -(Gains(step->error).asDiagonal() * (L_pinv * step->error)) / control_period_s_;
}

}  // namespace servobench
