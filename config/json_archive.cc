#include "config/json_archive.h"

#include <sstream>

namespace servobench {

void SetJsonPath(Json* root, const std::string& dotted_path, const std::string& text) {
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::exception&) {
    value = text;   // a bare word (or a number JSON cannot hold): a string, refused where a number is due
  }
  Json* node = root;
  size_t start = 0;
  while (true) {
    if (!node->is_object()) throw ConfigError(dotted_path + ": '" + dotted_path.substr(0, start) + "' is not an object");
    const size_t dot = dotted_path.find('.', start);
    const std::string key = dotted_path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (key.empty()) throw ConfigError("'" + dotted_path + "' is not a dotted name");
    if (dot == std::string::npos) {
      (*node)[key] = value;
      return;
    }
    if (!node->contains(key)) (*node)[key] = Json::object();
    node = &(*node)[key];
    start = dot + 1;
  }
}

std::string FormatNumber(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

namespace {

std::string Label(const Json& v) {
  if (v.is_number()) return FormatNumber(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    std::string s;
    for (const Json& x : v) s += (s.empty() ? "" : ",") + Label(x);
    return s;
  }
  return v.dump();
}

}  // namespace

std::string DifferingFields(const Json& params, const Json& defaults,
                            const std::set<std::string>& skip) {
  std::string out;
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (skip.count(it.key())) continue;
    if (defaults.contains(it.key()) && defaults[it.key()] == it.value()) continue;
    out += (out.empty() ? "" : ",") + it.key() + "=" + Label(it.value());
  }
  return out;
}

}  // namespace servobench
