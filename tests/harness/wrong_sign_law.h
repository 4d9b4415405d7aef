#pragma once
// A law with its twist negated: the negative control of a law's closed-loop test (a sign
// error in L or in the law must show as an episode that does not converge). Register it
// under a test-only name: LawEntryFor<WrongSign<MyLaw>>("test_my_law_wrong_sign", "...").

#include <gtest/gtest.h>

#include "controllers/controller.h"
#include "harness/episode.h"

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

/// What a wrong-signed law's episode must end in: away from the goal, not converged.
inline void ExpectDrivenAway(const EpisodeRecord& r) {
  EXPECT_TRUE(r.metrics.reason == "diverged" || r.metrics.reason == "features_left_image" ||
              r.metrics.reason == "features_lost")
      << r.metrics.reason;
}

}  // namespace servobench::testing
