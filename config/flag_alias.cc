#include "config/flag_alias.h"

#include <cmath>
#include <cstdlib>

#include "config/config_error.h"

namespace servobench {

FlagAlias PathFlag(std::string name, std::string path, std::string help) {
  FlagAlias f;
  f.name = std::move(name);
  f.help = std::move(help);
  f.apply = [name = f.name, path = std::move(path)](const std::vector<std::string>& values, Json* config) {
    try {
      SetJsonPath(config, path, values.at(0));
    } catch (const ConfigError& e) {
      throw ConfigError(name + ": " + e.what());
    }
  };
  return f;
}

double FlagNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end || !std::isfinite(x)) throw ConfigError(flag + ": '" + text + "' is not a number");
  return x;
}

}  // namespace servobench
