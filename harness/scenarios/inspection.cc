// §5 of Pauli et al.: shape inspection. The grasped peg is carried onto a camera's
// estimated axis, approached and turned by servoing the finger width and tilt, its face
// segmented and described, and the nearest hole chosen.

#include <memory>

#include <opencv2/imgproc.hpp>

#include "harness/scenarios/head_task.h"
#include "perception/hand_tip.h"
#include "perception/segmentation.h"
#include "perception/shape_ar.h"

namespace servobench::head_task {

// ---------------------------------------------------------------------------------------
// §5: shape inspection

// The hand pointing along -axis (at the camera), fingers opening horizontally, turned
// about the axis by roll.
Eigen::Matrix3d FacingCamera(const Eigen::Vector3d& axis, double roll_rad) {
  const Eigen::Vector3d z = -axis.normalized();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(z).normalized();
  Eigen::Matrix3d R;
  R << y.cross(z), y, z;
  return Eigen::AngleAxisd(roll_rad, axis.normalized()).toRotationMatrix() * R;
}

// Every hole of the board seen by camera c (hand parked), described in the board's plane:
// its outline mapped through the plane's homography from M (z of the board from the holes'
// centroids triangulated in both views), so the description sees the hole's true shape
// rather than its foreshortened image.
Outcome<std::vector<ArShapeDescriptor>> DescribeHoles(HeadTask& t, int c) {
  const Outcome<BoardImages> board_seen = SeeBoard(t);
  if (!board_seen.ok()) return board_seen.end();
  const BoardImages& seen = board_seen.value();
  const BoardView* boards = seen.board;
  const Matrix34d& M0 = t.calibration().cameras[0].M;
  const Matrix34d& M1 = t.calibration().cameras[1].M;
  double z = 0;
  for (size_t i = 0; i < HoleNames().size(); ++i) {
    z += TriangulateWithMatrices(M0, M1, boards[0].holes[i].centroid, boards[1].holes[i].centroid).z();
  }
  z /= HoleNames().size();
  const Matrix34d& M = t.calibration().cameras[c].M;
  Eigen::Matrix3d H;   // plane (X, Y) at height z → pixels
  H << M.col(0), M.col(1), z * M.col(2) + M.col(3);
  const Eigen::Matrix3d H_inv = H.inverse();
  std::vector<ArShapeDescriptor> descriptors;
  for (const BoardHole& hole : boards[c].holes) {
    std::vector<cv::Point> plane;   // in 0.1 mm
    for (const cv::Point& p : hole.contour) {
      const Eigen::Vector3d X = H_inv * Eigen::Vector3d(p.x, p.y, 1);
      plane.emplace_back(static_cast<int>(std::lround(1e4 * X.x() / X.z())),
                         static_cast<int>(std::lround(1e4 * X.y() / X.z())));
    }
    descriptors.push_back(DescribeContour(plane));
  }
  return descriptors;
}

// The face of the peg in hand seen by camera c (from three images: object in hand; the
// hand alone at the same pose, the finger template; the background), described and
// matched to the board's holes; the nearest hole is chosen.
Outcome<std::string> ChooseHole(HeadTask& t, const PegInfo& peg, int c) {
  World& world = t.world();
  // the hand alone is recorded in a phase of its own: here, by taking the peg out of the hand

  const cv::Mat object = t.Render(c).clone();
  const int body = world.BodyId(peg.body);
  world.Release(world.EqualityId(peg.weld));
  Eigen::Isometry3d X_away = Eigen::Isometry3d::Identity();
  X_away.translation() = Eigen::Vector3d(-0.5, -0.8, 0.03);   // on the floor behind the arm, out of view
  world.SetFreeBodyPose(body, X_away);
  const cv::Mat hand = t.Render(c).clone();
  if (MaybeEnd unreachable = ParkHand(t)) return *unreachable;
  const cv::Mat background = t.Render(c).clone();

  const HeldObject held = SegmentHeldObject(object, hand, background);
  if (held.template_offset) t.Metric("template_offset_px", std::hypot(held.template_offset->x, held.template_offset->y));
  const cv::Mat& region = held.region;
  if (cv::countNonZero(region) < 50) return EpisodeEnd{"features_lost", "inspection: no object left after removing the hand"};
  const ArShapeDescriptor face = DescribeRegion(region);
  t.Metric("face_area_px", cv::countNonZero(region));

  const Outcome<std::vector<ArShapeDescriptor>> described = DescribeHoles(t, c);
  if (!described.ok()) return described.end();
  const std::vector<ArShapeDescriptor>& holes = described.value();
  std::string chosen;
  double best = 1e18;
  for (size_t i = 0; i < holes.size(); ++i) {
    const double distance_i = ShapeDistance(face, holes[i]);
    t.Metric("shape_distance_" + HoleNames()[i], distance_i);
    if (distance_i < best) {
      best = distance_i;
      chosen = HoleNames()[i];
    }
  }
  t.Label("chosen_hole", chosen);
  t.Label("true_hole", peg.hole);
  t.Metric("chose_right_hole", chosen == peg.hole ? 1 : 0);
  return chosen;
}

// How squarely camera c sees the peg's face against the truth: the peg's axis against the
// hand's, the hand's against the estimated axis d, the face's against the true optical axis.
void JudgeInspectionPose(HeadTask& t, const PegInfo& peg, const Eigen::Vector3d& d, int c) {
  World& world = t.world();
  const Eigen::Vector3d peg_axis = world.BodyPose(world.BodyId(peg.body)).linear().col(2);
  const Eigen::Vector3d hand_axis = t.arm().ToolPose().linear().col(2);
  t.Metric("peg_in_hand_tilt_deg", AngleBetweenLinesDeg(peg_axis, hand_axis));
  t.Metric("hand_axis_deg", AngleBetweenLinesDeg(hand_axis, d));
  t.Metric("face_tilt_deg", AngleBetweenLinesDeg(peg_axis, t.TrueCamera(c).X_WC.linear().col(2)));
}

// The hand tip in camera c, or the end of the episode when it is not found.
Outcome<HandTip> FoundHandTip(HeadTask& t, int c, const std::string& phase) {
  const HandTip tip = t.MeasureHandTip(c);
  if (!tip.found) return EpisodeEnd{"features_lost", phase + ": " + tip.detail};
  return tip;
}

// An inspection's state across its two servos: the estimated axis and where on it the
// peg is, how far it has been turned.
struct Inspection {
  HeadTask* t = nullptr;
  const PegInfo* peg = nullptr;
  int c = 0;
  Eigen::Vector3d d, origin;   // the axis as estimated: through origin, towards the scene along d
  double roll = 0, distance = 0, turned = 0;
  Eigen::Matrix3d R;
  double width_goal = 0;
  HandTip last_tip;            // the turn's last: the tilt it left
  std::function<Next(const std::string& hole)> then;

  // the peg's bottom centre on the axis: kGraspDepth in front of the TCP along the tool's z
  Eigen::Vector3d TcpFor(double at, const Eigen::Matrix3d& R_WE) const {
    return Eigen::Vector3d(origin + at * d - kGraspDepth * R_WE.col(2));
  }
};

// turn about the axis until the line between the finger tips is level: J = 1 deg per deg
Next TurnPeg(std::shared_ptr<Inspection> s) {
  return s->t->Servo(
      "inspect_turn",
      [s]() -> Outcome<HeadMeasurement> {
        const Outcome<HandTip> measured = FoundHandTip(*s->t, s->c, "inspect_turn");
        if (!measured.ok()) return measured.end();
        const HandTip& tip = s->last_tip = measured.value();
        HeadMeasurement m{Eigen::VectorXd::Constant(1, tip.tilt_rad * 180 / M_PI), Eigen::VectorXd::Zero(1), {}, {},
                          {FeatureUnit::kDegree}};
        m.points[s->c] = {tip.markers[0], tip.markers[1]};
        return m;
      },
      [s] { return Eigen::VectorXd::Constant(1, s->turned); },
      [](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, 180 / M_PI); },
      [s](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the image's tilt (v down) grows with a turn about the axis into the scene (+d)
        s->turned = Sv[0] + C[0];
        s->R = FacingCamera(s->d, s->roll + s->turned);
        return s->t->Move(s->TcpFor(s->distance, s->R), s->R);
      },
      {true},
      [s](int cycles) {
        s->t->Metric("cycles_inspect_turn", cycles);
        const Outcome<std::string> chosen = ChooseHole(*s->t, *s->peg, s->c);
        if (!chosen.ok()) return Stop(chosen.end());
        return s->then(chosen.value());
      },
      // how squarely the camera sees the face, however the turn ended
      [s] {
        HeadTask& t = *s->t;
        t.Metric("inspection_distance_m", s->distance);
        JudgeInspectionPose(t, *s->peg, s->d, s->c);
        if (s->last_tip.found) t.Metric("inspection_tilt_deg", s->last_tip.tilt_rad * 180 / M_PI);
      });
}

// Carries the peg onto camera c's estimated axis, approaches and turns it by servoing the
// finger width and tilt, segments its face and picks the hole whose descriptor is nearest.
Next InspectPeg(HeadTask& t, const PegInfo& peg, const AxisEstimate& axis, int c,
                std::function<Next(const std::string& hole)> then) {
  const HeadTaskConfig& task = t.task();
  World& world = t.world();
  auto s = std::make_shared<Inspection>();
  s->t = &t;
  s->peg = &peg;
  s->c = c;
  s->then = std::move(then);
  s->d = axis.direction;
  // where on it the camera is: M's centre projected onto the estimated line
  const Eigen::Vector3d camera_centre = CameraCentre(t.calibration().cameras[c].M);
  s->origin = axis.p_near + s->d * s->d.dot(camera_centre - axis.p_near);
  s->roll = task.inspection_start_roll_deg * M_PI / 180;
  double start = task.inspection_start_distance_m;
  if (t.task().start.sampled) {
    s->roll += 0.5 * s->roll * t.StartNoise();
    start += 0.05 * t.StartNoise();
  }
  s->R = FacingCamera(s->d, s->roll);
  if (MaybeEnd unreachable = t.PlaceTcp(s->TcpFor(start, s->R), s->R)) return Stop(*unreachable);
  GraspPeg(t, peg);
  world.Step(25);

  // approach along the axis: finger width (px) against distance, J = 1 px per mm
  s->width_goal = task.inspection_finger_width * t.width();
  s->distance = start;
  return t.Servo(
      "inspect_approach",
      [s]() -> Outcome<HeadMeasurement> {
        const Outcome<HandTip> measured = FoundHandTip(*s->t, s->c, "inspect_approach");
        if (!measured.ok()) return measured.end();
        const HandTip& tip = measured.value();
        HeadMeasurement m{Eigen::VectorXd::Constant(1, tip.width_px), Eigen::VectorXd::Constant(1, s->width_goal),
                          {}, {}, {}};
        m.points[s->c] = {tip.markers[0], tip.markers[1]};
        return m;
      },
      [s] { return Eigen::VectorXd::Constant(1, s->distance); },
      [](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, -1000.0); },   // nearer: wider
      [s](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the commanded pose, not the measured one: holding whatever the arm reached would
        // let its tracking errors add up (they turned the hand 6° off the axis)
        s->distance = Sv[0] + C[0];
        return s->t->Move(s->TcpFor(s->distance, s->R), s->R);
      },
      {},
      [s](int cycles) {
        s->t->Metric("cycles_inspect_approach", cycles);
        return TurnPeg(s);
      });
}

// The whole inspection phase: calibrate for the hand facing the head, estimate the axis
// of the inspecting camera (§4), inspect (§5).
Next RunInspection(HeadTask& t, std::function<Next(const std::string& hole)> then) {
  const HeadTaskConfig& task = t.task();
  if (MaybeEnd failed = t.Calibrate(t.R_forward(),
                                    Eigen::Vector3d(0.5 * (task.axis_near_x_m + task.axis_far_x_m), 0, 0.40),
                                    Eigen::Vector3d(0.5 * (task.axis_near_x_m - task.axis_far_x_m) + 0.02, 0.12, 0.12))) {
    return Stop(*failed);
  }
  const int c = task.inspection_camera == "left" ? 0 : 1;
  return EstimateOpticalAxis(t, c, [task_context = &t, c, then = std::move(then)](const AxisEstimate& axis) {
    HeadTask& t = *task_context;
    const CameraModel truth = t.TrueCamera(c);
    t.Metric("axis_angle_deg", AngleBetweenLinesDeg(axis.direction, truth.X_WC.linear().col(2)));
    return InspectPeg(t, FindPeg(t.task().peg), axis, c, then);
  });
}

std::vector<MetricSpec> InspectionMetrics() {
  std::vector<MetricSpec> m = {
      LowerIsBetter("axis_angle_deg", "deg", "angle between the estimated and the true optical axis").Gate(0.02, 0.3),
      LowerIsBetter("cycles_inspect_approach", "cycles", "cycles of the approach along the axis"),
      LowerIsBetter("cycles_inspect_turn", "cycles", "cycles of the turn that levels the finger tips"),
      Measured("inspection_distance_m", "m", "where on the axis the approach stopped"),
      LowerIsBetter("inspection_tilt_deg", "deg", "the finger tips' tilt in the image at the end of the turn"),
      LowerIsBetter("peg_in_hand_tilt_deg", "deg", "angle between the peg's axis and the hand's"),
      LowerIsBetter("hand_axis_deg", "deg", "angle between the hand's axis and the estimated optical axis"),
      LowerIsBetter("face_tilt_deg", "deg", "angle between the peg's face normal and the true optical axis"),
      LowerIsBetter("template_offset_px", "px", "shift of the hand's template found by cross-correlation"),
      Measured("face_area_px", "px", "area of the segmented face"),
      HigherIsBetter("chose_right_hole", "1", "1 when the nearest descriptor is the peg's hole").Gate(0, 0)};
  for (const std::string& hole : HoleNames()) {
    m.push_back(Measured("shape_distance_" + hole, "1", "descriptor distance of the face to the " + hole + " hole"));
  }
  return Concat(m, AxisEstimationMetrics());
}

}  // namespace servobench::head_task

namespace servobench {
namespace {

Next InspectionTask(head_task::HeadTask& t) {
  using namespace head_task;
  return RunInspection(t, [task_context = &t](const std::string& chosen) {
    const std::string right = FindPeg(task_context->task().peg).hole;
    if (chosen != right) {
      return Stop({"wrong_hole", "inspection chose the " + chosen + " hole for the " + task_context->task().peg +
                                     " (its hole: " + right + ")"});
    }
    return task_context->Succeed("inspection chose the " + chosen + " hole");
  });
}

ScenarioEntry InspectionEntry() {
  ScenarioEntry e = ScenarioEntryFor<head_task::HeadScenario<InspectionTask>>(
      "inspection", "Pauli et al. §5: the grasped peg's face described and matched to a hole",
      head_task::Concat(head_task::HeadCalibrationMetrics(), head_task::InspectionMetrics()));
  // the paper's result: the right hole chosen, from a face seen square on
  e.headline_metrics = {"task.chose_right_hole", "task.inspection_tilt_deg", "task.axis_angle_deg"};
  return e;
}

[[maybe_unused]] const bool kRegistered = Scenarios().Register(InspectionEntry());

}  // namespace

}  // namespace servobench
