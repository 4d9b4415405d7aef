// §5 of Pauli et al.: shape inspection. The grasped peg is carried onto a camera's
// estimated axis, approached and turned by servoing the finger width and tilt, its face
// segmented and described, and the nearest hole chosen.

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

// Carries the peg onto camera c's estimated axis, approaches and turns it by servoing the
// finger width and tilt, segments its face and picks the hole whose descriptor is nearest.
Outcome<std::string> InspectPeg(HeadTask& t, const PegInfo& peg, const AxisEstimate& axis, int c) {
  const HeadTaskConfig& task = t.task();
  World& world = t.world();
  // the axis as estimated: through p_near, towards the scene along direction
  const Eigen::Vector3d d = axis.direction;
  // where on it the camera is: M's centre projected onto the estimated line
  const Eigen::Vector3d camera_centre = CameraCentre(t.calibration().cameras[c].M);
  const Eigen::Vector3d origin = axis.p_near + d * d.dot(camera_centre - axis.p_near);
  double roll = task.inspection_start_roll_deg * M_PI / 180;
  double start = task.inspection_start_distance_m;
  if (t.task().start.sampled) {
    roll += 0.5 * roll * t.StartNoise();
    start += 0.05 * t.StartNoise();
  }
  // the peg's bottom centre on the axis: kGraspDepth in front of the TCP along the tool's z
  auto tcp_for = [&](double distance, const Eigen::Matrix3d& R) {
    return Eigen::Vector3d(origin + distance * d - kGraspDepth * R.col(2));
  };
  Eigen::Matrix3d R = FacingCamera(d, roll);
  if (MaybeEnd unreachable = t.PlaceTcp(tcp_for(start, R), R)) return *unreachable;
  GraspPeg(t, peg);
  world.Step(25);

  // approach along the axis: finger width (px) against distance, J = 1 px per mm
  const double width_goal = task.inspection_finger_width * t.width();
  double distance = start;
  HandTip last_tip;   // the turn's last: the tilt it left
  const Outcome<int> approach = t.Servo(
      "inspect_approach",
      [&]() -> Outcome<HeadMeasurement> {
        const Outcome<HandTip> measured = FoundHandTip(t, c, "inspect_approach");
        if (!measured.ok()) return measured.end();
        const HandTip& tip = measured.value();
        HeadMeasurement m{Eigen::VectorXd::Constant(1, tip.width_px), Eigen::VectorXd::Constant(1, width_goal), {}, {}, {}};
        m.points[c] = {tip.markers[0], tip.markers[1]};
        return m;
      },
      [&] { return Eigen::VectorXd::Constant(1, distance); },
      [&](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, -1000.0); },   // nearer: wider
      [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the commanded pose, not the measured one: holding whatever the arm reached would
        // let its tracking errors add up (they turned the hand 6° off the axis)
        distance = Sv[0] + C[0];
        return t.Move(tcp_for(distance, R), R);
      });
  if (!approach.ok()) return approach.end();
  t.Metric("cycles_inspect_approach", approach.value());
  // turn about the axis until the line between the finger tips is level: J = 1 deg per deg
  double turned = 0;
  const Outcome<int> turn = t.Servo(
      "inspect_turn",
      [&]() -> Outcome<HeadMeasurement> {
        const Outcome<HandTip> measured = FoundHandTip(t, c, "inspect_turn");
        if (!measured.ok()) return measured.end();
        const HandTip& tip = last_tip = measured.value();
        HeadMeasurement m{Eigen::VectorXd::Constant(1, tip.tilt_rad * 180 / M_PI), Eigen::VectorXd::Zero(1), {}, {},
                          {FeatureUnit::kDegree}};
        m.points[c] = {tip.markers[0], tip.markers[1]};
        return m;
      },
      [&] { return Eigen::VectorXd::Constant(1, turned); },
      [&](const Eigen::VectorXd&) { return Eigen::MatrixXd::Constant(1, 1, 180 / M_PI); },
      [&](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the image's tilt (v down) grows with a turn about the axis into the scene (+d)
        turned = Sv[0] + C[0];
        R = FacingCamera(d, roll + turned);
        return t.Move(tcp_for(distance, R), R);
      },
      {true});
  if (!turn.ok()) return turn.end();
  t.Metric("cycles_inspect_turn", turn.value());
  t.Metric("inspection_distance_m", distance);
  JudgeInspectionPose(t, peg, d, c);
  t.Metric("inspection_tilt_deg", last_tip.tilt_rad * 180 / M_PI);

  return ChooseHole(t, peg, c);
}

// The whole inspection phase: calibrate for the hand facing the head, estimate the axis
// of the inspecting camera (§4), inspect (§5).
Outcome<std::string> RunInspection(HeadTask& t) {
  const HeadTaskConfig& task = t.task();
  if (MaybeEnd failed = t.Calibrate(t.R_forward(),
                                    Eigen::Vector3d(0.5 * (task.axis_near_x_m + task.axis_far_x_m), 0, 0.40),
                                    Eigen::Vector3d(0.5 * (task.axis_near_x_m - task.axis_far_x_m) + 0.02, 0.12, 0.12))) {
    return *failed;
  }
  const int c = task.inspection_camera == "left" ? 0 : 1;
  const Outcome<AxisEstimate> axis = EstimateOpticalAxis(t, c);
  if (!axis.ok()) return axis.end();
  const CameraModel truth = t.TrueCamera(c);
  t.Metric("axis_angle_deg", AngleBetweenLinesDeg(axis->direction, truth.X_WC.linear().col(2)));
  return InspectPeg(t, FindPeg(task.peg), axis.value(), c);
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

Outcome<std::string> InspectionTask(head_task::HeadTask& t) {
  using namespace head_task;
  const Outcome<std::string> chosen = RunInspection(t);
  if (!chosen.ok()) return chosen;
  const std::string right = FindPeg(t.task().peg).hole;
  if (chosen.value() != right) {
    return EpisodeEnd{"wrong_hole", "inspection chose the " + chosen.value() + " hole for the " + t.task().peg +
                                        " (its hole: " + right + ")"};
  }
  return "inspection chose the " + chosen.value() + " hole";
}

[[maybe_unused]] const bool kRegistered = Scenarios().Register(ScenarioEntryFor<head_task::HeadScenario<InspectionTask>>(
    "inspection", "Pauli et al. §5: the grasped peg's face described and matched to a hole",
    head_task::Concat(head_task::HeadCalibrationMetrics(), head_task::InspectionMetrics())));

}  // namespace

}  // namespace servobench
