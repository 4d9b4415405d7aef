#pragma once
// The one registry template: plug-ins of one kind by name (twist laws, TCP-increment
// laws, scenarios, metrics). Each plug-in registers itself from its own file:
//
//   [[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<MyLaw>(…));
//
// (the libraries are linked whole, so that no such file is dropped). Entries are kept in
// name order, whatever the order the files' initialisers ran in. An Entry is any struct with
// `name` and `description` members; what else it carries (a factory, its parameters'
// defaults) is the kind's business.

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "config/config_error.h"

namespace servobench {

template <typename Entry>
class Registry {
 public:
  /// kind names the plug-ins in messages ("controller", "scenario").
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  /// Throws std::logic_error on a duplicate name (a programming error, not user input).
  /// Returns true, for a file's registering initialiser.
  bool Register(Entry entry) {
    if (Has(entry.name)) throw std::logic_error(kind_ + " '" + entry.name + "' registered twice");
    auto at = entries_.begin();
    while (at != entries_.end() && at->name < entry.name) ++at;
    entries_.insert(at, std::move(entry));
    return true;
  }
  /// The entry called name; throws ConfigError listing the known names.
  const Entry& Find(const std::string& name) const {
    for (const Entry& e : entries_) {
      if (e.name == name) return e;
    }
    throw ConfigError("unknown " + kind_ + " '" + name + "' (known: " + Names() + ")");
  }
  bool Has(const std::string& name) const {
    for (const Entry& e : entries_) {
      if (e.name == name) return true;
    }
    return false;
  }
  const std::vector<Entry>& entries() const { return entries_; }
  const std::string& kind() const { return kind_; }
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

}  // namespace servobench
