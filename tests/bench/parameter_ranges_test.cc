// Every parameter that describe prints is documented, and the range its doc states is
// the range Validate() enforces: for every registered scenario and law, the loop's
// settings and the other described configurations, each end of a stated interval is
// accepted from inside and refused from just outside, each listed choice is accepted and
// another refused. A doc that says [0, 20] where Validate takes [0, 10] fails here by
// path, and so does a number with no range stated.

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "controllers/registry.h"
#include "harness/arm.h"
#include "harness/episode.h"
#include "harness/renderer.h"
#include "harness/scenario.h"
#include "perception/hand_tip.h"

namespace servobench {
namespace {

// what owns a list of parameters: their docs, their defaults and how they are checked
struct Owner {
  std::string name;
  std::vector<ParameterDoc> parameters;
  Json defaults;
  std::function<void(const Json&)> check;   // throws UsageError when refused
};

template <typename T>
Owner OwnerOf(const std::string& name) {
  return {name, DocumentParameters<T>(), ToJson(T{}), [](const Json& j) { (void)ConfigFromJson<T>(j); }};
}

std::vector<Owner> Owners() {
  std::vector<Owner> owners;
  for (const ScenarioEntry& s : Scenarios().entries()) {
    owners.push_back({"scenario " + s.name, s.parameters, s.defaults, [&s](const Json& j) { s.resolve(j, "$"); }});
  }
  for (const auto& law : Controllers().entries()) {
    owners.push_back({"twist law " + law.name, law.parameters, law.defaults, [&law](const Json& j) { law.resolve(j, "$"); }});
  }
  for (const auto& law : TcpServoLaws().entries()) {
    owners.push_back({"TCP law " + law.name, law.parameters, law.defaults, [&law](const Json& j) { law.resolve(j, "$"); }});
  }
  Json episode = ToJson(EpisodeConfig{});   // the default scenario, with a law it takes
  episode["controller"] = {{"name", "blob2d"}};
  owners.push_back({"episode", DocumentParameters<EpisodeConfig>(), episode,
                    [](const Json& j) { (void)EpisodeConfigFromJson(j); }});
  owners.push_back(OwnerOf<ArmConfig>("arm"));
  owners.push_back(OwnerOf<RenderOptions>("render"));
  owners.push_back(OwnerOf<HandTipOptions>("hand_tip"));
  return owners;
}

// the leaf of j at a dotted path (made where missing)
Json& At(Json& j, const std::string& path) {
  Json* at = &j;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    at = &(*at)[path.substr(start, dot == std::string::npos ? std::string::npos : dot - start)];
    if (dot == std::string::npos) return *at;
    start = dot + 1;
  }
}

// defaults with the leaf at a dotted path set to value (every component of a vector)
Json With(Json j, const ParameterDoc& p, double value) {
  Json& at = At(j, p.path);
  if (p.type.rfind("vector[", 0) == 0) {
    at = Json::array();
    for (int i = 0; i < std::stoi(p.type.substr(7)); ++i) at.push_back(value);
  } else if (p.type == "integer") {
    at = static_cast<long long>(value);
  } else {
    at = value;
  }
  return j;
}

Json WithString(Json j, const ParameterDoc& p, const std::string& value) {
  At(j, p.path) = value;
  return j;
}

// "" when check(j) did as expected, else what went wrong
std::string Expect(const Owner& o, const Json& j, bool accepted) {
  try {
    o.check(j);
    return accepted ? "" : "accepted";
  } catch (const UsageError& e) {
    return accepted ? std::string("refused: ") + e.what() : "";
  }
}

TEST(ParameterRangesTest, TheGrammarReadsEachForm) {
  ParameterRange r = ParseParameterRange("(0, 2]");
  ASSERT_EQ(r.kind, ParameterRange::Kind::kInterval);
  EXPECT_TRUE(r.low_open);
  EXPECT_FALSE(r.high_open);
  EXPECT_EQ(r.high, 2);
  r = ParseParameterRange("0 or [0.01, 45]");
  ASSERT_EQ(r.kind, ParameterRange::Kind::kInterval);
  EXPECT_EQ(*r.also, 0);
  EXPECT_EQ(r.low, 0.01);
  r = ParseParameterRange("[1, inf), at least the count");
  EXPECT_TRUE(std::isinf(r.high));
  EXPECT_EQ(r.qualifier, "at least the count");
  r = ParseParameterRange("hold | stop");
  ASSERT_EQ(r.kind, ParameterRange::Kind::kChoices);
  EXPECT_EQ(r.choices, (std::vector<std::string>{"hold", "stop"}));
  EXPECT_EQ(ParseParameterRange("a word").kind, ParameterRange::Kind::kNone);
  EXPECT_EQ(ParseParameterRange("[2, 1]").kind, ParameterRange::Kind::kNone);
  EXPECT_EQ(SplitParameterDoc("gain; per cycle; (0, 2)").meaning, "gain; per cycle");
  EXPECT_EQ(SplitParameterDoc("a thing; not a range").range, "");
}

TEST(ParameterRangesTest, EveryParameterIsDocumentedAndEveryNumberHasARange) {
  int parameters = 0;
  for (const Owner& o : Owners()) {
    for (const ParameterDoc& p : o.parameters) {
      ++parameters;
      EXPECT_FALSE(p.doc.empty()) << o.name << ": " << p.path << " has no doc";
      const bool numeric = p.type == "number" || p.type == "integer" || p.type.rfind("vector[", 0) == 0;
      if (numeric) {
        EXPECT_FALSE(p.range.empty()) << o.name << ": " << p.path << " states no range";
      }
    }
  }
  EXPECT_GT(parameters, 100);
}

TEST(ParameterRangesTest, EachStatedRangeIsTheOneValidateEnforces) {
  int probes = 0;
  for (const Owner& o : Owners()) {
    for (const ParameterDoc& p : o.parameters) {
      if (p.range.empty()) continue;
      const ParameterRange r = ParseParameterRange(p.range);
      const std::string where = o.name + ": " + p.path + " (" + p.range + ")";
      // where other fields narrow it, only what lies outside is sure to be refused
      const bool inside_checked = r.qualifier.empty();
      if (r.kind == ParameterRange::Kind::kChoices) {
        for (const std::string& c : r.choices) {
          if (inside_checked) {
            EXPECT_EQ(Expect(o, WithString(o.defaults, p, c), true), "") << where << " = " << c;
          }
          ++probes;
        }
        EXPECT_EQ(Expect(o, WithString(o.defaults, p, "no_such_choice"), false), "") << where;
        continue;
      }
      const bool integer = p.type == "integer";
      auto step = [&](double x) { return integer ? 1.0 : 1e-6 * std::max(1.0, std::abs(x)); };
      for (const bool low_end : {true, false}) {
        const double end = low_end ? r.low : r.high;
        if (std::isinf(end)) continue;
        const bool open = low_end ? r.low_open : r.high_open;
        const double inward = low_end ? step(end) : -step(end);
        const double inside = open ? end + inward : end;
        const double outside = open ? end : end - inward;
        if (r.also && outside == *r.also) continue;   // the value the interval leaves out, allowed
        if (inside_checked) {
          EXPECT_EQ(Expect(o, With(o.defaults, p, inside), true), "") << where << " = " << inside;
        }
        EXPECT_EQ(Expect(o, With(o.defaults, p, outside), false), "") << where << " = " << outside;
        probes += 2;
      }
      if (r.also && inside_checked) {
        EXPECT_EQ(Expect(o, With(o.defaults, p, *r.also), true), "") << where;
      }
    }
  }
  EXPECT_GT(probes, 150);
}

}  // namespace
}  // namespace servobench
