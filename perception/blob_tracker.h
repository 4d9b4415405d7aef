#pragma once
// Blob identities: labelled the same way in both cameras and kept from frame to frame.
// A blob that disappears, splits or jumps is reported, never silently replaced.

#include <string>
#include <vector>

#include "perception/blobs.h"

namespace servobench {

/// Puts the blobs of one image in a canonical order that follows the object, not the
/// image: for two elongated blobs (the pliers' handles) the order is across the pair's
/// symmetry axis, which runs from where the two blob axes meet to the pair's midpoint.
/// It is invariant to rotation and translation in the image, so the two cameras (and
/// the start and goal views) label the same handle alike. Other counts: by u, then v.
std::vector<Blob> CanonicalOrder(std::vector<Blob> blobs);

enum class TrackStatus { kOk, kLost, kSplit, kJumped, kAtBorder };
const char* TrackStatusName(TrackStatus status);

struct TrackResult {
  TrackStatus status = TrackStatus::kOk;
  std::string detail;          // one line, for the episode's end reason
  std::vector<Blob> blobs;     // labelled: blobs[i] is blob i (only when status is kOk)
};

class BlobTracker {
 public:
  /// expected: how many blobs the target shows; max_jump_px: the largest centroid motion
  /// between two frames that still counts as the same blob.
  BlobTracker(int expected, double max_jump_px);

  /// Labels this frame's blobs; the first frame after Reset() in canonical order.
  TrackResult Update(const std::vector<Blob>& detected);
  void Reset() { previous_.clear(); }

 private:
  int expected_;
  double max_jump_px_;
  std::vector<Blob> previous_;
};

}  // namespace servobench
