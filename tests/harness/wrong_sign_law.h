#pragma once
// A law with its twist negated: the negative control of a law's closed-loop test (a sign
// error in L or in the law must show as an episode that does not converge). Register it
// under a test-only name: LawEntryFor<WrongSign<MyLaw>>("test_my_law_wrong_sign", "...").

#include "controllers/controller.h"

namespace servobench::testing {

template <typename Law>
class WrongSign : public Law {
 public:
  using Law::Law;
  ControlStep Compute(const StereoBlobObservation& current, const StereoBlobObservation& desired,
                      const StereoCalibration& calibration) const override {
    ControlStep step = Law::Compute(current, desired, calibration);
    step.twist_E = -step.twist_E;
    return step;
  }
};

}  // namespace servobench::testing
