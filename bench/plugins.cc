#include "bench/plugins.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "bench/sweep_spec.h"
#include "harness/errors.h"
#include "harness/plugin.h"

namespace servobench {
namespace fs = std::filesystem;
namespace {

struct Policy {
  std::vector<std::string> allowed;   // canonical paths
  bool allow_all = false;
};
Policy& ThePolicy() {
  static Policy policy;
  return policy;
}

nlohmann::json& Loaded() {
  static nlohmann::json loaded = nlohmann::json::array();
  return loaded;
}

// A plug-in whose registration calls exit() would end the command with its status (0, say)
// and nothing run: while a registration runs, an exit handler makes that a one-line
// failure with the usage exit code instead.
std::string& Registering() {
  static std::string path;   // the plug-in whose registration is running, if any
  return path;
}
void RefuseExitDuringRegistration() {
  if (Registering().empty()) return;
  std::fprintf(stderr, "servobench: plugin '%s': its registration called exit() instead of returning\n",
               PrintableText(Registering()).c_str());
  std::fflush(stderr);
  _exit(2);
}

std::string Canonical(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::canonical(path, ec);
  return ec ? fs::absolute(path).lexically_normal().string() : p.string();
}

}  // namespace

void LoadPlugin(const std::string& given) {
  const std::string path = Canonical(given);
  for (const nlohmann::json& p : Loaded()) {
    if (p["path"] == path) return;
  }
  if (!fs::is_regular_file(path)) throw UsageError("plugin '" + given + "': no such file");
  // RTLD_NOW: a symbol it lacks is an error now, not a crash mid-sweep
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw UsageError("plugin '" + given + "': " + dlerror());
  using AbiFunction = int (*)();
  using RegisterFunction = void (*)(PluginRegistries&);
  const auto abi = reinterpret_cast<AbiFunction>(dlsym(handle, "servobench_plugin_abi"));
  const auto registration = reinterpret_cast<RegisterFunction>(dlsym(handle, "servobench_plugin_register"));
  if (!abi || !registration) {
    dlclose(handle);
    throw UsageError("plugin '" + given + "': no " +
                     std::string(abi ? "servobench_plugin_register" : "servobench_plugin_abi") +
                     " (not a servobench plug-in: define it with SERVOBENCH_PLUGIN, harness/plugin.h)");
  }
  if (abi() != kPluginAbiVersion) {
    const int theirs = abi();
    dlclose(handle);
    throw UsageError("plugin '" + given + "' was built for plug-in ABI " + std::to_string(theirs) +
                     ", this servobench has ABI " + std::to_string(kPluginAbiVersion) + ": rebuild it");
  }
  PluginRegistries registries{Controllers(), TcpServoLaws(), Scenarios()};
  static const bool handlers = std::atexit(RefuseExitDuringRegistration) == 0 &&
                               std::at_quick_exit(RefuseExitDuringRegistration) == 0;
  (void)handlers;
  Registering() = given;
  try {
    registration(registries);
  } catch (const std::logic_error& e) {   // Registry::Register: a name that is taken
    Registering().clear();
    throw UsageError("plugin '" + given + "': " + e.what() + " (a built-in or another plug-in has that name)");
  } catch (const std::exception& e) {
    Registering().clear();
    throw UsageError("plugin '" + given + "': its registration failed: " + e.what());
  } catch (...) {
    Registering().clear();
    throw UsageError("plugin '" + given + "': its registration threw something that is not an exception");
  }
  Registering().clear();
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Loaded().push_back({{"path", path}, {"hash", StableHash(bytes)}});
  // the handle stays open: the laws it registered live in it
}

void SetPluginPolicy(const std::vector<std::string>& command_line_plugins, bool allow_all) {
  ThePolicy().allowed.clear();
  for (const std::string& p : command_line_plugins) ThePolicy().allowed.push_back(Canonical(p));
  ThePolicy().allow_all = allow_all;
}

void LoadSpecPlugins(const nlohmann::json& spec, const std::string& spec_dir) {
  if (!spec.is_object() || !spec.contains("plugins")) return;
  const nlohmann::json& list = spec["plugins"];
  if (!list.is_array()) throw UsageError("sweep spec: $.plugins: expected a list of paths");
  const std::vector<std::string>& allowed_paths = ThePolicy().allowed;
  const bool allow_all = ThePolicy().allow_all;
  for (size_t i = 0; i < list.size(); ++i) {
    if (!list[i].is_string()) throw UsageError("sweep spec: $.plugins[" + std::to_string(i) + "]: expected a path");
    const std::string path = AbsolutePluginPaths(nlohmann::json::array({list[i]}), spec_dir)[0];
    if (!allow_all && std::find(allowed_paths.begin(), allowed_paths.end(), path) == allowed_paths.end()) {
      throw UsageError("sweep spec names the plug-in '" + path +
                       "'; it runs only with --allow-plugins or --plugin " + path);
    }
    LoadPlugin(path);
  }
}

nlohmann::json AbsolutePluginPaths(const nlohmann::json& plugins, const std::string& spec_dir) {
  nlohmann::json out = nlohmann::json::array();
  for (const nlohmann::json& entry : plugins) {
    fs::path p = entry.is_string() ? entry.get<std::string>() : std::string();
    if (p.is_relative()) p = fs::path(spec_dir) / p;
    out.push_back(Canonical(p.string()));
  }
  return out;
}

nlohmann::json LoadedPlugins() { return Loaded(); }

}  // namespace servobench
