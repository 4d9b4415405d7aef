// §4 of Pauli et al.: the optical axis of each head camera, from servoing the hand tip to
// the image centre in two planes.

#include <memory>

#include <Eigen/LU>

#include "harness/scenarios/head_task.h"
#include "perception/hand_tip.h"

namespace servobench::head_task {

// ---------------------------------------------------------------------------------------
// §4: the optical axis


// where M says the image point (u, v) is seen in the plane X = x: the two rows of
// (m1 − u m3) · P = 0, (m2 − v m3) · P = 0 solved for Y, Z
Eigen::Vector3d BackProjectToPlaneX(const Matrix34d& M, const Eigen::Vector2d& p, double x) {
  const Eigen::RowVector4d a = M.row(0) - p.x() * M.row(2);
  const Eigen::RowVector4d b = M.row(1) - p.y() * M.row(2);
  Eigen::Matrix2d A;
  A << a[1], a[2], b[1], b[2];
  const Eigen::Vector2d rhs(-(a[0] * x + a[3]), -(b[0] * x + b[3]));
  const Eigen::Vector2d yz = A.lu().solve(rhs);
  return Eigen::Vector3d(x, yz.x(), yz.y());
}

Eigen::Vector2d ImageCentre(int width, int height) {
  return Eigen::Vector2d((width - 1) / 2.0, (height - 1) / 2.0);
}

namespace {

// Servoes the hand tip to camera c's image centre in the plane X = x (2×2 Jacobian: the Y
// and Z columns of eq. 6) from a start offset from where M says the axis crosses it; then
// keeps the end point in *estimate and goes on to the far plane, or to `then`.
Next ServoInPlane(HeadTask& t, int c, int plane, std::shared_ptr<AxisEstimate> estimate,
                  std::function<Next(const AxisEstimate&)> then) {
  const HeadTaskConfig& task = t.task();
  const Eigen::Vector2d centre = ImageCentre(t.width(), t.height());
  const double x = plane == 0 ? task.axis_near_x_m : task.axis_far_x_m;
  Eigen::Vector2d offset = task.axis_start_offset_m;
  if (task.start.sampled) offset += task.start.offset_spread_m * Eigen::Vector2d(t.StartNoise(), t.StartNoise());
  const Eigen::Vector3d tip_start =
      BackProjectToPlaneX(t.calibration().cameras[c].M, centre, x) + Eigen::Vector3d(0, offset.x(), offset.y());
  // the TCP sits a fixed offset from the tip point at this hand orientation
  Eigen::Vector3d tcp_from_tip = t.arm().ToolPose().translation() - HandTipPoint(t.world());
  if (MaybeEnd unreachable = t.PlaceTcp(tip_start + tcp_from_tip, t.R_forward())) return Stop(*unreachable);
  tcp_from_tip = t.arm().ToolPose().translation() - HandTipPoint(t.world());

  HeadTask* task_context = &t;
  const std::string phase = std::string(kSideNames[c]) + (plane == 0 ? "_near" : "_far");
  return t.Servo(
      phase,
      [task_context, c, phase, centre]() -> Outcome<HeadMeasurement> {
        const HandTip tip = task_context->MeasureHandTip(c);
        if (!tip.found) return EpisodeEnd{"features_lost", phase + ": " + tip.detail};
        if (tip.touches_border) return EpisodeEnd{"features_lost", phase + ": the hand tip touches the image border"};
        HeadMeasurement m{tip.tip, centre, {}, {}, {}};
        m.points[c].push_back(tip.tip);
        m.goals[c].push_back(centre);
        return m;
      },
      [task_context] { return Eigen::Vector2d(HandTipPoint(task_context->world()).tail<2>()); },
      [task_context, c](const Eigen::VectorXd&) {
        return Eigen::MatrixXd(ProjectionJacobian(task_context->calibration().cameras[c].M,
                                                  HandTipPoint(task_context->world())).rightCols<2>());
      },
      [task_context, x, tcp_from_tip](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        const Eigen::Vector3d tip_target(x, Sv[0] + C[0], Sv[1] + C[1]);
        return task_context->Move(tip_target + tcp_from_tip, task_context->R_forward());
      },
      {},
      [task_context, c, plane, phase, estimate, then](int cycles) {
        task_context->Metric("cycles_" + phase, cycles);
        (plane == 0 ? estimate->p_near : estimate->p_far) = HandTipPoint(task_context->world());
        if (plane == 0) return ServoInPlane(*task_context, c, 1, estimate, then);
        estimate->direction = (estimate->p_far - estimate->p_near).normalized();
        return then(*estimate);
      });
}

// the worst of the cameras' estimates so far
struct WorstAxis {
  double angle_deg = 0, distance_mm = 0;
};

// Estimates the axis of camera c and of each one after it that the task names, then
// records the worst.
Next EstimateAxesFrom(HeadTask& t, int c, std::shared_ptr<WorstAxis> worst) {
  const std::string which = t.task().axis_camera;
  while (c < 2 && which != "both" && which != kSideNames[c]) ++c;
  if (c == 2) {
    t.Metric("axis_angle_deg", worst->angle_deg);
    t.Metric("axis_distance_mm", worst->distance_mm);
    return t.Succeed("the hand tip reached the image centre in every plane");
  }
  return EstimateOpticalAxis(t, c, [task_context = &t, c, worst](const AxisEstimate& e) {
    HeadTask& t = *task_context;
    const CameraModel truth = t.TrueCamera(c);
    const Eigen::Vector3d axis = truth.X_WC.linear().col(2);
    const Eigen::Vector3d centre = truth.X_WC.translation();
    const double angle = AngleBetweenLinesDeg(e.direction, axis);
    const double distance_mm = 1e3 * (centre - e.p_near).cross(e.direction).norm();
    // the axis M itself implies (its third row's normal), for comparison
    const Matrix34d& M = t.calibration().cameras[c].M;
    const double angle_from_M = AngleBetweenLinesDeg(M.block<1, 3>(2, 0).transpose(), axis);
    const std::string side = kSideNames[c];
    t.Metric("axis_angle_deg_" + side, angle);
    t.Metric("axis_distance_mm_" + side, distance_mm);
    t.Metric("axis_angle_from_M_deg_" + side, angle_from_M);
    worst->angle_deg = std::max(worst->angle_deg, angle);
    worst->distance_mm = std::max(worst->distance_mm, distance_mm);
    return EstimateAxesFrom(t, c + 1, worst);
  });
}

}  // namespace

Next EstimateOpticalAxis(HeadTask& t, int c, std::function<Next(const AxisEstimate&)> then) {
  return ServoInPlane(t, c, 0, std::make_shared<AxisEstimate>(), std::move(then));
}

Next RunOpticalAxis(HeadTask& t) {
  const HeadTaskConfig& task = t.task();
  // the hand as it will be servoed, over the slab between the two planes
  if (MaybeEnd failed = t.Calibrate(t.R_forward(),
                                    Eigen::Vector3d(0.5 * (task.axis_near_x_m + task.axis_far_x_m), 0, 0.40),
                                    Eigen::Vector3d(0.5 * (task.axis_near_x_m - task.axis_far_x_m) + 0.02, 0.12, 0.12))) {
    return Stop(*failed);
  }
  return EstimateAxesFrom(t, 0, std::make_shared<WorstAxis>());
}

std::vector<MetricSpec> AxisEstimationMetrics() {
  std::vector<MetricSpec> m;
  for (const char* side : kSideNames) {
    for (const char* plane : {"near", "far"}) {
      m.push_back(LowerIsBetter(std::string("cycles_") + side + "_" + plane, "cycles",
                                std::string("cycles of the ") + plane + " plane's servo (" + side + " camera)"));
    }
  }
  return m;
}

}  // namespace servobench::head_task

namespace servobench {
namespace {

std::vector<MetricSpec> OpticalAxisMetrics() {
  using head_task::Concat;
  using head_task::PerSide;
  std::vector<MetricSpec> m = {
      LowerIsBetter("axis_angle_deg", "deg", "worst camera's angle between estimated and true optical axis")
          .Gate(0.02, 0.3),
      LowerIsBetter("axis_distance_mm", "mm", "worst camera's distance of the true centre from the estimated axis")};
  m = Concat(m, PerSide(LowerIsBetter("axis_angle_deg", "deg", "angle between estimated and true optical axis")));
  m = Concat(m, PerSide(LowerIsBetter("axis_distance_mm", "mm", "distance of the true centre from the estimated axis")));
  m = Concat(m, PerSide(LowerIsBetter("axis_angle_from_M_deg", "deg", "angle of the axis M's third row implies")));
  return Concat(Concat(head_task::HeadCalibrationMetrics(), head_task::AxisEstimationMetrics()), m);
}

// the head's phases, and Pauli et al.'s Fig. 4: the tip's course in each plane, in the image
ScenarioEntry OpticalAxisEntry() {
  ScenarioEntry e = ScenarioEntryFor<head_task::HeadScenario<head_task::RunOpticalAxis>>(
      "optical_axis", "Pauli et al. §4: each head camera's optical axis from two servoed hand-tip points",
      OpticalAxisMetrics());
  e.figures.push_back("optical_axis");
  // the paper's result: how far the estimated axis is from the true one
  e.headline_metrics = {"task.axis_angle_deg", "task.axis_distance_mm"};
  return e;
}

[[maybe_unused]] const bool kRegistered = Scenarios().Register(OpticalAxisEntry());

}  // namespace

}  // namespace servobench
