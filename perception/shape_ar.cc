#include "perception/shape_ar.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace servobench {

Eigen::VectorXd ArShapeDescriptor::Features() const {
  Eigen::VectorXd f(theta.size() + 2);
  f << theta, 10 * spread, 10 * sigma;
  return f;
}

ArShapeDescriptor DescribeContour(const std::vector<cv::Point>& contour, const ArShapeOptions& o) {
  if (o.order < 1 || o.order > 16 || o.samples < 4 * o.order || o.samples > 4096) {
    throw std::invalid_argument("AR shape: order " + std::to_string(o.order) + " and samples " +
                                std::to_string(o.samples) + " are out of range");
  }
  if (contour.size() < 8) throw std::invalid_argument("AR shape: the contour has fewer than 8 points");
  // resample the closed boundary at equal arc length
  const size_t n = contour.size();
  std::vector<double> cumulative(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const cv::Point d = contour[(i + 1) % n] - contour[i];
    cumulative[i + 1] = cumulative[i] + std::hypot(d.x, d.y);
  }
  const double perimeter = cumulative[n];
  std::vector<Eigen::Vector2d> points;
  size_t segment = 0;
  for (int k = 0; k < o.samples; ++k) {
    const double s = perimeter * k / o.samples;
    while (cumulative[segment + 1] < s) ++segment;
    const double t = (s - cumulative[segment]) / std::max(1e-12, cumulative[segment + 1] - cumulative[segment]);
    const cv::Point a = contour[segment], b = contour[(segment + 1) % n];
    points.emplace_back(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
  }
  // distances from the region's centroid, normalised to mean 1
  const cv::Moments m = cv::moments(contour);
  if (std::abs(m.m00) < 1e-9) throw std::invalid_argument("AR shape: the contour encloses no area");
  const Eigen::Vector2d centroid(m.m10 / m.m00, m.m01 / m.m00);
  Eigen::VectorXd r(o.samples);
  for (int k = 0; k < o.samples; ++k) r[k] = (points[k] - centroid).norm();
  r /= r.mean();
  // least squares over every circular position: r_k = α + Σ θ_j r_{k−j}, on the deviations
  // from the mean (α then follows), with a small ridge: a circle's r is nearly constant,
  // which leaves θ undetermined, and the ridge sends it to 0 instead of anywhere
  const Eigen::VectorXd dev = r.array() - 1.0;
  Eigen::MatrixXd A(o.samples, o.order);
  for (int k = 0; k < o.samples; ++k) {
    for (int j = 1; j <= o.order; ++j) A(k, j - 1) = dev[(k - j + o.samples) % o.samples];
  }
  const double ridge = 1e-2;   // ≫ a circle's pixel-noise energy (~1e-3), ≪ a polygon's (~0.3)
  const Eigen::MatrixXd AtA = A.transpose() * A + ridge * Eigen::MatrixXd::Identity(o.order, o.order);
  ArShapeDescriptor d;
  d.theta = AtA.ldlt().solve(A.transpose() * dev);
  d.alpha = 1.0 - d.theta.sum();              // α of r_k = α + Σ θ_j r_{k−j} with mean(r) = 1
  d.sigma = std::sqrt((A * d.theta - dev).squaredNorm() / o.samples);
  d.spread = std::sqrt(dev.squaredNorm() / o.samples);
  return d;
}

ArShapeDescriptor DescribeRegion(const cv::Mat& mask, const ArShapeOptions& options) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) throw std::invalid_argument("AR shape: the mask holds no region");
  size_t best = 0;
  for (size_t i = 1; i < contours.size(); ++i) {
    if (cv::contourArea(contours[i]) > cv::contourArea(contours[best])) best = i;
  }
  return DescribeContour(contours[best], options);
}

double ShapeDistance(const ArShapeDescriptor& a, const ArShapeDescriptor& b) {
  if (a.theta.size() != b.theta.size()) throw std::invalid_argument("AR shape: orders differ");
  return (a.Features() - b.Features()).norm();
}

}  // namespace servobench
