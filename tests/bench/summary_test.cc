// Summary statistics against their definitions.

#include "bench/summary.h"

#include <gtest/gtest.h>

namespace servobench {
namespace {

// Hyndman and Fan's type 7 (numpy.percentile's default "linear"): for 1, 2, 3, 4 the
// quartiles are 1.75, 2.5, 3.25; for 1..5 they are 2, 3, 4
TEST(SummaryTest, QuartilesInterpolateLinearlyBetweenOrderStatistics) {
  const Json q = Quartiles({4, 1, 3, 2});
  EXPECT_DOUBLE_EQ(q["q1"].get<double>(), 1.75);
  EXPECT_DOUBLE_EQ(q["median"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(q["q3"].get<double>(), 3.25);
  EXPECT_EQ(q["n"], 4);
  const Json odd = Quartiles({5, 3, 1, 4, 2});
  EXPECT_DOUBLE_EQ(odd["q1"].get<double>(), 2);
  EXPECT_DOUBLE_EQ(odd["median"].get<double>(), 3);
  EXPECT_DOUBLE_EQ(odd["q3"].get<double>(), 4);
  const Json one = Quartiles({7});
  EXPECT_DOUBLE_EQ(one["q1"].get<double>(), 7);
  EXPECT_DOUBLE_EQ(one["q3"].get<double>(), 7);
  EXPECT_TRUE(Quartiles({})["median"].is_null());
}

}  // namespace
}  // namespace servobench
