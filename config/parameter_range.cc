#include "config/parameter_range.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace servobench {
namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(' ');
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(' ') - a + 1);
}

// a whole number ("inf" and "-inf" included), or nullopt
std::optional<double> Number(const std::string& text) {
  const std::string t = Trim(text);
  if (t == "inf") return std::numeric_limits<double>::infinity();
  if (t == "-inf") return -std::numeric_limits<double>::infinity();
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

bool IsWord(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  }
  return true;
}

// "[a, b]" and its open forms at the start of text; the rest (", qualifier") in *rest
bool ParseInterval(const std::string& text, ParameterRange* r, std::string* rest) {
  if (text.empty() || (text[0] != '[' && text[0] != '(')) return false;
  const size_t close = text.find_first_of("])");
  const size_t comma = text.find(',');
  if (close == std::string::npos || comma == std::string::npos || comma > close) return false;
  const std::optional<double> low = Number(text.substr(1, comma - 1));
  const std::optional<double> high = Number(text.substr(comma + 1, close - comma - 1));
  if (!low || !high || *low > *high) return false;
  r->kind = ParameterRange::Kind::kInterval;
  r->low = *low;
  r->high = *high;
  r->low_open = text[0] == '(';
  r->high_open = text[close] == ')';
  *rest = text.substr(close + 1);
  return true;
}

}  // namespace

ParameterRange ParseParameterRange(const std::string& text_in) {
  const std::string text = Trim(text_in);
  ParameterRange r;
  std::string rest;
  std::string interval = text;
  const size_t or_at = text.find(" or ");
  if (or_at != std::string::npos && Trim(text.substr(0, or_at)) == "null") {
    r.null_allowed = true;
    interval = Trim(text.substr(or_at + 4));
  } else if (or_at != std::string::npos && Number(text.substr(0, or_at))) {
    r.also = Number(text.substr(0, or_at));
    interval = Trim(text.substr(or_at + 4));
  }
  if (ParseInterval(interval, &r, &rest)) {
    rest = Trim(rest);
    if (rest.empty()) return r;
    if (rest[0] == ',' && !Trim(rest.substr(1)).empty()) {
      r.qualifier = Trim(rest.substr(1));
      return r;
    }
    return ParameterRange{};
  }
  if (r.also || r.null_allowed) return ParameterRange{};
  // a | b | c, then perhaps ", qualifier"
  std::string choices = text;
  const size_t comma = text.find(", ");
  if (comma != std::string::npos) {
    r.qualifier = Trim(text.substr(comma + 2));
    r.empty_allowed = r.qualifier.rfind("or empty", 0) == 0;
    choices = text.substr(0, comma);
  }
  if (choices.find(" | ") == std::string::npos) return ParameterRange{};
  size_t start = 0;
  while (true) {
    const size_t bar = choices.find(" | ", start);
    const std::string choice = Trim(choices.substr(start, bar == std::string::npos ? std::string::npos : bar - start));
    if (!IsWord(choice)) return ParameterRange{};
    r.choices.push_back(choice);
    if (bar == std::string::npos) break;
    start = bar + 3;
  }
  r.kind = ParameterRange::Kind::kChoices;
  return r;
}

SplitDoc SplitParameterDoc(const std::string& doc) {
  const size_t semicolon = doc.rfind("; ");
  if (semicolon == std::string::npos) return {doc, ""};
  const std::string range = doc.substr(semicolon + 2);
  if (ParseParameterRange(range).kind == ParameterRange::Kind::kNone) return {doc, ""};
  return {doc.substr(0, semicolon), range};
}

}  // namespace servobench
