#include "perception/lines.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "perception/half_ellipse.h"

namespace servobench {

double ImageLine::AngleDeg() const {
  double a = std::atan2(direction.y(), direction.x()) * 180 / M_PI;
  while (a <= -90) a += 180;
  while (a > 90) a -= 180;
  return a;
}

Eigen::Vector2d Intersect(const ImageLine& a, const ImageLine& b) {
  // a.point + s a.dir = b.point + t b.dir
  Eigen::Matrix2d A;
  A << a.direction, -b.direction;
  if (std::abs(A.determinant()) < 1e-9) throw std::domain_error("intersection of parallel lines");
  const Eigen::Vector2d st = A.inverse() * (b.point - a.point);
  return a.point + st[0] * a.direction;
}

namespace {
bool NearHorizontal(const ImageLine& l) { return std::abs(l.AngleDeg()) < 35; }
bool NearVertical(const ImageLine& l) { return std::abs(l.AngleDeg()) > 55; }
}  // namespace

ImageLine FitDominantLine(const std::vector<Eigen::Vector2d>& points, double inlier_px, int hypotheses) {
  ImageLine line;
  const int n = static_cast<int>(points.size());
  if (n < 2) return line;
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> pick(0, n - 1);
  Eigen::Vector2d best_point = points[0], best_normal(0, 1);
  int best_votes = -1;
  auto votes_for = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& normal) {
    int votes = 0;
    for (const Eigen::Vector2d& q : points) votes += std::abs(normal.dot(q - p)) <= inlier_px;
    return votes;
  };
  for (int h = 0; h < hypotheses; ++h) {
    const int i = pick(rng), j = pick(rng);
    const Eigen::Vector2d d = points[j] - points[i];
    if (d.norm() < 3) continue;
    const Eigen::Vector2d normal = Eigen::Vector2d(-d.y(), d.x()).normalized();
    const int votes = votes_for(points[i], normal);
    if (votes > best_votes) {
      best_votes = votes;
      best_point = points[i];
      best_normal = normal;
    }
  }
  // least squares over the voters (principal axis), twice
  for (int round = 0; round < 2; ++round) {
    std::vector<Eigen::Vector2d> in;
    for (const Eigen::Vector2d& q : points) {
      if (std::abs(best_normal.dot(q - best_point)) <= inlier_px) in.push_back(q);
    }
    if (in.size() < 2) break;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& q : in) mean += q;
    mean /= in.size();
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& q : in) cov += (q - mean) * (q - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    best_point = mean;
    best_normal = eig.eigenvectors().col(0);
  }
  line.point = best_point;
  line.direction = Eigen::Vector2d(best_normal.y(), -best_normal.x());
  if (line.direction.x() < 0) line.direction = -line.direction;
  line.t_min = 1e18;
  line.t_max = -1e18;
  double v = 0;
  for (const Eigen::Vector2d& q : points) {
    if (std::abs(best_normal.dot(q - best_point)) > inlier_px) continue;
    const double t = line.direction.dot(q - line.point);
    line.t_min = std::min(line.t_min, t);
    line.t_max = std::max(line.t_max, t);
    v += q.y();
    ++line.support;
  }
  line.mean_v = line.support ? v / line.support : 0;
  return line;
}

BottomEdge FindMaskBottomEdge(const cv::Mat& mask, const cv::Mat& gray, double min_length) {
  BottomEdge e;
  const cv::Rect box = cv::boundingRect(mask);
  if (box.width < 4 || box.height < 4) {
    e.detail = "the region is smaller than 4 px";
    return e;
  }
  // the front face: the region's pixels of the shade found just above its lowest middle
  // (flat, evenly lit faces render in one shade; a side face in another)
  const ImageLine lowest = FitDominantLine(LowerBoundaryPoints(mask, gray, box));
  const Eigen::Vector2d probe = lowest.point - 3 * Eigen::Vector2d(0, 1);
  std::vector<int> shades;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -2; du <= 2; ++du) {
      const int u = static_cast<int>(std::lround(probe.x())) + du, v = static_cast<int>(std::lround(probe.y())) + dv;
      if (u >= 0 && v >= 0 && u < mask.cols && v < mask.rows && mask.at<uint8_t>(v, u)) shades.push_back(gray.at<uint8_t>(v, u));
    }
  }
  if (shades.empty()) {
    e.detail = "no region pixels above its bottom edge";
    return e;
  }
  std::nth_element(shades.begin(), shades.begin() + shades.size() / 2, shades.end());
  const int shade = shades[shades.size() / 2];
  cv::Mat face = mask & (cv::abs(gray - shade) <= 14);   // within 14 gray levels
  cv::morphologyEx(face, face, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(face, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  for (int i = 1; i < n; ++i) {
    if (best < 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  }
  if (best < 0) {
    e.detail = "no front face of one shade";
    return e;
  }
  face = labels == best;
  const cv::Rect fbox = cv::boundingRect(face);
  const ImageLine bottom = FitDominantLine(LowerBoundaryPoints(face, gray, fbox));
  if (!(NearHorizontal(bottom) && bottom.Length() >= min_length)) {
    e.detail = "no near-horizontal line of " + std::to_string(static_cast<int>(min_length)) +
               " px or more in the front face's lower boundary";
    return e;
  }
  e.line = bottom;
  // the face's sides over its lower part (above it a grasped peg's sides are the fingers'),
  // stopping short of the bottom edge's blur
  const cv::Rect lower(fbox.x, fbox.y + fbox.height / 3, fbox.width, std::max(1, fbox.height - fbox.height / 3 - 2));
  const BoundarySide sides[2] = {BoundarySide::kLeft, BoundarySide::kRight};
  for (int end = 0; end < 2; ++end) {
    e.corners[end] = bottom.End(end);
    const ImageLine side = FitDominantLine(BoundaryPoints(face, gray, lower, sides[end]));
    if (side.support >= 4 && NearVertical(side)) {
      const Eigen::Vector2d x = Intersect(bottom, side);
      if ((x - bottom.End(end)).norm() < 8) e.corners[end] = x;
    }
  }
  e.midpoint = 0.5 * (e.corners[0] + e.corners[1]);
  e.angle_deg = bottom.AngleDeg();
  e.found = true;
  return e;
}

Quadrilateral FindMaskQuadrilateral(const cv::Mat& mask, const cv::Mat& gray) {
  Quadrilateral q;
  const cv::Rect box = cv::boundingRect(mask);
  if (box.width < 6 || box.height < 6) {
    q.detail = "the region is smaller than 6 px";
    return q;
  }
  const cv::Rect middle_rows(box.x, box.y + box.height / 4, box.width, std::max(1, box.height / 2));
  const cv::Rect middle_cols(box.x + box.width / 4, box.y, std::max(1, box.width / 2), box.height);
  const ImageLine bottom = FitDominantLine(BoundaryPoints(mask, gray, middle_cols, BoundarySide::kBottom));
  const ImageLine top = FitDominantLine(BoundaryPoints(mask, gray, middle_cols, BoundarySide::kTop));
  const ImageLine left = FitDominantLine(BoundaryPoints(mask, gray, middle_rows, BoundarySide::kLeft));
  const ImageLine right = FitDominantLine(BoundaryPoints(mask, gray, middle_rows, BoundarySide::kRight));
  if (!(NearHorizontal(bottom) && NearHorizontal(top) && NearVertical(left) && NearVertical(right)) ||
      std::min({bottom.support, top.support, left.support, right.support}) < 3) {
    q.detail = "the region's boundaries are not two near-horizontal and two near-vertical lines";
    return q;
  }
  q.corners[0] = Intersect(bottom, left);
  q.corners[1] = Intersect(bottom, right);
  q.corners[2] = Intersect(top, left);
  q.corners[3] = Intersect(top, right);
  q.bottom_angle_deg = bottom.AngleDeg();
  q.found = true;
  return q;
}

ImageLine Translated(ImageLine line, const Eigen::Vector2d& d) {
  line.point += d;          // direction and the extent along it are the same
  line.mean_v += d.y();
  return line;
}

BottomEdge Translated(BottomEdge edge, const Eigen::Vector2d& d) {
  edge.line = Translated(edge.line, d);
  for (Eigen::Vector2d& c : edge.corners) c += d;
  edge.midpoint += d;
  return edge;
}

}  // namespace servobench
