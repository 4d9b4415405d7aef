#pragma once
// A parameter's range, as its description states it. A Describe entry's doc is
//   "what it is; RANGE"
// with RANGE one of
//   [a, b]   (a, b]   [a, b)   (a, b)    an interval (inf for no bound); for a vector,
//                                        every component's
//   V or INTERVAL                        a value the interval leaves out also allowed
//                                        (the doc says what it means: "0 or [0.01, 45]")
//   a | b | c                            the values a string (or an integer) may take;
//                                        ", or empty: MEANING" after them allows ""
//   null or INTERVAL                     a vector whose components may all be null (NaN):
//                                        "not given", the doc says what stands for it
// and after it ", QUALIFIER" where other fields narrow it ("(0, 2), at most zero").
// describe prints it in a column of its own, and a test checks each against Validate():
// the ends inside are accepted and the values just outside refused.

#include <optional>
#include <string>
#include <vector>

namespace servobench {

struct ParameterRange {
  enum class Kind { kNone, kInterval, kChoices };
  Kind kind = Kind::kNone;
  double low = 0, high = 0;
  bool low_open = false, high_open = false;
  std::optional<double> also;        // V in "V or INTERVAL"
  bool null_allowed = false;         // "null or INTERVAL"
  bool empty_allowed = false;        // "a | b, or empty: …"
  std::vector<std::string> choices;  // kChoices
  std::string qualifier;             // non-empty: other fields narrow the range
};

/// The range RANGE states; kNone when the text is not one (then it is part of the meaning).
ParameterRange ParseParameterRange(const std::string& text);

/// A doc split into its meaning and its range text (empty when it states none).
struct SplitDoc {
  std::string meaning, range;
};
SplitDoc SplitParameterDoc(const std::string& doc);

}  // namespace servobench
