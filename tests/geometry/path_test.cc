#include "geometry/path.h"

#include <cmath>

#include <gtest/gtest.h>

namespace servobench {
namespace {

using Path2 = std::vector<Eigen::Vector2d>;

TEST(PathTest, AStraightPathHasStraightnessOneAndNoDeviation) {
  const Path2 path = {{0, 0}, {1, 1}, {2.5, 2.5}, {3, 3}};
  EXPECT_DOUBLE_EQ(Straightness(path), 1.0);
  EXPECT_NEAR(MaxDeviationRatio(path), 0.0, 1e-15);
  EXPECT_NEAR(PathLength(path), 3 * std::sqrt(2.0), 1e-12);
}

TEST(PathTest, TwoLegsGiveTheChordOverTheirSum) {
  // legs 3 and 4 at a right angle: chord 5 over path 7; the corner lies 12/5 from the
  // chord (the triangle's height on its hypotenuse: 3·4/5)
  const Path2 path = {{0, 0}, {3, 0}, {3, 4}};
  EXPECT_NEAR(Straightness(path), 5.0 / 7.0, 1e-15);
  EXPECT_NEAR(MaxDeviationRatio(path), (12.0 / 5.0) / 5.0, 1e-15);
}

TEST(PathTest, GoingBackAndForthLowersStraightnessOnly) {
  const Path2 there = {{0, 0}, {2, 0}};
  const Path2 jitter = {{0, 0}, {1, 0}, {0.5, 0}, {2, 0}};
  EXPECT_DOUBLE_EQ(Straightness(there), 1.0);
  EXPECT_NEAR(Straightness(jitter), 2.0 / 3.0, 1e-15);   // 2 over 1 + 0.5 + 1.5
  EXPECT_NEAR(MaxDeviationRatio(jitter), 0.0, 1e-15);
}

TEST(PathTest, DegenerateAndThreeDimensionalPaths) {
  EXPECT_EQ(Straightness(Path2{}), 1.0);
  EXPECT_EQ(Straightness(Path2{{1, 1}, {1, 1}}), 1.0);           // never moved
  EXPECT_EQ(MaxDeviationRatio(Path2{{1, 1}, {2, 2}, {1, 1}}), 0.0);   // no chord
  const std::vector<Eigen::Vector3d> arc = {{0, 0, 0}, {1, 0, 1}, {2, 0, 0}};
  EXPECT_NEAR(Straightness(arc), 2 / (2 * std::sqrt(2.0)), 1e-15);
  EXPECT_NEAR(MaxDeviationRatio(arc), 0.5, 1e-15);
}

}  // namespace
}  // namespace servobench
