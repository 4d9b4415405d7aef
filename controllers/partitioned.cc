#include "controllers/partitioned.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "controllers/registry.h"

namespace servobench {

namespace {

// the signed area of the triangle (a, b, c) doubled: > 0 when counter-clockwise in (u, v)
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

Eigen::Vector2d Point(const Eigen::VectorXd& points, int i) { return points.segment<2>(2 * i); }

// the hull's signed area (px²), > 0 counter-clockwise; refuses a hull of no area
double HullArea(const Eigen::VectorXd& points, const std::vector<int>& hull) {
  double twice = 0;
  for (size_t k = 0; k < hull.size(); ++k) {
    const Eigen::Vector2d a = Point(points, hull[k]),
                          b = Point(points, hull[(k + 1) % hull.size()]);
    twice += a.x() * b.y() - b.x() * a.y();
  }
  if (hull.size() < 3 || !(std::abs(twice) > 0)) {
    throw std::domain_error("partitioned: the dots span no area (fewer than 3, or on one line)");
  }
  return 0.5 * twice;
}

}  // namespace

std::pair<int, int> FarthestPair(const Eigen::VectorXd& points) {
  const int n = static_cast<int>(points.size() / 2);
  std::pair<int, int> best{0, 1};
  double longest = -1;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double d = (Point(points, j) - Point(points, i)).squaredNorm();
      if (d > longest) longest = d, best = {i, j};
    }
  }
  return best;
}

std::vector<int> ConvexHull(const Eigen::VectorXd& points) {
  const int n = static_cast<int>(points.size() / 2);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const Eigen::Vector2d pa = Point(points, a), pb = Point(points, b);
    return pa.x() < pb.x() || (pa.x() == pb.x() && pa.y() < pb.y());
  });
  if (n < 3) return order;
  std::vector<int> hull(2 * n);
  int k = 0;
  auto turns_left = [&](int next) {
    return Cross(Point(points, hull[k - 2]), Point(points, hull[k - 1]), Point(points, next)) > 0;
  };
  // lower chain left to right, then upper chain right to left
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && !turns_left(order[i])) --k;
    hull[k++] = order[i];
  }
  for (int i = n - 2, lower = k + 1; i >= 0; --i) {
    while (k >= lower && !turns_left(order[i])) --k;
    hull[k++] = order[i];
  }
  hull.resize(k - 1);   // the last point is the first
  return hull;
}

std::optional<std::string> PartitionedController::Refuses(const Params& p, const Observables& o) {
  if (o.points < 3) return "partitioned needs 3 or more image points; the scenario gives " + std::to_string(o.points);
  if (p.depth == "stereo" && o.cameras < 2) return "depth=stereo needs two cameras; the scenario has one";
  if (p.depth == "truth" && !o.target_points) return "depth=truth needs the target's true points; the scenario has none";
  return std::nullopt;
}

PartitionedController::PartitionedController(const Params& params, double control_period_s)
    : Controller(params, control_period_s), depth_(ParsePointDepth(params.depth)) {
  ValidateConfig(params);
}

Eigen::VectorXd PartitionedController::FeaturesFor(const StereoBlobObservation& o,
                                                   const Pair& pair) const {
  const Eigen::VectorXd points = StackPoints(o, kLeft);
  const int n = static_cast<int>(o.blobs.size());
  if (n < 3) {
    throw std::domain_error("partitioned: " + std::to_string(n) + " dots, at least 3 needed");
  }
  const Eigen::Vector2d d = Point(points, pair.second) - Point(points, pair.first);
  Eigen::VectorXd s(2 * n + 2);
  s << points, 0.5 * std::log(std::abs(HullArea(points, ConvexHull(points)))),
      std::atan2(d.y(), d.x());
  return s;
}

Eigen::VectorXd PartitionedController::Features(const StereoBlobObservation& o) const {
  return FeaturesFor(o, FarthestPair(StackPoints(o, kLeft)));
}

Eigen::VectorXd PartitionedController::Error(const Eigen::VectorXd& s,
                                             const Eigen::VectorXd& s_star) const {
  RequireSameFeatureCount(s, s_star, "partitioned");
  Eigen::VectorXd e = s - s_star;
  e[e.size() - 1] = std::remainder(e[e.size() - 1], 2 * M_PI);
  return e;
}

Eigen::MatrixXd PartitionedController::CameraInteraction(
    const StereoBlobObservation& o, const StereoCalibration& calibration,
    const std::vector<Eigen::Vector3d>& depth_points_E, const Pair& pair) const {
  const int n = static_cast<int>(o.blobs.size());
  if (static_cast<int>(depth_points_E.size()) != n) {
    throw std::domain_error("partitioned: " + std::to_string(depth_points_E.size()) +
                            " depths for " + std::to_string(n) + " dots");
  }
  const CameraCalibration& camera = calibration.camera[kLeft];
  const Eigen::Isometry3d X_CE = camera.X_EC.inverse();
  const Eigen::VectorXd points = StackPoints(o, kLeft);
  Eigen::MatrixXd L(2 * n + 2, 6);
  for (int i = 0; i < n; ++i) {
    const double Z = (X_CE * depth_points_E[i]).z();
    if (!(Z > 0)) {
      throw std::domain_error("partitioned: dot " + std::to_string(i) + " has depth <= 0");
    }
    L.block<2, 6>(2 * i, 0) = PointInteraction(Point(points, i), Z, camera.intrinsics);
  }
  auto u_dot = [&](int i) { return L.row(2 * i); };
  auto v_dot = [&](int i) { return L.row(2 * i + 1); };
  // ln σ = ½ ln A, A = ½ Σ (u_k v_k+1 − u_k+1 v_k) over the hull: d ln σ = ½ dA / A
  const std::vector<int> hull = ConvexHull(points);
  const double area = HullArea(points, hull);
  Eigen::Matrix<double, 1, 6> area_dot = Eigen::Matrix<double, 1, 6>::Zero();
  for (size_t k = 0; k < hull.size(); ++k) {
    const int a = hull[k], b = hull[(k + 1) % hull.size()];
    area_dot += 0.5 * (u_dot(a) * points[2 * b + 1] + points[2 * a] * v_dot(b) -
                       u_dot(b) * points[2 * a + 1] - points[2 * b] * v_dot(a));
  }
  L.row(2 * n) = 0.5 * area_dot / area;
  // θ = atan2(dv, du): θ̇ = (du ḋv − dv ḋu) / |d|²
  const Eigen::Vector2d d = Point(points, pair.second) - Point(points, pair.first);
  L.row(2 * n + 1) = (d.x() * (v_dot(pair.second) - v_dot(pair.first)) -
                      d.y() * (u_dot(pair.second) - u_dot(pair.first))) /
                     d.squaredNorm();
  return L;
}

std::vector<Eigen::Vector3d> PartitionedController::DepthsFor(
    const StereoBlobObservation& o, const StereoBlobObservation& desired) const {
  return depth_ == PointDepth::kGoal ? DepthPoints(desired, PointDepth::kGoal)
                                     : DepthPoints(o, depth_);
}

Eigen::MatrixXd PartitionedController::InteractionMatrix(
    const StereoBlobObservation& o, const StereoCalibration& calibration) const {
  const Matrix6d M = TwistTransform(calibration.camera[kLeft].X_EC.inverse());
  return CameraInteraction(o, calibration, DepthPoints(o, depth_),
                           FarthestPair(StackPoints(o, kLeft))) *
         M;
}

ControlStep PartitionedController::Compute(const StereoBlobObservation& current,
                                           const StereoBlobObservation& desired,
                                           const StereoCalibration& calibration) const {
  const Pair pair = FarthestPair(StackPoints(desired, kLeft));
  ControlStep step;
  step.features = FeaturesFor(current, pair);
  step.error = Error(step.features, FeaturesFor(desired, pair));
  const Eigen::MatrixXd L_C = ChosenInteraction(
      [&](const StereoBlobObservation& o) {
        return CameraInteraction(o, calibration, DepthsFor(o, desired), pair);
      },
      current, desired);
  const Eigen::Isometry3d X_EC = calibration.camera[kLeft].X_EC;
  step.interaction = L_C * TwistTransform(X_EC.inverse());
  RankAndCondition(step.interaction, &step.rank, &step.condition);

  const int n = static_cast<int>(current.blobs.size());
  const double dt = control_period_s();
  const Vector6d gains = Gains(step.error);
  double depth_sum = 0;
  for (const Eigen::Vector3d& p_E : DepthsFor(current, desired))
    depth_sum += (X_EC.inverse() * p_E).z();
  // the optical-axis motions from the area and the angle (signs: header)
  Vector6d T_C = Vector6d::Zero();
  T_C[2] = -gains[2] * (depth_sum / n) * step.error[2 * n] / dt;
  T_C[5] = gains[5] * step.error[2 * n + 1] / dt;
  // the rest from the points, with the image motion T_z causes taken out
  const std::vector<int> xy = {0, 1, 3, 4};
  const Eigen::MatrixXd L_points = L_C.topRows(2 * n);
  const Eigen::MatrixXd L_xy = L_points(Eigen::all, xy), L_z = L_points(Eigen::all, {2, 5});
  const Eigen::MatrixXd L_xy_pinv = Inverse(L_xy);
  const Eigen::Vector2d T_z(T_C[2], T_C[5]);
  const Eigen::Vector4d T_xy =
      -(gains(xy).asDiagonal() * (L_xy_pinv * step.error.head(2 * n))) / dt -
      L_xy_pinv * (L_z * T_z);
  T_C(xy) = T_xy;
  step.twist_E = TwistTransform(X_EC) * T_C;
  return step;
}

namespace {
[[maybe_unused]] const bool kRegistered = Controllers().Register(LawEntryFor<PartitionedController>(
    "partitioned", "Corke & Hutchinson 2001: v_z, ω_z from area and angle, then −L_xy⁺(λe + L_z T_z)"));
}  // namespace

}  // namespace servobench
