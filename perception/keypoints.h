#pragma once
// Keypoints matched between two images, for feature-based IBVS (controllers/
// feature_ibvs.h): detection and description by ORB (Rublee et al. 2011), AKAZE
// (Alcantarilla et al. 2013) or SIFT (Lowe 2004), all three in OpenCV 4.6; brute-force
// two-nearest-neighbour matching with Lowe's ratio test (a match is kept when its
// distance is below `ratio` times the second-best's); then RANSAC on a homography (a
// planar target: every inlier obeys x' ~ H x) or on the fundamental matrix (any rigid
// scene: x'ᵀ F x = 0), whose inliers are the matches kept.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace servobench {

enum class KeypointDetector { kOrb, kAkaze, kSift };
/// "orb", "akaze" or "sift"; throws std::invalid_argument otherwise.
KeypointDetector ParseKeypointDetector(const std::string& name);

/// An image's keypoints (pixel coordinates, top-left origin) and their descriptors, one row each.
struct Keypoints {
  std::vector<Eigen::Vector2d> uv;
  cv::Mat descriptors;
  bool binary = false;   // Hamming distances (ORB, AKAZE) or L2 (SIFT)
};

/// Detects and describes keypoints in a BGR image (converted to grey first), at most
/// max_features of them (ORB, SIFT: the strongest; AKAZE: its own threshold, then the
/// strongest max_features).
Keypoints DetectKeypoints(const cv::Mat& bgr, KeypointDetector detector, int max_features);

/// A match: index of the keypoint in the first set and in the second.
struct KeypointMatch {
  int a = -1, b = -1;
};

/// Each keypoint of `a` matched to its nearest neighbour in `b` when that one is nearer
/// than `ratio` times the second nearest (Lowe's ratio test).
std::vector<KeypointMatch> MatchKeypoints(const Keypoints& a, const Keypoints& b, double ratio);

enum class GeometricModel { kHomography, kFundamental };
/// "homography" or "fundamental"; throws std::invalid_argument otherwise.
GeometricModel ParseGeometricModel(const std::string& name);

/// The matches consistent with one homography or fundamental matrix by RANSAC
/// (threshold_px: the reprojection or epipolar distance, px), from a fixed seed so that
/// the same images give the same inliers. Fewer matches than the model needs (4, 8): none.
std::vector<KeypointMatch> GeometricInliers(const Keypoints& a, const Keypoints& b,
                                            const std::vector<KeypointMatch>& matches, GeometricModel model,
                                            double threshold_px);

}  // namespace servobench
