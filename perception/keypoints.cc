#include "perception/keypoints.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace servobench {

KeypointDetector ParseKeypointDetector(const std::string& name) {
  if (name == "orb") return KeypointDetector::kOrb;
  if (name == "akaze") return KeypointDetector::kAkaze;
  if (name == "sift") return KeypointDetector::kSift;
  throw std::invalid_argument("unknown detector '" + name + "' (known: orb, akaze, sift)");
}

GeometricModel ParseGeometricModel(const std::string& name) {
  if (name == "homography") return GeometricModel::kHomography;
  if (name == "fundamental") return GeometricModel::kFundamental;
  throw std::invalid_argument("unknown model '" + name + "' (known: homography, fundamental)");
}

Keypoints DetectKeypoints(const cv::Mat& bgr, KeypointDetector detector, int max_features) {
  if (bgr.type() != CV_8UC3) throw std::invalid_argument("DetectKeypoints: a CV_8UC3 image expected");
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Ptr<cv::Feature2D> f;
  switch (detector) {
    case KeypointDetector::kOrb: f = cv::ORB::create(max_features); break;
    case KeypointDetector::kAkaze: f = cv::AKAZE::create(); break;
    case KeypointDetector::kSift: f = cv::SIFT::create(max_features); break;
  }
  std::vector<cv::KeyPoint> points;
  Keypoints k;
  f->detectAndCompute(grey, cv::noArray(), points, k.descriptors);
  if (detector == KeypointDetector::kAkaze && static_cast<int>(points.size()) > max_features) {
    // the strongest max_features, and their descriptors' rows with them
    std::vector<int> order(points.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(), [&](int i, int j) { return points[i].response > points[j].response; });
    order.resize(max_features);
    std::vector<cv::KeyPoint> kept;
    cv::Mat rows;
    for (int i : order) {
      kept.push_back(points[i]);
      rows.push_back(k.descriptors.row(i));
    }
    points = kept;
    k.descriptors = rows;
  }
  for (const cv::KeyPoint& p : points) k.uv.emplace_back(p.pt.x, p.pt.y);
  k.binary = detector != KeypointDetector::kSift;
  return k;
}

std::vector<KeypointMatch> MatchKeypoints(const Keypoints& a, const Keypoints& b, double ratio) {
  std::vector<KeypointMatch> out;
  if (a.uv.empty() || b.uv.size() < 2) return out;
  cv::BFMatcher matcher(a.binary ? cv::NORM_HAMMING : cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(a.descriptors, b.descriptors, knn, 2);
  for (const std::vector<cv::DMatch>& m : knn) {
    if (m.size() == 2 && m[0].distance < ratio * m[1].distance) out.push_back({m[0].queryIdx, m[0].trainIdx});
  }
  return out;
}

std::vector<KeypointMatch> GeometricInliers(const Keypoints& a, const Keypoints& b,
                                            const std::vector<KeypointMatch>& matches, GeometricModel model,
                                            double threshold_px) {
  const size_t needed = model == GeometricModel::kHomography ? 4 : 8;
  if (matches.size() < needed) return {};
  std::vector<cv::Point2f> pa, pb;
  for (const KeypointMatch& m : matches) {
    pa.emplace_back(static_cast<float>(a.uv[m.a].x()), static_cast<float>(a.uv[m.a].y()));
    pb.emplace_back(static_cast<float>(b.uv[m.b].x()), static_cast<float>(b.uv[m.b].y()));
  }
  // OpenCV's RANSAC draws from cv::theRNG(): seeded here, the same images give the same inliers
  cv::theRNG().state = 0x5345525642454e43ull;
  std::vector<uchar> mask;
  if (model == GeometricModel::kHomography) {
    cv::findHomography(pa, pb, cv::RANSAC, threshold_px, mask, 2000, 0.995);
  } else {
    cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, threshold_px, 0.995, mask);
  }
  std::vector<KeypointMatch> inliers;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) inliers.push_back(matches[i]);
  }
  return inliers;
}

}  // namespace servobench
