#include "config/json_archive.h"

#include <sstream>
#include <vector>

namespace servobench {

std::string PrintableText(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  auto escape = [&](unsigned char c) {
    static const char* kHex = "0123456789abcdef";
    out += "\\x";
    out += kHex[c >> 4];
    out += kHex[c & 15];
  };
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      escape(c);
      ++i;
      continue;
    }
    if (c < 0x80) {
      out += static_cast<char>(c);
      ++i;
      continue;
    }
    // a whole UTF-8 sequence passes as it is; any other byte is escaped
    const int length = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    bool whole = length > 0 && i + length <= text.size();
    for (int k = 1; whole && k < length; ++k) whole = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (whole && length == 3) {   // no overlong forms, no surrogates
      const unsigned char d = static_cast<unsigned char>(text[i + 1]);
      whole = !(c == 0xe0 && d < 0xa0) && !(c == 0xed && d >= 0xa0);
    }
    if (whole && length == 4) {
      const unsigned char d = static_cast<unsigned char>(text[i + 1]);
      whole = !(c == 0xf0 && d < 0x90) && !(c == 0xf4 && d >= 0x90);
    }
    if (!whole) {
      escape(c);
      ++i;
      continue;
    }
    out.append(text, i, length);
    i += length;
  }
  return out;
}

namespace {

// nlohmann's DOM builder, with the JSON path of where it is, a depth limit and a refusal
// of keys given twice in one object
class StrictParser : public nlohmann::detail::json_sax_dom_parser<Json> {
 public:
  using Base = nlohmann::detail::json_sax_dom_parser<Json>;
  explicit StrictParser(Json& result) : Base(result, true) {}

  bool null() { return Value() && Base::null(); }
  bool boolean(bool v) { return Value() && Base::boolean(v); }
  bool number_integer(Json::number_integer_t v) { return Value() && Base::number_integer(v); }
  bool number_unsigned(Json::number_unsigned_t v) { return Value() && Base::number_unsigned(v); }
  bool number_float(Json::number_float_t v, const Json::string_t& s) { return Value() && Base::number_float(v, s); }
  bool string(Json::string_t& v) { return Value() && Base::string(v); }
  bool binary(Json::binary_t& v) { return Value() && Base::binary(v); }
  bool start_object(std::size_t n) {
    Open(false);
    return Base::start_object(n);
  }
  bool key(Json::string_t& k) {
    Level& level = levels_.back();
    if (!level.keys.insert(k).second) {
      level.key.clear();   // the path of the object, not of its last member
      throw ConfigError(Path() + ": the key '" + k + "' is given twice");
    }
    level.key = k;
    return Base::key(k);
  }
  bool end_object() {
    levels_.pop_back();
    return Base::end_object();
  }
  bool start_array(std::size_t n) {
    Open(true);
    return Base::start_array(n);
  }
  bool end_array() {
    levels_.pop_back();
    return Base::end_array();
  }

 private:
  struct Level {
    bool array = false;
    long index = -1;             // arrays: the element being read
    std::string key;             // objects: the member being read
    std::set<std::string> keys;  // objects: every key so far
  };
  // a value begins: in an array, the next element
  bool Value() {
    if (!levels_.empty() && levels_.back().array) ++levels_.back().index;
    return true;
  }
  void Open(bool array) {
    Value();
    if (static_cast<int>(levels_.size()) >= kMaxJsonDepth) {
      throw ConfigError(Path() + ": nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    }
    levels_.push_back({array, -1, {}, {}});
  }
  std::string Path() const {
    std::string p = "$";
    for (const Level& l : levels_) {
      if (l.array) {
        if (l.index >= 0) p += "[" + std::to_string(l.index) + "]";
      } else if (!l.key.empty()) {
        p += "." + l.key;
      }
      if (p.size() > 200) return p.substr(0, 200) + "...";
    }
    return p;
  }
  std::vector<Level> levels_;
};

}  // namespace

Json ParseJsonStrict(const std::string& text) {
  // nlohmann reads a NUL byte as the end of the input, and would take what precedes it
  const size_t nul = text.find('\0');
  if (nul != std::string::npos) {
    throw ConfigError("a NUL byte at offset " + std::to_string(nul) + " (JSON has none outside escapes)");
  }
  Json result;
  StrictParser parser(result);
  try {
    Json::sax_parse(text, &parser);
  } catch (const Json::exception& e) {   // a syntax error, or a number out of range
    const std::string what = e.what();
    throw ConfigError(what.substr(what.find(' ') + 1));
  }
  return result;
}

void SetJsonPath(Json* root, const std::string& dotted_path, const std::string& text) {
  Json value;
  try {
    value = ParseJsonStrict(text);
  } catch (const ConfigError&) {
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
    std::string field;
    if (it.value().is_object() && defaults.contains(it.key()) && defaults[it.key()].is_object()) {
      // a nested section: its own differing fields, by their dotted paths
      const std::string inner = DifferingFields(it.value(), defaults[it.key()]);
      size_t start = 0;
      for (size_t comma; start <= inner.size(); start = comma + 1) {
        comma = inner.find(',', start);
        if (comma == std::string::npos) comma = inner.size();
        field += (field.empty() ? "" : ",") + it.key() + "." + inner.substr(start, comma - start);
      }
    } else {
      field = it.key() + "=" + Label(it.value());
    }
    out += (out.empty() ? "" : ",") + field;
  }
  return out;
}

std::string GroupKeyValue(const Json& value) {
  if (value.is_number()) return FormatNumber(value.get<double>());
  if (value.is_array() && !value.empty() && value[0].is_number()) {
    bool uniform = true;
    for (const Json& x : value) uniform &= x == value[0];
    std::string out;
    for (size_t i = 0; i < (uniform ? 1 : value.size()); ++i) out += (i ? "," : "") + GroupKeyValue(value[i]);
    return out;
  }
  return value.is_string() ? value.get<std::string>() : value.dump();
}

Json NonDefaultMembers(const Json& value, const Json& defaults) {
  if (!value.is_object() || !defaults.is_object()) return value;
  Json out = Json::object();
  for (auto it = value.begin(); it != value.end(); ++it) {
    const auto d = defaults.find(it.key());
    if (d == defaults.end()) {
      out[it.key()] = it.value();
    } else if (it.value().is_object() && d->is_object()) {
      Json inner = NonDefaultMembers(it.value(), *d);
      if (!inner.empty()) out[it.key()] = std::move(inner);
    } else if (it.value() != *d) {
      out[it.key()] = it.value();
    }
  }
  return out;
}

}  // namespace servobench
