#include "perception/blob_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace servobench {

std::vector<Blob> CanonicalOrder(std::vector<Blob> blobs) {
  auto by_position = [](const Blob& a, const Blob& b) {
    return a.centroid.x() != b.centroid.x() ? a.centroid.x() < b.centroid.x()
                                            : a.centroid.y() < b.centroid.y();
  };
  if (blobs.size() != 2) {
    std::sort(blobs.begin(), blobs.end(), by_position);
    return blobs;
  }
  const Eigen::Vector2d c0 = blobs[0].centroid, c1 = blobs[1].centroid;
  const Eigen::Vector2d d0(std::cos(blobs[0].axis_angle), std::sin(blobs[0].axis_angle));
  const Eigen::Vector2d d1(std::cos(blobs[1].axis_angle), std::sin(blobs[1].axis_angle));
  // where the two axes meet: c0 + s d0 = c1 + t d1
  Eigen::Matrix2d A;
  A << d0, -d1;
  const Eigen::Vector2d middle = 0.5 * (c0 + c1);
  Eigen::Vector2d axis;
  if (std::abs(A.determinant()) > 1e-3) {
    const Eigen::Vector2d st = A.inverse() * (c1 - c0);
    axis = middle - (c0 + st[0] * d0);
  } else {  // parallel blobs: any consistent sign of their common axis
    axis = d0.x() + d0.y() >= 0 ? d0 : Eigen::Vector2d(-d0);
  }
  if (axis.norm() < 1e-9) {
    std::sort(blobs.begin(), blobs.end(), by_position);
    return blobs;
  }
  const Eigen::Vector2d across(-axis.y(), axis.x());
  if ((c0 - middle).dot(across) > (c1 - middle).dot(across)) std::swap(blobs[0], blobs[1]);
  return blobs;
}

const char* TrackStatusName(TrackStatus status) {
  switch (status) {
    case TrackStatus::kOk: return "ok";
    case TrackStatus::kLost: return "lost";
    case TrackStatus::kSplit: return "split";
    case TrackStatus::kJumped: return "jumped";
    case TrackStatus::kAtBorder: return "at_border";
  }
  return "unknown";
}

BlobTracker::BlobTracker(int expected, double max_jump_px)
    : expected_(expected), max_jump_px_(max_jump_px) {}

TrackResult BlobTracker::Update(const std::vector<Blob>& detected) {
  TrackResult result;
  const int n = static_cast<int>(detected.size());
  if (n < expected_) {
    result.status = TrackStatus::kLost;
    result.detail = std::to_string(n) + " blobs where " + std::to_string(expected_) + " expected";
    return result;
  }
  if (n > expected_) {
    result.status = TrackStatus::kSplit;
    result.detail = std::to_string(n) + " blobs where " + std::to_string(expected_) + " expected";
    return result;
  }
  for (const Blob& b : detected) {
    if (b.touches_border) {
      result.status = TrackStatus::kAtBorder;
      result.detail = "a blob at (" + std::to_string(b.centroid.x()) + ", " +
                      std::to_string(b.centroid.y()) + ") is cut by the image border";
      return result;
    }
  }
  if (previous_.empty()) {
    result.blobs = CanonicalOrder(detected);
  } else {
    // each labelled blob takes the nearest unclaimed detection
    std::vector<bool> taken(n, false);
    for (const Blob& before : previous_) {
      int best = -1;
      double best_distance = std::numeric_limits<double>::infinity();
      for (int i = 0; i < n; ++i) {
        const double distance = (detected[i].centroid - before.centroid).norm();
        if (!taken[i] && distance < best_distance) {
          best = i;
          best_distance = distance;
        }
      }
      if (best_distance > max_jump_px_) {
        result.status = TrackStatus::kJumped;
        result.detail = "blob " + std::to_string(result.blobs.size()) + " moved " +
                        std::to_string(best_distance) + " px in one frame";
        result.blobs.clear();
        return result;
      }
      taken[best] = true;
      result.blobs.push_back(detected[best]);
    }
  }
  previous_ = result.blobs;
  return result;
}

}  // namespace servobench
