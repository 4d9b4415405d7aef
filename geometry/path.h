#pragma once
// How straight a trajectory is: an image trajectory (pixels) or a camera path (metres).

#include <algorithm>
#include <vector>

#include <Eigen/Core>

namespace servobench {

/// The summed length of the polyline through the points.
template <int N>
double PathLength(const std::vector<Eigen::Matrix<double, N, 1>>& path) {
  double length = 0;
  for (size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

/// The chord from first to last point over the path length: 1 for a straight path (and
/// for one that does not move), less the more it wanders.
template <int N>
double Straightness(const std::vector<Eigen::Matrix<double, N, 1>>& path) {
  if (path.size() < 2) return 1;
  const double length = PathLength(path);
  return length > 1e-9 ? (path.back() - path.front()).norm() / length : 1;
}

/// The largest distance of a point from the chord's line, over the chord's length: 0 for a
/// straight path (and for one whose ends coincide, which has no chord).
template <int N>
double MaxDeviationRatio(const std::vector<Eigen::Matrix<double, N, 1>>& path) {
  if (path.size() < 2) return 0;
  const Eigen::Matrix<double, N, 1> a = path.front();
  const double chord = (path.back() - a).norm();
  if (chord < 1e-9) return 0;
  const Eigen::Matrix<double, N, 1> along = (path.back() - a) / chord;
  double deviation = 0;
  for (const auto& p : path) {
    const Eigen::Matrix<double, N, 1> d = p - a;
    deviation = std::max(deviation, (d - d.dot(along) * along).norm());
  }
  return deviation / chord;
}

}  // namespace servobench
