// The law registries. Each law registers itself from its own file (registry.h).

#include "controllers/registry.h"

namespace servobench {

ControllerRegistry& Controllers() {
  static ControllerRegistry registry("controller");
  return registry;
}

TcpServoRegistry& TcpServoLaws() {
  static TcpServoRegistry registry("TCP servo law");
  return registry;
}

std::unique_ptr<Controller> MakeController(const std::string& name, const Json& params, double control_period_s) {
  const auto& law = Controllers().Find(name);
  return law.make(law.resolve(params, "$"), control_period_s);
}

std::unique_ptr<TcpServoLaw> MakeTcpServoLaw(const std::string& name, const Json& params) {
  const auto& law = TcpServoLaws().Find(name);
  return law.make(law.resolve(params, "$"), 0);
}

}  // namespace servobench
