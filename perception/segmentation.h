#pragma once
// Image segmentation the head scenarios' perception is made of: images compared against
// a reference, the connected region nearest a point where a model expects an object, and
// an object held in a hand separated from the hand by the hand's own image (Pauli et
// al. §5: object in hand, hand alone, background).

#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

/// 8-bit gray of a BGR image.
cv::Mat GrayImage(const cv::Mat& bgr);

/// The pixels (255) where two BGR images differ by more than threshold in any channel.
cv::Mat ImageDifference(const cv::Mat& a, const cv::Mat& b, int threshold = 30);

/// The 8-connected region of mask, of min_area_px or more, whose centroid lies nearest
/// expected (pixels); empty when there is none.
cv::Mat NearestRegion(const cv::Mat& mask, const Eigen::Vector2d& expected, int min_area_px);

struct HeldObject {
  cv::Mat region;                            // the object's pixels (255), opened and closed
  std::optional<cv::Point> template_offset;  // where the hand was found against its image
};

/// The object in object_view that is neither background nor hand: what differs from the
/// background, minus what still differs from the hand's image after that image is shifted
/// to where it best matches (normalised cross-correlation within search_margin_px: a
/// real hand does not return to a pose exactly).
HeldObject SegmentHeldObject(const cv::Mat& object_view, const cv::Mat& hand_view, const cv::Mat& background,
                             int search_margin_px = 8);

}  // namespace servobench
