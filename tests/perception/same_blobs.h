#pragma once
// Blob equality, bit for bit: what detection in a window promises against the whole image.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "perception/blobs.h"

namespace servobench::testing {

inline void ExpectSameBlob(const Blob& got, const Blob& want, const std::string& where) {
  EXPECT_EQ(got.area_px, want.area_px) << where;
  EXPECT_EQ(got.centroid.x(), want.centroid.x()) << where;
  EXPECT_EQ(got.centroid.y(), want.centroid.y()) << where;
  EXPECT_EQ(got.axis_angle, want.axis_angle) << where;
  EXPECT_EQ(got.theta, want.theta) << where;
  EXPECT_EQ(got.elongation, want.elongation) << where;
  EXPECT_EQ(got.axis_reliable, want.axis_reliable) << where;
  EXPECT_EQ(got.touches_border, want.touches_border) << where;
  EXPECT_EQ(got.bounding_box, want.bounding_box) << where;
  for (int p = 0; p <= 4; ++p) {
    for (int q = 0; p + q <= 4; ++q) EXPECT_EQ(got.moments.mu[p][q], want.moments.mu[p][q]) << where << ", mu" << p << q;
  }
}

inline void ExpectSameBlobs(const std::vector<Blob>& got, const std::vector<Blob>& want, const std::string& where) {
  ASSERT_EQ(got.size(), want.size()) << where;
  for (size_t i = 0; i < got.size(); ++i) ExpectSameBlob(got[i], want[i], where + ", blob " + std::to_string(i));
}

}  // namespace servobench::testing
