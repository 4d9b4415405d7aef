#include "controllers/registry.h"

#include <stdexcept>

namespace servobench {

void ControllerRegistry::Register(ControllerEntry entry) {
  for (const ControllerEntry& e : entries_) {
    if (e.name == entry.name) throw std::logic_error("controller '" + e.name + "' registered twice");
  }
  entries_.push_back(std::move(entry));
}

std::unique_ptr<Controller> ControllerRegistry::Create(const ControllerConfig& config) const {
  for (const ControllerEntry& e : entries_) {
    if (e.name == config.name) return e.make(config);
  }
  throw std::invalid_argument("unknown controller '" + config.name + "' (known: " + Names() + ")");
}

std::string ControllerRegistry::Names() const {
  std::string s;
  for (const ControllerEntry& e : entries_) s += (s.empty() ? "" : ", ") + e.name;
  return s;
}

}  // namespace servobench
