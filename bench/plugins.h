#pragma once
// What specs and records may run: plug-ins (harness/plugin.h), given on the command line
// (--plugin PATH) or named by a spec ("plugins": [...], relative to the spec's folder),
// and the commands of external laws (controllers/external.h). A spec or a record is data
// that people share: a plug-in it names is loaded only with --allow-plugins (Python:
// allow_plugins=True) or when the command line names the same file. A command it names runs
// only with --allow-commands or when the command line gives the same command (--command):
// that gate is the external law's own (controllers/external.h, CheckCommandAllowed).

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace servobench {

/// Loads the plug-in at path once (a second load of the same file does nothing). A
/// missing file, a library that does not load, a missing entry point, another ABI or a
/// name a built-in or another plug-in has already registered is a UsageError naming it.
void LoadPlugin(const std::string& path);

/// What the command line allows a spec to load: the plug-ins it names itself
/// (--plugin) and, with allow_all (--allow-plugins), any.
void SetPluginPolicy(const std::vector<std::string>& command_line_plugins, bool allow_all);

/// Loads the plug-ins a spec (or a sweep folder's spec.json) names, resolved against
/// spec_dir; one the policy does not allow is a UsageError naming what it would have run.
void LoadSpecPlugins(const nlohmann::json& spec, const std::string& spec_dir);

/// A spec's "plugins" with each path made absolute against spec_dir (canonical).
nlohmann::json AbsolutePluginPaths(const nlohmann::json& plugins, const std::string& spec_dir);

/// Every plug-in loaded: [{path, hash}] (hash: FNV-1a of the file), for records.
nlohmann::json LoadedPlugins();

}  // namespace servobench
