#pragma once
// The controller registry: every control law by name, filled in one place (register.cc).
// Adding a controller is one file and one line there.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "controllers/controller.h"

namespace servobench {

using ControllerFactory = std::function<std::unique_ptr<Controller>(const ControllerConfig&)>;

struct ControllerEntry {
  std::string name;
  std::string description;
  ControllerFactory make;
};

class ControllerRegistry {
 public:
  void Register(ControllerEntry entry);   // throws std::logic_error on a duplicate name
  /// Makes config.name's controller; throws std::invalid_argument listing the known names.
  std::unique_ptr<Controller> Create(const ControllerConfig& config) const;
  const std::vector<ControllerEntry>& entries() const { return entries_; }
  std::string Names() const;              // "blob2d, blob3d, …"

 private:
  std::vector<ControllerEntry> entries_;
};

/// The registry with every controller of the project (register.cc).
const ControllerRegistry& Controllers();

}  // namespace servobench
