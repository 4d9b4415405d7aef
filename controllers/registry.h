#pragma once
// Registries of plug-ins by name, one per kind, each filled in one place (register.cc):
// the twist controllers (Cervera et al.'s and any other law of the Controller interface)
// and the TCP-increment laws (Pauli et al.'s and its baselines, tcp_servo.h). Adding a law
// is one file and one line there.

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "controllers/controller.h"
#include "controllers/tcp_servo.h"

namespace servobench {

/// Products made from a Config whose `name` picks the entry.
template <typename Config, typename Product>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Product>(const Config&)>;
  struct Entry {
    std::string name;
    std::string description;
    Factory make;
  };

  /// kind names the plug-ins in messages ("controller", "TCP servo law").
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  /// Throws std::logic_error on a duplicate name.
  void Register(Entry entry) {
    if (Has(entry.name)) throw std::logic_error(kind_ + " '" + entry.name + "' registered twice");
    entries_.push_back(std::move(entry));
  }
  /// Makes config.name's product; throws std::invalid_argument listing the known names.
  std::unique_ptr<Product> Create(const Config& config) const {
    for (const Entry& e : entries_) {
      if (e.name == config.name) return e.make(config);
    }
    throw std::invalid_argument("unknown " + kind_ + " '" + config.name + "' (known: " + Names() + ")");
  }
  bool Has(const std::string& name) const {
    for (const Entry& e : entries_) {
      if (e.name == name) return true;
    }
    return false;
  }
  const std::vector<Entry>& entries() const { return entries_; }
  /// "blob2d, blob3d, …"
  std::string Names() const {
    std::string names;
    for (const Entry& e : entries_) names += (names.empty() ? "" : ", ") + e.name;
    return names;
  }

 private:
  std::string kind_;
  std::vector<Entry> entries_;
};

using ControllerRegistry = Registry<ControllerConfig, Controller>;
using ControllerEntry = ControllerRegistry::Entry;
using ControllerFactory = ControllerRegistry::Factory;
using TcpServoRegistry = Registry<TcpServoConfig, TcpServoLaw>;
using TcpServoEntry = TcpServoRegistry::Entry;
using TcpServoFactory = TcpServoRegistry::Factory;

/// The registry with every twist controller of the project (register.cc).
const ControllerRegistry& Controllers();
/// Every TCP-increment law of the project (register.cc).
const TcpServoRegistry& TcpServoLaws();

}  // namespace servobench
