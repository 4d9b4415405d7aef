// The scenario registry. Each scenario registers itself from its own file (scenario.h).

#include "harness/scenario.h"

namespace servobench {

ScenarioRegistry& Scenarios() {
  static ScenarioRegistry registry("scenario");
  return registry;
}

}  // namespace servobench
