#include "perception/half_ellipse.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace servobench {
namespace {

using Conic = Eigen::Matrix<double, 6, 1>;   // A u² + B uv + C v² + D u + E v + F = 0

Eigen::Matrix<double, 1, 6> ConicRow(const Eigen::Vector2d& p) {
  Eigen::Matrix<double, 1, 6> r;
  r << p.x() * p.x(), p.x() * p.y(), p.y() * p.y(), p.x(), p.y(), 1;
  return r;
}

// the conic of least algebraic error through the points (unit coefficient norm), in
// coordinates centred and scaled for conditioning
bool FitConic(const std::vector<Eigen::Vector2d>& points, Conic* conic) {
  const int n = static_cast<int>(points.size());
  Eigen::MatrixXd A(n, 6);
  for (int i = 0; i < n; ++i) A.row(i) = ConicRow(points[i]);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  *conic = svd.matrixV().col(5);
  return conic->allFinite();
}

bool ConicToEllipse(const Conic& c, Ellipse* e) {
  const double A = c[0], B = c[1], C = c[2], D = c[3], E = c[4], F = c[5];
  const double disc = B * B - 4 * A * C;
  if (!(disc < 0)) return false;   // not an ellipse
  Eigen::Matrix2d Q;
  Q << A, B / 2, B / 2, C;
  const Eigen::Vector2d centre = Q.ldlt().solve(Eigen::Vector2d(-D / 2, -E / 2));
  const double Fc = F + 0.5 * (D * centre.x() + E * centre.y());   // value at the centre
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(Q);
  const Eigen::Vector2d lambda = eig.eigenvalues();                 // ascending
  // λ_i s_i² = −Fc on the axes
  if (!(-Fc / lambda[0] > 0 && -Fc / lambda[1] > 0)) return false;
  double s0 = std::sqrt(-Fc / lambda[0]), s1 = std::sqrt(-Fc / lambda[1]);
  Eigen::Vector2d axis = eig.eigenvectors().col(0);
  if (s0 < s1) {   // a negative definite Q orders the axes the other way
    std::swap(s0, s1);
    axis = eig.eigenvectors().col(1);
  }
  e->centre = centre;
  e->a = s0;
  e->b = s1;
  e->angle = std::atan2(axis.y(), axis.x());
  return std::isfinite(e->a) && std::isfinite(e->b);
}

}  // namespace

Eigen::Vector2d Ellipse::PointAt(double t) const {
  const Eigen::Vector2d ea(std::cos(angle), std::sin(angle)), eb(-std::sin(angle), std::cos(angle));
  return centre + a * std::cos(t) * ea + b * std::sin(t) * eb;
}

Eigen::Vector2d Ellipse::TangentPoint(const Eigen::Vector2d& n) const {
  // x = c + A Aᵀ n / sqrt(nᵀ A Aᵀ n) with A = [a e_a, b e_b]: the support point along n
  const Eigen::Vector2d ea(std::cos(angle), std::sin(angle)), eb(-std::sin(angle), std::cos(angle));
  const Eigen::Matrix2d S = a * a * ea * ea.transpose() + b * b * eb * eb.transpose();
  const Eigen::Vector2d Sn = S * n;
  return centre + Sn / std::sqrt(n.dot(Sn));
}

double Ellipse::Distance(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d ea(std::cos(angle), std::sin(angle)), eb(-std::sin(angle), std::cos(angle));
  const Eigen::Vector2d d = p - centre;
  const double x = d.dot(ea) / a, y = d.dot(eb) / b;
  const double f = x * x + y * y - 1;
  const Eigen::Vector2d grad = 2 * (x / a) * ea + 2 * (y / b) * eb;
  return std::abs(f) / std::max(1e-12, grad.norm());
}

Eigen::Vector2d DownwardNormal(const Eigen::Vector2d& d) {
  Eigen::Vector2d n(-d.y(), d.x());
  n.normalize();
  return n.y() < 0 ? Eigen::Vector2d(-n) : n;
}

std::vector<Eigen::Vector2d> BoundaryPoints(const cv::Mat& mask, const cv::Mat& gray,
                                            const cv::Rect& roi_in, BoundarySide side) {
  const cv::Rect roi = roi_in & cv::Rect(0, 0, mask.cols, mask.rows);
  std::vector<Eigen::Vector2d> points;
  const bool columns = side == BoundarySide::kBottom || side == BoundarySide::kTop;
  const int lines = columns ? roi.width : roi.height;
  const int span = columns ? roi.height : roi.width;
  // pixel (along the scan s, across it l) and the scan's direction (outwards: +1 or -1)
  const int outward = side == BoundarySide::kLeft || side == BoundarySide::kTop ? -1 : 1;
  auto at = [&](const cv::Mat& image, int l, int s) {
    return columns ? image.at<uint8_t>(s, l) : image.at<uint8_t>(l, s);
  };
  const int limit = columns ? gray.rows : gray.cols;
  for (int i = 0; i < lines; ++i) {
    const int l = (columns ? roi.x : roi.y) + i;
    const int first = columns ? roi.y : roi.x;
    int edge = -1;   // the outermost mask pixel along the scan
    for (int j = 0; j < span; ++j) {
      const int s = outward > 0 ? first + span - 1 - j : first + j;
      if (at(mask, l, s)) {
        edge = s;
        break;
      }
    }
    if (edge < 0) continue;
    // the edge lies between edge and edge + outward; put it on the gradient maximum
    // (differences at the half-pixel positions around it, scanning in +s)
    double g[5];
    for (int k = 0; k < 5; ++k) {
      const int s = edge - 2 + k;
      g[k] = (s >= 0 && s + 1 < limit) ? std::abs(double(at(gray, l, s + 1)) - double(at(gray, l, s))) : 0;
    }
    // g[k] is the difference between s = edge − 2 + k and s + 1: the boundary candidates
    // are g[2] (outward +1) or g[1] (outward −1); search the three around the candidate
    const int centre = outward > 0 ? 2 : 1;
    int best = centre;
    for (int k = centre - 1; k <= centre + 1; ++k) {
      if (g[k] > g[best]) best = k;
    }
    double where = edge - 2 + centre + 0.5;
    if (g[best] > 0 && best >= 1 && best <= 3) {
      const double denom = g[best - 1] - 2 * g[best] + g[best + 1];
      const double offset = denom < 0 ? 0.5 * (g[best - 1] - g[best + 1]) / denom : 0;
      where = edge - 2 + best + 0.5 + std::max(-0.5, std::min(0.5, offset));
    }
    points.push_back(columns ? Eigen::Vector2d(l, where) : Eigen::Vector2d(where, l));
  }
  return points;
}

std::vector<Eigen::Vector2d> LowerBoundaryPoints(const cv::Mat& mask, const cv::Mat& gray,
                                                 const cv::Rect& roi) {
  return BoundaryPoints(mask, gray, roi, BoundarySide::kBottom);
}

namespace {

// The randomized Hough transform both fits share: hypotheses solved from random samples
// of sample_size points, each voted for by the points within vote of it, the winner
// refined twice by least squares over its voters (the refined ellipse may gather a few
// more). solve(indices, &ellipse) returns false for a degenerate sample.
template <typename Solve>
HalfEllipseFit RandomizedHough(const std::vector<Eigen::Vector2d>& points, int sample_size,
                               double vote, const HalfEllipseOptions& o, Solve solve) {
  HalfEllipseFit fit;
  const int n = static_cast<int>(points.size());
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  Ellipse best;
  int best_votes = -1;
  for (int h = 0; h < o.hypotheses; ++h) {
    std::vector<int> sample;
    while (static_cast<int>(sample.size()) < sample_size) {
      const int i = pick(rng);
      if (std::find(sample.begin(), sample.end(), i) == sample.end()) sample.push_back(i);
    }
    Ellipse e;
    if (!solve(sample, &e)) continue;
    int votes = 0;
    for (const auto& p : points) votes += e.Distance(p) < vote;
    if (votes > best_votes) {
      best_votes = votes;
      best = e;
    }
  }
  if (best_votes < 0) {
    fit.detail = "no ellipse among the hypotheses";
    return fit;
  }
  for (int round = 0; round < 2; ++round) {
    std::vector<int> voters;
    for (int i = 0; i < n; ++i) {
      if (best.Distance(points[i]) < vote) voters.push_back(i);
    }
    Ellipse refined;
    if (static_cast<int>(voters.size()) >= sample_size && solve(voters, &refined)) best = refined;
  }
  double sq = 0;
  for (const auto& p : points) {
    const double d = best.Distance(p);
    if (d < vote) {
      ++fit.support;
      sq += d * d;
    }
  }
  fit.ellipse = best;
  fit.rms_px = fit.support ? std::sqrt(sq / fit.support) : 0;
  if (fit.support < o.min_support * n) {
    fit.detail = "the best ellipse collects " + std::to_string(fit.support) + " of " +
                 std::to_string(n) + " boundary points";
    return fit;
  }
  fit.found = true;
  return fit;
}

std::string TooFew(int n, int needed) {
  return std::to_string(n) + " boundary points, " + std::to_string(needed) + " needed";
}

}  // namespace

HalfEllipseFit FitHalfEllipse(const std::vector<Eigen::Vector2d>& points_in,
                              const HalfEllipseOptions& o) {
  const int n = static_cast<int>(points_in.size());
  if (n < std::max(5, o.min_points)) {
    HalfEllipseFit fit;
    fit.detail = TooFew(n, std::max(5, o.min_points));
    return fit;
  }
  // centre and scale the points: conic fits are badly conditioned in raw pixels
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points_in) mean += p;
  mean /= n;
  double scale = 0;
  for (const auto& p : points_in) scale += (p - mean).norm();
  scale = std::max(1e-9, scale / n);
  std::vector<Eigen::Vector2d> points;
  for (const auto& p : points_in) points.push_back((p - mean) / scale);
  HalfEllipseFit fit = RandomizedHough(points, 5, o.vote_px / scale, o,
                                       [&](const std::vector<int>& idx, Ellipse* e) {
    std::vector<Eigen::Vector2d> sample;
    for (int i : idx) sample.push_back(points[i]);
    Conic c;
    // far larger than the point set: a degenerate sample
    return FitConic(sample, &c) && ConicToEllipse(c, e) && e->a <= 20 && e->b >= 1e-3;
  });
  fit.ellipse.centre = mean + scale * fit.ellipse.centre;
  fit.ellipse.a *= scale;
  fit.ellipse.b *= scale;
  fit.rms_px *= scale;
  return fit;
}

HalfEllipseFit FitScaledEllipse(const std::vector<Eigen::Vector2d>& points, const Ellipse& shape,
                                const HalfEllipseOptions& o) {
  const int n = static_cast<int>(points.size());
  if (n < std::max(3, o.min_points)) {
    HalfEllipseFit fit;
    fit.detail = TooFew(n, std::max(3, o.min_points));
    return fit;
  }
  if (!(shape.a > 0 && shape.b > 0)) throw std::invalid_argument("FitScaledEllipse: the shape has no size");
  // S⁻¹ of the shape, in the shape's units (a = 1)
  const Eigen::Vector2d ea(std::cos(shape.angle), std::sin(shape.angle));
  const Eigen::Vector2d eb(-std::sin(shape.angle), std::cos(shape.angle));
  const double ratio = shape.b / shape.a;
  const Eigen::Matrix2d Sinv = ea * ea.transpose() + eb * eb.transpose() / (ratio * ratio);
  // centred coordinates for conditioning
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= n;
  // pᵀS⁻¹p = 2 wᵀp − k with w = S⁻¹c, k = cᵀS⁻¹c − ρ²
  return RandomizedHough(points, 3, o.vote_px, o, [&](const std::vector<int>& idx, Ellipse* e) {
    Eigen::MatrixXd A(idx.size(), 3);
    Eigen::VectorXd rhs(idx.size());
    for (size_t i = 0; i < idx.size(); ++i) {
      const Eigen::Vector2d p = points[idx[i]] - mean;
      A.row(i) << 2 * p.x(), 2 * p.y(), -1;
      rhs[i] = p.dot(Sinv * p);
    }
    const Eigen::Vector3d x = A.colPivHouseholderQr().solve(rhs);
    if (!x.allFinite()) return false;
    const Eigen::Vector2d c = Sinv.ldlt().solve(x.head<2>());
    const double rho2 = c.dot(Sinv * c) - x[2];
    if (!(rho2 > 0)) return false;
    e->centre = c + mean;
    e->a = std::sqrt(rho2);
    e->b = ratio * e->a;
    e->angle = shape.angle;
    return true;
  });
}

LowerHalfEllipse MeasureLowerHalfEllipse(const cv::Mat& mask, const cv::Mat& gray,
                                         const Eigen::Vector2d& normal,
                                         const HalfEllipseOptions& options, const Ellipse& shape) {
  LowerHalfEllipse r;
  cv::Rect box = cv::boundingRect(mask);
  box.x -= 3;
  box.y -= 3;
  box.width += 6;
  box.height += 6;
  r.points = LowerBoundaryPoints(mask, gray, box);
  const HalfEllipseFit fit =
      shape.a > 0 ? FitScaledEllipse(r.points, shape, options) : FitHalfEllipse(r.points, options);
  if (!fit.found) {
    r.detail = fit.detail;
    return r;
  }
  r.found = true;
  r.ellipse = fit.ellipse;
  r.tangent = fit.ellipse.TangentPoint(normal);
  return r;
}

Ellipse Translated(Ellipse e, const Eigen::Vector2d& d) {
  e.centre += d;
  return e;
}

LowerHalfEllipse Translated(LowerHalfEllipse h, const Eigen::Vector2d& d) {
  h.ellipse = Translated(h.ellipse, d);
  h.tangent += d;
  for (Eigen::Vector2d& p : h.points) p += d;
  return h;
}

}  // namespace servobench
