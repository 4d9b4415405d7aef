#pragma once
// Configuration structs (describe.h) to and from JSON. Reading checks every value's
// type, refuses keys the description does not list (naming the known ones) and then
// runs Validate(); every error is a ConfigError whose message starts with the JSON path
// ("$.start.rotation_deg: expected a number, got string").

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>
#include <type_traits>
#include <utility>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "config/config_error.h"
#include "config/describe.h"
#include "config/parameter_range.h"

namespace servobench {

using Json = nlohmann::json;

/// A number as a short label ("0.1", "0.025"): six significant digits.
std::string FormatNumber(double x);

namespace config_detail {

template <typename T, typename = void>
struct IsDescribed : std::false_type {};
struct ProbeVisitor {
  template <typename F>
  void operator()(const char*, F&, const char* = nullptr) {}
  void Alias(const char*, const char*) {}
};
template <typename T>
struct IsDescribed<T, std::void_t<decltype(std::declval<T&>().Describe(std::declval<ProbeVisitor&>()))>>
    : std::true_type {};

// A type whose fields are not fixed at compile time (perturbation.image: the fields of
// whatever perturbations are registered) reads, writes and documents itself:
//   static constexpr bool kSelfDescribed = true;
//   Json ToJson() const;  void Read(const Json&, const std::string& path);
//   static std::vector<ParameterDoc> Document(const std::string& prefix);
template <typename T, typename = void>
struct IsSelfDescribed : std::false_type {};
template <typename T>
struct IsSelfDescribed<T, std::void_t<decltype(T::kSelfDescribed)>> : std::bool_constant<T::kSelfDescribed> {};

template <typename T>
struct IsEigenVector : std::false_type {};
template <int N>
struct IsEigenVector<Eigen::Matrix<double, N, 1>> : std::true_type {};

[[noreturn]] inline void Fail(const std::string& path, const std::string& what) {
  throw ConfigError(path + ": " + what);
}

// JSON has no infinity or NaN: non-finite numbers are written as null
inline Json Number(double x) { return std::isfinite(x) ? Json(x) : Json(); }

}  // namespace config_detail

template <typename T>
Json ToJson(const T& value);

namespace config_detail {

class Writer {
 public:
  template <typename F>
  void operator()(const char* name, F& field, const char* /*doc*/ = nullptr) {
    json_[name] = ToJson(field);
  }
  void Alias(const char*, const char*) {}   // written under the field's own name
  Json json_ = Json::object();
};

}  // namespace config_detail

/// The JSON of a value: a described struct becomes an object of its fields in the order
/// its description lists them.
template <typename T>
Json ToJson(const T& value) {
  using namespace config_detail;
  if constexpr (IsSelfDescribed<T>::value) {
    return value.ToJson();
  } else if constexpr (IsDescribed<T>::value) {
    T copy = value;   // Describe is one non-const list for reading and writing
    Writer w;
    copy.Describe(w);
    return w.json_;
  } else if constexpr (IsEigenVector<T>::value) {
    Json a = Json::array();
    for (int i = 0; i < value.size(); ++i) a.push_back(Number(value[i]));
    return a;
  } else if constexpr (std::is_same_v<T, double>) {
    return Number(value);
  } else {
    return Json(value);
  }
}

template <typename T>
void FromJson(const Json& j, const std::string& path, T* value);

namespace config_detail {

// The range a field's doc states ("what it is; RANGE", parameter_range.h), enforced: the
// one statement of it, so that Validate() is left with what relates fields to each other.
inline bool InRange(double x, const ParameterRange& r) {
  if (r.also && x == *r.also) return true;
  const bool above = r.low_open ? x > r.low : x >= r.low;
  const bool below = r.high_open ? x < r.high : x <= r.high;
  return above && below;   // NaN is neither
}

template <typename F>
void CheckRange(const F& field, const char* doc, const std::string& path) {
  if constexpr (std::is_arithmetic_v<F> || IsEigenVector<F>::value || std::is_same_v<F, std::string>) {
    if (!doc) return;
    const std::string range_text = SplitParameterDoc(doc).range;
    if (range_text.empty()) return;
    const ParameterRange r = ParseParameterRange(range_text);
    if constexpr (std::is_same_v<F, bool>) {
      return;
    } else if (r.kind == ParameterRange::Kind::kChoices) {
      if constexpr (std::is_same_v<F, std::string> || std::is_integral_v<F>) {
        std::string value;
        if constexpr (std::is_same_v<F, std::string>) value = field;
        else value = std::to_string(field);
        if (value.empty() && r.empty_allowed) return;
        for (const std::string& c : r.choices) {
          if (c == value) return;
        }
        std::string known;
        for (const std::string& c : r.choices) known += (known.empty() ? "" : ", ") + c;
        Fail(path, "unknown value '" + value + "' (known: " + known + (r.empty_allowed ? ", or empty" : "") + ")");
      }
    } else if (r.kind == ParameterRange::Kind::kInterval) {
      if constexpr (std::is_same_v<F, std::string>) {
        return;
      } else if constexpr (IsEigenVector<F>::value) {
        if (r.null_allowed && field.array().isNaN().all()) return;
        for (int i = 0; i < field.size(); ++i) {
          if (!InRange(field[i], r)) {
            Fail(path + "[" + std::to_string(i) + "]", FormatNumber(field[i]) + " is out of range " + range_text);
          }
        }
      } else if (!InRange(static_cast<double>(field), r)) {
        const std::string shown = std::is_integral_v<F> ? std::to_string(field) : FormatNumber(field);
        Fail(path, shown + " is out of range " + range_text);
      }
    }
  }
}

// Every leaf of a described struct against its stated range, nested structs included.
class RangeChecker {
 public:
  explicit RangeChecker(std::string prefix) : prefix_(std::move(prefix)) {}
  void Alias(const char*, const char*) {}
  template <typename F>
  void operator()(const char* name, F& field, const char* doc = nullptr) {
    if constexpr (IsDescribed<F>::value) {
      RangeChecker nested(prefix_ + name + ".");
      field.Describe(nested);
    } else {
      CheckRange(field, doc, prefix_ + name);
    }
  }

 private:
  std::string prefix_;
};

class Reader {
 public:
  Reader(const Json& j, std::string path) : json_(j), path_(std::move(path)) {}
  template <typename F>
  void operator()(const char* name, F& field, const char* doc = nullptr) {
    known_.insert(name);
    const auto alias = aliases_.find(name);
    if (json_.contains(name)) {
      if (alias != aliases_.end() && json_.contains(alias->second)) {
        Fail(path_ + "." + alias->second, std::string("the same as ") + name + ": give one of them");
      }
      FromJson(json_[name], path_ + "." + name, &field);
      CheckRange(field, doc, path_ + "." + name);
      return;
    }
    if (alias != aliases_.end() && json_.contains(alias->second)) {
      FromJson(json_[alias->second], path_ + "." + alias->second, &field);
      CheckRange(field, doc, path_ + "." + alias->second);
    }
  }
  /// Another key the field's value may come under (a spec's short name); before the field.
  void Alias(const char* alias, const char* name) {
    known_.insert(alias);
    aliases_[name] = alias;
  }
  void RefuseUnknownKeys() const {
    for (auto it = json_.begin(); it != json_.end(); ++it) {
      if (known_.count(it.key())) continue;
      std::string list;
      for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
      Fail(path_ + "." + it.key(), "unknown key (known here: " + list + ")");
    }
  }

 private:
  const Json& json_;
  std::string path_;
  std::set<std::string> known_;
  std::map<std::string, std::string> aliases_;   // field → its alias
};

inline double ReadNumber(const Json& j, const std::string& path) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();   // as written for NaN
  if (!j.is_number()) Fail(path, std::string("expected a number, got ") + j.type_name());
  return j.get<double>();
}

}  // namespace config_detail

/// Reads j into *value, which holds the defaults for keys j does not give. A described
/// struct is validated after reading; ConfigError from Validate() gets the struct's path.
template <typename T>
void FromJson(const Json& j, const std::string& path, T* value) {
  using namespace config_detail;
  if constexpr (IsSelfDescribed<T>::value) {
    value->Read(j, path);
  } else if constexpr (IsDescribed<T>::value) {
    if (!j.is_object()) Fail(path, std::string("expected an object, got ") + j.type_name());
    Reader r(j, path);
    value->Describe(r);
    r.RefuseUnknownKeys();
    try {
      ValidateIfAny(*value, 0);
    } catch (const ConfigError& e) {
      // a nested struct's message already starts with its path
      const std::string what = e.what();
      if (what.rfind("$", 0) == 0) throw;
      Fail(path, what);
    }
  } else if constexpr (IsEigenVector<T>::value) {
    if (!j.is_array() || static_cast<int>(j.size()) != value->size()) {
      Fail(path, "expected a list of " + std::to_string(value->size()) + " numbers");
    }
    for (int i = 0; i < value->size(); ++i) {
      (*value)[i] = ReadNumber(j[i], path + "[" + std::to_string(i) + "]");
    }
  } else if constexpr (std::is_same_v<T, double>) {
    *value = ReadNumber(j, path);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!j.is_boolean()) Fail(path, std::string("expected true or false, got ") + j.type_name());
    *value = j.get<bool>();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!j.is_string()) Fail(path, std::string("expected a string, got ") + j.type_name());
    *value = j.get<std::string>();
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    if (!j.is_number_integer() || (!j.is_number_unsigned() && j.get<int64_t>() < 0)) {
      Fail(path, std::string("expected a whole number >= 0, got ") + j.dump());
    }
    *value = j.get<uint64_t>();
  } else if constexpr (std::is_same_v<T, int>) {
    if (!j.is_number_integer()) Fail(path, std::string("expected an integer, got ") + j.dump());
    // an unsigned number above INT64_MAX read as int64_t would wrap to a negative one
    const bool huge = j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(std::numeric_limits<int>::max());
    const int64_t v = huge ? std::numeric_limits<int64_t>::max() : j.get<int64_t>();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
      Fail(path, j.dump() + " is out of range for an integer");
    }
    *value = static_cast<int>(v);
  } else {
    static_assert(sizeof(T) == 0, "no JSON reading for this field type");
  }
}

/// A described struct from JSON, starting from its defaults.
template <typename T>
T ConfigFromJson(const Json& j, const std::string& path = "$") {
  T value;
  FromJson(j, path, &value);
  return value;
}

/// Checks a configuration made in code as reading checks one from JSON: every field in
/// its described range (ConfigError naming the field's path), then its Validate().
template <typename T>
void ValidateConfig(const T& config) {
  T copy = config;   // Describe is one non-const list
  config_detail::RangeChecker check("");
  copy.Describe(check);
  ValidateIfAny(config, 0);
}

/// One parameter of a described struct, for `servobench describe` and help: its dotted
/// path, its type, its default and what its Describe says of it: v(name, field, doc),
/// the doc "what it is; RANGE" (parameter_range.h: the range Validate() enforces).
struct ParameterDoc {
  std::string path;
  std::string type;   // bool, integer, number, string, vector[N]
  Json default_value;
  std::string doc;    // what it is (empty: the description gives none)
  std::string range;  // as the doc states it (empty: none)
};

namespace config_detail {

template <typename F>
std::string TypeName() {
  if constexpr (std::is_same_v<F, bool>) return "bool";
  else if constexpr (std::is_integral_v<F>) return "integer";
  else if constexpr (std::is_floating_point_v<F>) return "number";
  else if constexpr (std::is_same_v<F, std::string>) return "string";
  else if constexpr (IsEigenVector<F>::value) return "vector[" + std::to_string(F::RowsAtCompileTime) + "]";
  else return "object";
}

class Documenter {
 public:
  explicit Documenter(std::string prefix) : prefix_(std::move(prefix)) {}
  void Alias(const char*, const char*) {}
  template <typename F>
  void operator()(const char* name, F& field, const char* doc = nullptr) {
    const std::string path = prefix_ + name;
    if constexpr (IsSelfDescribed<F>::value) {
      const std::vector<ParameterDoc> own = F::Document(path + ".");
      docs_.insert(docs_.end(), own.begin(), own.end());
    } else if constexpr (IsDescribed<F>::value) {
      Documenter nested(path + ".");
      field.Describe(nested);
      docs_.insert(docs_.end(), nested.docs_.begin(), nested.docs_.end());
    } else {
      const SplitDoc split = SplitParameterDoc(doc ? doc : "");
      docs_.push_back({path, TypeName<F>(), ToJson(field), split.meaning, split.range});
    }
  }
  std::vector<ParameterDoc> docs_;

 private:
  std::string prefix_;
};

}  // namespace config_detail

/// Every leaf parameter of T at its defaults, in its description's order.
template <typename T>
std::vector<ParameterDoc> DocumentParameters() {
  T defaults;
  config_detail::Documenter d("");
  defaults.Describe(d);
  return d.docs_;
}

/// How deep JSON from outside may nest (specs, records, summaries, controller replies):
/// servobench's own files nest at most about 8 deep, and a limit keeps every recursive
/// walk of a parsed value (copy, dump, merge) far from the stack's end.
constexpr int kMaxJsonDepth = 100;

/// Parses JSON that comes from outside. Refuses, with a ConfigError naming the JSON path,
/// nesting deeper than kMaxJsonDepth and a key given twice in one object (nlohmann would
/// keep the last one silently); a syntax error is a ConfigError with nlohmann's message.
Json ParseJsonStrict(const std::string& text);

/// Sets the value at a dotted path ("start.rotation_deg") of a JSON object from text:
/// JSON if it parses as JSON ("30", "[1,2,3]", "true"), else a string ("rad"). Throws
/// ConfigError for a path through a non-object.
void SetJsonPath(Json* root, const std::string& dotted_path, const std::string& text);

/// The members of `params` that differ from `defaults`, as "name=value" joined by ","; a
/// nested object's by their dotted paths ("image.jpeg_quality=30").
std::string DifferingFields(const Json& params, const Json& defaults,
                            const std::set<std::string>& skip = {});

/// A field a summary's group key always names, whatever its value (a law's gains): its
/// path in the parameters, the label it goes by, and whether it follows the bracketed
/// fields ("blob2d[interaction=desired] gains=0.1") or leads them ("broyden[s=0.5,eta=0.5]").
struct GroupKeyField {
  std::string path;
  std::string label;
  bool after_brackets = false;
};

/// A parameter's value as a group key shows it: a number in six significant digits, a
/// list of equal numbers as one, any other list comma-joined, anything else its JSON.
std::string GroupKeyValue(const Json& value);

/// `value` without the members equal to `defaults`' (recursively through nested objects;
/// an object left empty is left out): what of a configuration is not its default. A member
/// `defaults` lacks is kept.
Json NonDefaultMembers(const Json& value, const Json& defaults);

}  // namespace servobench
