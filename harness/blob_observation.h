#pragma once
// From the labelled blobs of a stereo pair to what the blob controllers see, using the
// believed calibration: image features, the triangulated point and the axis direction
// where the two interpretation planes meet (Cervera et al., eqs. 5–17), in E.

#include <vector>

#include "controllers/features.h"
#include "perception/blobs.h"

namespace servobench {

/// One camera's image feature of a blob: centroid, line angle, and the region measured.
BlobImageFeature ImageFeatureOf(const Blob& b);

/// left[i] and right[i] are the same blob (labelled alike). Throws std::invalid_argument
/// when the counts differ.
StereoBlobObservation MakeStereoBlobObservation(const std::vector<Blob>& left,
                                                const std::vector<Blob>& right,
                                                const StereoCalibration& believed);

}  // namespace servobench
