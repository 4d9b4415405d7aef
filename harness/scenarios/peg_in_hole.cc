// §6 and §7 of Pauli et al.: the pegs and their grasp, the board and its holes seen by
// the head, the cylinder's and the cuboid's alignment over their holes, and insertion.

#include <optional>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "harness/scenarios/head_task.h"
#include "perception/half_ellipse.h"
#include "perception/lines.h"
#include "perception/segmentation.h"

namespace servobench::head_task {

// ---------------------------------------------------------------------------------------
// Pegs, grasps and the board

const PegInfo& FindPeg(const std::string& name) {
  // green: RGB (0.2, 0.7, 0.3) has H = 66; yellow (0.85, 0.75, 0.2) has H = 26
  static const PegInfo kCylinder{"cylinder", "peg_cylinder", "grasp_peg_cylinder",
                                 {55, 78, 100, 255, 40, 255}, 0.015, 0.03, "circle"};
  static const PegInfo kCuboid{"cuboid", "peg_cuboid", "grasp_peg_cuboid",
                               {18, 34, 100, 255, 40, 255}, 0.015, 0.03, "rectangle"};
  if (name == "cylinder") return kCylinder;
  if (name == "cuboid") return kCuboid;
  throw ConfigError("unknown peg '" + name + "'");
}

// the board's holes from left to right in the head's images (the board's layout)
const std::vector<std::string>& HoleNames() {
  static const std::vector<std::string> kNames = {"circle", "square", "rectangle", "cross"};
  return kNames;
}


// Puts the peg between the fingers, its bottom kGraspDepth below the TCP and its axis
// along the tool's z, closes the fingers on it and switches its grasp weld on. The grasp
// itself (reaching, closing) is not simulated: the episodes start with the peg in hand.
void GraspPeg(HeadTask& t, const PegInfo& peg, double yaw_in_hand_rad) {
  World& world = t.world();
  const Eigen::Isometry3d X_WE = t.arm().ToolPose();
  // the peg upright when the tool points down, turned about its axis by yaw_in_hand
  Eigen::Isometry3d X_EP = Eigen::Isometry3d::Identity();
  X_EP.linear() = Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal()) *
                  Eigen::AngleAxisd(yaw_in_hand_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_EP.translation() = Eigen::Vector3d(0, 0, kGraspDepth - peg.half_length);
  const int body = world.BodyId(peg.body);
  world.SetFreeBodyPose(body, X_WE * X_EP);
  // fingers 0.5 mm off the peg's faces: the weld holds it, the fingers frame it
  const double finger = peg.grasp_half_width + 0.0005 - 0.03;
  world.SetJointPositions({"gripper_finger", "gripper_finger_mirror"}, Eigen::Vector2d(finger, finger));
  world.SetControl("gripper_finger", finger);
  // the weld keeps the relative pose the peg has now in the palm
  const Eigen::Isometry3d X_WPalm = world.BodyPose(world.BodyId("gripper_palm"));
  world.Weld(world.EqualityId(peg.weld), X_WPalm.inverse() * world.BodyPose(body));
}

// the hand where the head sees neither it nor its shadow on the board: behind the arm's
// base, to the side
MaybeEnd ParkHand(HeadTask& t) { return t.PlaceTcp(Eigen::Vector3d(0.25, -0.45, 0.45), t.R_down()); }

// The region of the peg's paint (of 30 px or more) whose centre lies nearest to where M
// says the peg's bottom is.
cv::Mat PegMask(const cv::Mat& paint, const PegInfo& peg, const Eigen::Vector2d& expected, std::string* detail) {
  cv::Mat mask = NearestRegion(paint, expected, 30);
  if (mask.empty()) *detail = "no region of the " + peg.name + "'s colour";
  return mask;
}

// Where the grasp holds the peg: the corners of a box around it, from its bottom
// kGraspDepth below the TCP up to its top (the tool points down), wide enough for the
// cuboid turned any way about the vertical.
std::vector<Eigen::Vector3d> PegBox(HeadTask& t, const PegInfo& peg) {
  const Eigen::Vector3d bottom = t.arm().ToolPose().translation() - Eigen::Vector3d(0, 0, kGraspDepth);
  const double r = std::sqrt(2.0) * peg.grasp_half_width;
  std::vector<Eigen::Vector3d> corners;
  for (double z : {0.0, 2 * peg.half_length}) {
    for (double x : {-r, r}) {
      for (double y : {-r, r}) corners.push_back(bottom + Eigen::Vector3d(x, y, z));
    }
  }
  return corners;
}

// Camera c's peg region and its measurement, in the window around the peg: measure(mask,
// view) returns the result in the view's (window) pixels. Trusted where the window cuts no
// region of the paint (any of them might have been the whole image's choice) and the chosen
// one lies guard_px from its edges (how far the measurement looks around the region).
template <typename Result, typename Measure>
std::optional<Result> MeasurePegRegion(HeadTask& t, int c, const PegInfo& peg, const Matrix34d& M, int guard_px,
                        std::string* detail, Measure measure) {
  constexpr double kMarginPx = 24;   // the calibration's error and the peg's settling in the grasp
  const Eigen::Vector3d bottom = t.arm().ToolPose().translation() - Eigen::Vector3d(0, 0, kGraspDepth);
  const cv::Size image(t.width(), t.height());
  return t.MeasureAround(c, PegBox(t, peg), kMarginPx, [&](const HeadView& view, bool* trusted) {
    const cv::Mat paint = SegmentColor(view.bgr, peg.colour);
    const cv::Mat mask = PegMask(paint, peg, ProjectWithMatrix(M, bottom) - view.origin(), detail);
    *trusted = !mask.empty() && !view.MayCut(cv::boundingRect(mask), guard_px, image) &&
               !view.MayCut(cv::boundingRect(paint), 0, image);
    if (mask.empty()) return std::optional<Result>();
    return std::optional<Result>(Translated(measure(mask, view), view.origin()));
  });
}

namespace {
constexpr double kBoardClearanceMm = 2;   // make_board.py: circle r 17 mm for d 30, rectangle 24 x 34 for 20 x 30

std::string CircleWall(int k) {
  char name[32];
  std::snprintf(name, sizeof(name), "hole_circle_%02d", k);
  return name;
}
}  // namespace

// The largest normal force between the peg and anything but the gripper, now (N).
double PegContactForce(const World& world, const PegInfo& peg) {
  return world.ContactForceOn(world.BodyId(peg.body), world.BodyId("gripper_palm"));
}

// the hand's turn about the vertical, from its pose (the tool points down)
double HandYaw(const Eigen::Matrix3d& R_WE, const Eigen::Matrix3d& R_down) {
  return RotationLog(R_WE * R_down.transpose()).z();
}

Eigen::Matrix3d RotZ(double rad) { return Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

// The insertion as a phase of the loop, traced and timed like the servos: no law, a
// scripted descent of 2 mm a cycle (manipulator frame) observed through the peg's contact
// force, until its bottom is insert_depth (and a little more: the fit is loose) below
// the board's top face or a force above 40 N stops the hand (a peg that sits on the
// board's surface, or wedges in its hole: the servos push, it stays).
class InsertPhase : public ServoPhase {
 public:
  static constexpr double kStepM = 0.002, kStopForceN = 40;

  InsertPhase(HeadTask& t, const PegInfo& peg)
      : ServoPhase("insert"),
        t_(t),
        peg_(peg),
        start_(t.arm().ToolPose().translation()),
        // as aligned: the turn about the vertical kept, fingers straight down
        R_hold_(RotZ(HandYaw(t.arm().ToolPose().linear(), t.R_down())) * t.R_down()),
        travel_(t.task().insert_depth_m + 0.004) {}

  Outcome<Measurement> Observe() override {
    force_ = PegContactForce(t_.world(), peg_);
    peak_force_ = std::max(peak_force_, force_);
    Measurement m;
    m.features = Eigen::Vector2d(1e3 * depth_, force_);        // mm, N
    m.error = Eigen::Vector2d(1e3 * (depth_ - travel_), 0);   // still to go
    m.units = {FeatureUnit::kOther, FeatureUnit::kOther};
    return m;
  }
  LawStep Control(const Measurement&) override {
    LawStep step;
    step.has_law = false;
    stopped_ = force_ > kStopForceN;
    step.at_goal = stopped_ || depth_ >= travel_;
    step.error = Eigen::VectorXd::Constant(1, depth_ - travel_);
    step.error_norm = travel_ - depth_;
    step.tcp_step = Eigen::Vector3d(0, 0, -kStepM);
    return step;
  }
  ArmCommand Apply(const LawStep& step) override {
    depth_ = std::min(travel_, depth_ - step.tcp_step.z());
    ++moves_;
    return t_.Move(start_ - Eigen::Vector3d(0, 0, depth_), R_hold_);
  }
  double divergence_floor() const override { return travel_; }   // the depth to go only shrinks
  int goal_cycles(const LoopConfig&) const override { return 1; }
  bool asks_law() const override { return false; }   // scripted: no law, and nothing for an environment to say

  int moves() const { return moves_; }
  double peak_force() const { return peak_force_; }
  bool stopped() const { return stopped_; }

 private:
  HeadTask& t_;
  const PegInfo& peg_;
  const Eigen::Vector3d start_;
  const Eigen::Matrix3d R_hold_;
  const double travel_;
  double depth_ = 0, force_ = 0, peak_force_ = 0;
  bool stopped_ = false;
  int moves_ = 0;
};

// The insertion's result against the scene's truth: depth, misalignment, the hole the
// peg is in; insertion_failed unless it is deep enough in its own hole.
// What the insertion phase ran into, kept as it ends (its judge): the phase goes before
// its continuation runs.
struct InsertionResult {
  int moves = 0;
  double peak_force = 0;
  bool stopped = false;
};

Next JudgeInsertion(HeadTask& t, const PegInfo& peg, const std::string& hole, double board_top, int bottom_site,
                    const InsertionResult& insert) {
  const HeadTaskConfig& task = t.task();
  World& world = t.world();
  const double peak_force = insert.peak_force;
  const bool stopped = insert.stopped;
  t.Metric("cycles_insert", insert.moves);
  t.Metric("insert_peak_force_n", peak_force);
  const Eigen::Vector3d bottom = world.SitePose(bottom_site).translation();
  const Eigen::Isometry3d X_WPeg = world.BodyPose(world.BodyId(peg.body));
  // which hole the peg is in: the nearest hole centre
  std::string nearest;
  double nearest_distance = 1e9;
  for (const std::string& h : HoleNames()) {
    const double d = (world.SitePose(world.SiteId("hole_" + h)).translation() - bottom).head<2>().norm();
    if (d < nearest_distance) {
      nearest_distance = d;
      nearest = h;
    }
  }
  const Eigen::Vector3d hole_centre = world.SitePose(world.SiteId("hole_" + hole)).translation();
  const double depth_reached = board_top - bottom.z();
  const double lateral_mm = 1e3 * (X_WPeg.translation() - hole_centre).head<2>().norm();
  const double tilt_deg = std::acos(std::min(1.0, X_WPeg.linear().col(2).z())) * 180 / M_PI;
  t.Metric("insert_depth_mm", 1e3 * depth_reached);
  t.Metric("lateral_misalignment_mm", lateral_mm);
  t.Metric("angular_misalignment_deg", tilt_deg);
  // the turn about the vertical against the board's axes, modulo the shape's symmetry
  const Eigen::Vector3d x_axis = X_WPeg.linear().col(0);
  double yaw_deg = std::atan2(x_axis.y(), x_axis.x()) * 180 / M_PI;
  const double period = peg.name == "cuboid" ? 180 : 360;
  yaw_deg = std::remainder(yaw_deg, period);
  if (peg.name == "cuboid") t.Metric("yaw_misalignment_deg", std::abs(yaw_deg));
  t.Label("peg_in_hole", nearest_distance < 0.02 ? nearest : "none");
  const bool deep = depth_reached >= task.insert_depth_m - 0.001;
  t.Metric("inserted", deep && nearest == hole ? 1 : 0);
  // jammed: stopped by the walls with the peg's bottom already inside a hole (a peg
  // stopped on the board's surface is not in any hole)
  const bool jammed = stopped && !deep && depth_reached > 0.001;
  t.Metric("jammed", jammed ? 1 : 0);
  if (!(deep && nearest == hole)) {
    char detail[240];
    std::snprintf(detail, sizeof(detail),
                  "the peg's bottom is %.1f mm below the board's top (%.1f needed)%s, %.1f mm off the "
                  "%s hole's centre; peak contact force %.1f N",
                  1e3 * depth_reached, 1e3 * task.insert_depth_m, jammed ? ", jammed" : "", lateral_mm, hole.c_str(),
                  peak_force);
    return Stop({"insertion_failed", detail});
  }
  return t.Succeed("the peg is in its hole");
}

// Inserts the aligned peg (InsertPhase), then judges the result against the scene's truth.
Next Insert(HeadTask& t, const PegInfo& peg, const std::string& hole) {
  World& world = t.world();
  const double board_top = world.SitePose(world.SiteId("hole_" + hole)).translation().z();
  const int bottom_site = world.SiteId(peg.body + "_bottom");
  auto phase = std::make_unique<InsertPhase>(t, peg);
  const InsertPhase* inserting = phase.get();   // alive until its judge has run
  auto result = std::make_shared<InsertionResult>();
  return Then(
      std::move(phase),
      [task_context = &t, peg = &peg, hole, board_top, bottom_site, result](int) {
        return JudgeInsertion(*task_context, *peg, hole, board_top, bottom_site, *result);
      },
      [result, inserting] {
        *result = {inserting->moves(), inserting->peak_force(), inserting->stopped()};
      });
}

// ---------------------------------------------------------------------------------------
// §6: inserting the cylinder

Outcome<BoardImages> SeeBoard(HeadTask& t) {
  if (MaybeEnd unreachable = ParkHand(t)) return *unreachable;

  BoardImages b;
  for (int c = 0; c < 2; ++c) {
    b.view[c] = t.Render(c);
    b.board[c] = FindBoard(b.view[c]);
    const std::string side = kSideNames[c];
    if (!b.board[c].found) return EpisodeEnd{"features_lost", side + " camera: " + b.board[c].detail};
    if (b.board[c].holes.size() != HoleNames().size()) {
      return EpisodeEnd{"features_lost", side + " camera sees " + std::to_string(b.board[c].holes.size()) +
                                              " holes in the board, " +
                                              std::to_string(HoleNames().size()) + " expected"};
    }
  }
  return b;
}

int HoleIndex(const std::string& hole) {
  return static_cast<int>(std::find(HoleNames().begin(), HoleNames().end(), hole) - HoleNames().begin());
}

struct HoleGoal {
  int index = -1;                       // in the board's holes, left to right
  Eigen::Vector2d normal[2];            // downward normal of each image's bottom boundary
  LowerHalfEllipse rim[2];              // the hole rim's lower half ellipse per image
  Ellipse outline[2];                   // the whole rim, fitted to the hole's full outline
};

// Locates the board and the hole in a clean stereo pair (the hand parked away).
Outcome<HoleGoal> MeasureHole(HeadTask& t, const std::string& hole) {
  HoleGoal goal;
  goal.index = HoleIndex(hole);
  const Outcome<BoardImages> board_seen = SeeBoard(t);
  if (!board_seen.ok()) return board_seen.end();
  const BoardImages& seen = board_seen.value();
  for (int c = 0; c < 2; ++c) {
    const cv::Mat& view = seen.view[c];
    const BoardView& board = seen.board[c];
    const std::string side = kSideNames[c];
    goal.normal[c] = DownwardNormal(board.bottom_direction);
    goal.rim[c] = MeasureLowerHalfEllipse(HoleMask(board, goal.index),
                                          GrayImage(view), goal.normal[c]);
    if (!goal.rim[c].found) {
      return EpisodeEnd{"features_lost", side + " camera, " + hole + " hole rim: " + goal.rim[c].detail};
    }
    // with no peg in front, the hole's whole outline is its rim: a half ellipse leaves the
    // centre uncertain (its other half is free), the whole one does not
    std::vector<Eigen::Vector2d> outline;
    for (const cv::Point& p : board.holes[goal.index].contour) outline.emplace_back(p.x, p.y);
    const HalfEllipseFit full = FitHalfEllipse(outline);
    if (!full.found) return EpisodeEnd{"features_lost", side + " camera, " + hole + " hole outline: " + full.detail};
    goal.outline[c] = full.ellipse;
    t.Metric("hole_tangent_u_" + side, goal.rim[c].tangent.x());
    t.Metric("hole_tangent_v_" + side, goal.rim[c].tangent.y());
  }
  return goal;
}

// The point the peg's tangent point must reach for a peg centred in the hole: the rim's
// tangent point pulled towards the rim's centre by the ratio of the peg's radius to the
// hole's (as seen: the scale of the peg's ellipse, fitted as the rim's scaled). With no
// clearance it is the rim's tangent point itself, the paper's Q*; with 2 mm a side that
// Q* would press the peg against the hole's near wall.
Eigen::Vector2d CentredGoal(const HoleGoal& goal, int c, const LowerHalfEllipse& peg) {
  const double ratio = std::max(0.5, std::min(1.0, peg.ellipse.a / goal.outline[c].a));
  return goal.outline[c].centre + ratio * (goal.rim[c].tangent - goal.outline[c].centre);
}

// The truth after alignment, for the record: how far the peg's bottom is from the hole's
// axis and above the board, and how far perception was from the projections of the true
// circles (the peg's bottom edge now, and where its tangent point would be if the peg stood
// centred on the hole: the goal the servo was after).
void JudgeAlignment(HeadTask& t, const PegInfo& peg, const std::string& hole, const HoleGoal& goal,
                    const LowerHalfEllipse measured[2]) {
  World& world = t.world();
  const Eigen::Vector3d bottom = world.SitePose(world.SiteId(peg.body + "_bottom")).translation();
  const Eigen::Vector3d centre = world.SitePose(world.SiteId("hole_" + hole)).translation();
  t.Metric("aligned_lateral_mm", 1e3 * (bottom - centre).head<2>().norm());
  t.Metric("aligned_height_mm", 1e3 * (bottom.z() - centre.z()));
  for (int c = 0; c < 2; ++c) {
    if (!measured[c].found) continue;   // an alignment that lost the peg: only the truth above
    const CameraModel camera = t.TrueCamera(c);
    auto tangent = [&](const Eigen::Vector3d& p) {
      Eigen::Vector2d best = Eigen::Vector2d::Zero();
      double best_value = -1e18;
      for (int i = 0; i < 720; ++i) {
        const double a = M_PI * i / 360;
        const Eigen::Vector2d q =
            camera.ProjectWorld(p + peg.grasp_half_width * Eigen::Vector3d(std::cos(a), std::sin(a), 0));
        if (goal.normal[c].dot(q) > best_value) {
          best_value = goal.normal[c].dot(q);
          best = q;
        }
      }
      return best;
    };
    const std::string side = kSideNames[c];
    t.Metric("peg_tangent_error_px_" + side, (measured[c].tangent - tangent(bottom)).norm());
    t.Metric("goal_error_px_" + side, (CentredGoal(goal, c, measured[c]) - tangent(centre)).norm());
  }
}

// The start of an insertion: the hand above the hole (the scene's truth places it;
// perception never sees that), turned by yaw_deg about the vertical, the peg in hand;
// sampled starts draw the offset (and a turn other than 0) from the start seed. Returns
// the hole's pose.
Outcome<Eigen::Isometry3d> StartAboveHole(HeadTask& t, const PegInfo& peg, const std::string& hole,
                                 double yaw_deg) {
  World& world = t.world();
  const Eigen::Isometry3d X_WH = world.SitePose(world.SiteId("hole_" + hole));
  Eigen::Vector3d offset = t.task().insert_start_offset_m;
  double yaw = yaw_deg * M_PI / 180;
  if (t.task().start.sampled) {
    const double s = t.task().start.offset_spread_m;
    offset += Eigen::Vector3d(s * t.StartNoise(), s * t.StartNoise(), 0.5 * s * t.StartNoise());
    if (yaw != 0) yaw += 0.5 * yaw * t.StartNoise();
  }
  if (MaybeEnd unreachable = t.PlaceTcp(X_WH.translation() + offset + Eigen::Vector3d(0, 0, kGraspDepth),
                                        RotZ(yaw) * t.R_down())) {
    return *unreachable;
  }
  GraspPeg(t, peg);
  world.Step(25);   // let the weld and the fingers settle
  return X_WH;
}

// The cylinder's insertion across its servos: the hole as seen, the peg's last bottom
// ellipses.
struct CylinderInsertion {
  HeadTask* t = nullptr;
  const PegInfo* peg = nullptr;
  std::string hole;
  HoleGoal goal;
  const Matrix34d* M[2] = {nullptr, nullptr};
  LowerHalfEllipse last_peg[2];

  // the peg's bottom point, from the TCP: what the Jacobian is evaluated at
  Eigen::Vector3d BottomPoint() const {
    return Eigen::Vector3d(t->arm().ToolPose().translation() + Eigen::Vector3d(0, 0, -kGraspDepth));
  }
  MaybeEnd MeasurePeg(const std::string& phase) {
    for (int c = 0; c < 2; ++c) {
      std::string detail;
      // the peg's face is the rim's shape, scaled: fit that, not a free ellipse; its edge
      // is sharpest in saturation (the peg is coloured, the board and table are not). The
      // fit looks 3 px around the region's bounding box.
      const std::optional<LowerHalfEllipse> found = MeasurePegRegion<LowerHalfEllipse>(
          *t, c, *peg, *M[c], 4, &detail, [&](const cv::Mat& mask, const HeadView& view) {
            return MeasureLowerHalfEllipse(mask, Saturation(view.bgr), goal.normal[c], {},
                                           Translated(goal.outline[c], -view.origin()));
          });
      if (!found) return EpisodeEnd{"features_lost", phase + ", " + kSideNames[c] + " camera: " + detail};
      last_peg[c] = *found;
      if (!last_peg[c].found) {
        return EpisodeEnd{"features_lost", phase + ", " + kSideNames[c] + " camera, peg bottom: " +
                                                last_peg[c].detail};
      }
    }
    return std::nullopt;
  }
};

// Servoes the peg's tangent points to the hole's, raised by the phase's height: the
// approach (i = 0), then the alignment (i = 1), then the insertion.
Next ServoCylinder(std::shared_ptr<CylinderInsertion> s, int i) {
  const HeadTaskConfig& task = s->t->task();
  if (i == 2) return Insert(*s->t, *s->peg, s->hole);
  const std::string phase = i == 0 ? "approach" : "align";
  const double height = i == 0 ? task.approach_height_m : task.align_height_m;
  auto stacked = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    Eigen::VectorXd v(4);
    v << a, b;
    return v;
  };
  return s->t->Servo(
      phase,
      [s, phase, height, stacked]() -> Outcome<HeadMeasurement> {
        if (MaybeEnd lost = s->MeasurePeg(phase)) return *lost;
        Eigen::Vector2d q_star[2];
        for (int c = 0; c < 2; ++c) q_star[c] = CentredGoal(s->goal, c, s->last_peg[c]);
        if (height > 0) {
          // the goal raised by height: its 3D point from both views, lifted, reprojected
          const Eigen::Vector3d P = TriangulateWithMatrices(*s->M[0], *s->M[1], q_star[0], q_star[1]) +
                                    Eigen::Vector3d(0, 0, height);
          for (int c = 0; c < 2; ++c) q_star[c] = ProjectWithMatrix(*s->M[c], P);
        }
        HeadMeasurement m{stacked(s->last_peg[0].tangent, s->last_peg[1].tangent), stacked(q_star[0], q_star[1]),
                          {}, {}, {}};
        for (int c = 0; c < 2; ++c) {
          m.points[c].push_back(s->last_peg[c].tangent);
          m.goals[c].push_back(q_star[c]);
        }
        return m;
      },
      [s] { return Eigen::VectorXd(s->t->arm().ToolPose().translation()); },
      [s](const Eigen::VectorXd&) {
        return Eigen::MatrixXd(StereoProjectionJacobian(*s->M[0], *s->M[1], s->BottomPoint()));
      },
      [s](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) { return s->t->Move(Sv.head<3>() + C.head<3>(), s->t->R_down()); },
      {},
      [s, phase, i](int cycles) {
        s->t->Metric("cycles_" + phase, cycles);
        return ServoCylinder(s, i + 1);
      },
      // where the alignment left the peg, however it ended
      i == 1 ? std::function<void()>([s] { JudgeAlignment(*s->t, *s->peg, s->hole, s->goal, s->last_peg); })
             : nullptr);
}

Next RunCylinderInsertion(HeadTask& t, const std::string& hole) {
  auto s = std::make_shared<CylinderInsertion>();
  s->t = &t;
  s->peg = &FindPeg("cylinder");
  s->hole = hole;
  const Outcome<HoleGoal> hole_seen = MeasureHole(t, hole);
  if (!hole_seen.ok()) return Stop(hole_seen.end());
  s->goal = hole_seen.value();
  for (int c = 0; c < 2; ++c) s->M[c] = &t.calibration().cameras[c].M;
  if (const Outcome<Eigen::Isometry3d> started = StartAboveHole(t, *s->peg, hole, 0); !started.ok()) {
    return Stop(started.end());
  }
  return ServoCylinder(s, 0);
}

// ---------------------------------------------------------------------------------------
// §7: inserting the cuboid

struct RectangleGoal {
  Eigen::Vector2d corners[2][4];  // per image: near left, near right, far left, far right
  Eigen::Vector2d centre[2];      // per image: the rim's centre, the mean of its corners
};

Outcome<RectangleGoal> MeasureRectangleHole(HeadTask& t, const std::string& hole) {
  const int index = HoleIndex(hole);
  const Outcome<BoardImages> board_seen = SeeBoard(t);
  if (!board_seen.ok()) return board_seen.end();
  const BoardImages& seen = board_seen.value();
  RectangleGoal goal;
  for (int c = 0; c < 2; ++c) {
    const cv::Mat& view = seen.view[c];
    const BoardView& board = seen.board[c];
    const std::string side = kSideNames[c];
    const cv::Mat mask = HoleMask(board, index);
    const Quadrilateral q = FindMaskQuadrilateral(mask, GrayImage(view));
    if (!q.found) return EpisodeEnd{"features_lost", side + " camera, " + hole + " hole: " + q.detail};
    goal.centre[c] = Eigen::Vector2d::Zero();
    for (int i = 0; i < 4; ++i) {
      goal.corners[c][i] = q.corners[i];
      goal.centre[c] += q.corners[i] / 4;
    }
  }
  return goal;
}

Eigen::Matrix<double, 6, 1> CuboidEdgeModel(const Matrix34d M[2], const Eigen::Vector3d corner_from_tcp[2],
                                            const Eigen::Vector4d& Sv_ref, const Eigen::Vector4d& s) {
  const Eigen::Matrix3d R = RotZ(s[3] - Sv_ref[3]);
  const Eigen::Vector3d a = s.head<3>() + R * corner_from_tcp[0];
  const Eigen::Vector3d b = s.head<3>() + R * corner_from_tcp[1];
  Eigen::Matrix<double, 6, 1> h;
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d pa = ProjectWithMatrix(M[c], a), pb = ProjectWithMatrix(M[c], b);
    const Eigen::Vector2d d = pb - pa;
    h.segment<3>(3 * c) << 0.5 * (pa + pb), WrapLineAngleDeg(std::atan2(d.y(), d.x()) * 180 / M_PI);
  }
  return h;
}

Eigen::Matrix<double, 6, 4> CuboidEdgeJacobian(const Matrix34d M[2], const Eigen::Vector3d corner_from_tcp[2],
                                               const Eigen::Vector4d& Sv_ref) {
  // each corner P_i = p + Rz(yaw − yaw_ref) r_i: ∂P_i/∂p = I, ∂P_i/∂yaw = ẑ × r_i at the reference
  Eigen::Matrix<double, 3, 4> dP[2];
  for (int i = 0; i < 2; ++i) {
    dP[i] << Eigen::Matrix3d::Identity(), Eigen::Vector3d::UnitZ().cross(corner_from_tcp[i]);
  }
  const Eigen::Vector3d P[2] = {Sv_ref.head<3>() + corner_from_tcp[0], Sv_ref.head<3>() + corner_from_tcp[1]};
  Eigen::Matrix<double, 6, 4> J;
  for (int c = 0; c < 2; ++c) {
    const Eigen::Matrix<double, 2, 4> da = ProjectionJacobian(M[c], P[0]) * dP[0];
    const Eigen::Matrix<double, 2, 4> db = ProjectionJacobian(M[c], P[1]) * dP[1];
    const Eigen::Vector2d d = ProjectWithMatrix(M[c], P[1]) - ProjectWithMatrix(M[c], P[0]);
    const Eigen::Matrix<double, 2, 4> dd = db - da;
    J.block<2, 4>(3 * c, 0) = 0.5 * (da + db);
    // θ = atan2(d_v, d_u) in degrees: dθ = (d_u dd_v − d_v dd_u) / |d|²
    J.row(3 * c + 2) = (d.x() * dd.row(1) - d.y() * dd.row(0)) / d.squaredNorm() * 180 / M_PI;
  }
  return J;
}

// The peg's front bottom edge in both images (each camera's largest region of its paint
// near where M says the peg is), and its corners in 3D from the TCP, triangulated.
MaybeEnd MeasureCuboidEdges(HeadTask& t, const PegInfo& peg, const Matrix34d M[2], const std::string& phase,
                            BottomEdge edges[2], Eigen::Vector3d corner_from_tcp[2]) {
  for (int c = 0; c < 2; ++c) {
    std::string detail;
    // the edge is fitted to the region's lower boundary, looked for a few pixels around it
    const std::optional<BottomEdge> found = MeasurePegRegion<BottomEdge>(
        t, c, peg, M[c], 4, &detail,
        [&](const cv::Mat& mask, const HeadView& view) { return FindMaskBottomEdge(mask, GrayImage(view.bgr)); });
    if (!found) return EpisodeEnd{"features_lost", phase + ", " + kSideNames[c] + " camera: " + detail};
    edges[c] = *found;
    if (!edges[c].found) {
      return EpisodeEnd{"features_lost", phase + ", " + kSideNames[c] + " camera, peg bottom edge: " + edges[c].detail};
    }
  }
  const Eigen::Vector3d tcp = t.arm().ToolPose().translation();
  for (int i = 0; i < 2; ++i) {
    corner_from_tcp[i] = TriangulateWithMatrices(M[0], M[1], edges[0].corners[i], edges[1].corners[i]) - tcp;
  }
  return std::nullopt;
}

// Q (each image's edge midpoint and angle) and Q*: the hole's near edge scaled about the
// rim's centre by the ratio of the edges' lengths (the peg's face is taken as the hole's
// shape scaled, as for the cylinder, so it sits centred), lifted by height through both M.
HeadMeasurement CuboidMeasurement(const RectangleGoal& goal, const Matrix34d M[2], const BottomEdge edges[2],
                                  double height) {
  Eigen::Vector2d goal_ends[2][2];
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d near[2] = {goal.corners[c][0], goal.corners[c][1]};
    const double ratio = std::max(
        0.5, std::min(1.0, (edges[c].corners[1] - edges[c].corners[0]).norm() / (near[1] - near[0]).norm()));
    for (int i = 0; i < 2; ++i) goal_ends[c][i] = goal.centre[c] + ratio * (near[i] - goal.centre[c]);
  }
  if (height > 0) {
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d P =
          TriangulateWithMatrices(M[0], M[1], goal_ends[0][i], goal_ends[1][i]) + Eigen::Vector3d(0, 0, height);
      for (int c = 0; c < 2; ++c) goal_ends[c][i] = ProjectWithMatrix(M[c], P);
    }
  }
  HeadMeasurement m;
  m.Q.resize(6);
  m.Q_star.resize(6);
  m.units = {FeatureUnit::kPixel, FeatureUnit::kPixel, FeatureUnit::kDegree,
             FeatureUnit::kPixel, FeatureUnit::kPixel, FeatureUnit::kDegree};
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d d = goal_ends[c][1] - goal_ends[c][0];
    const double goal_angle = WrapLineAngleDeg(std::atan2(d.y(), d.x()) * 180 / M_PI);
    m.Q.segment<3>(3 * c) << edges[c].midpoint, edges[c].angle_deg;
    m.Q_star.segment<2>(3 * c) = 0.5 * (goal_ends[c][0] + goal_ends[c][1]);
    // the angle's error, wrapped: the goal expressed next to the measurement
    m.Q_star[3 * c + 2] = edges[c].angle_deg + WrapLineAngleDeg(goal_angle - edges[c].angle_deg);
    m.points[c] = {edges[c].corners[0], edges[c].corners[1]};
    m.goals[c] = {m.Q_star.segment<2>(3 * c)};
  }
  return m;
}

// The truth after alignment: where the peg is, and how far perception was from the
// projections of its true near bottom edge and of that edge centred over the hole.
void JudgeCuboidAlignment(HeadTask& t, const PegInfo& peg, const Eigen::Isometry3d& X_WH,
                          const HeadMeasurement& last) {
  World& world = t.world();
  const Eigen::Vector3d bottom = world.SitePose(world.SiteId(peg.body + "_bottom")).translation();
  t.Metric("aligned_lateral_mm", 1e3 * (bottom - X_WH.translation()).head<2>().norm());
  t.Metric("aligned_height_mm", 1e3 * (bottom.z() - X_WH.translation().z()));
  const Eigen::Isometry3d X_WPeg = world.BodyPose(world.BodyId(peg.body));
  // the near one of the two 30 mm bottom edges (the peg may sit turned by 180°)
  Eigen::Vector3d edge_mid = X_WPeg * Eigen::Vector3d(0.01, 0, -0.03);
  const Eigen::Vector3d other = X_WPeg * Eigen::Vector3d(-0.01, 0, -0.03);
  if (other.x() > edge_mid.x()) edge_mid = other;
  const Eigen::Vector3d centred = X_WH.translation() + Eigen::Vector3d(0.01, 0, t.task().align_height_m);
  if (last.Q.size() != 6) return;   // no edge measured yet: only the truth above
  for (int c = 0; c < 2; ++c) {
    const CameraModel camera = t.TrueCamera(c);
    const std::string side = kSideNames[c];
    t.Metric("peg_edge_error_px_" + side, (last.Q.segment<2>(3 * c) - camera.ProjectWorld(edge_mid)).norm());
    t.Metric("goal_error_px_" + side, (last.Q_star.segment<2>(3 * c) - camera.ProjectWorld(centred)).norm());
  }
}

// The cuboid's insertion across its servos: the hole as seen, the peg's edge corners.
struct CuboidInsertion {
  HeadTask* t = nullptr;
  const PegInfo* peg = nullptr;
  std::string hole;
  RectangleGoal goal;
  Matrix34d M[2];
  Eigen::Isometry3d X_WH;
  Eigen::Vector3d corner_from_tcp[2];   // this cycle's, for the model Jacobian
  HeadMeasurement last;
};

// Servoes the peg's near bottom edge to the hole's, raised by the phase's height: the
// approach (i = 0), then the alignment (i = 1), then the insertion.
Next ServoCuboid(std::shared_ptr<CuboidInsertion> s, int i) {
  const HeadTaskConfig& task = s->t->task();
  if (i == 2) return Insert(*s->t, *s->peg, s->hole);
  const std::string phase = i == 0 ? "approach" : "align";
  const double height = i == 0 ? task.approach_height_m : task.align_height_m;
  s->last = HeadMeasurement();   // its judge reads this phase's measurements only
  return s->t->Servo(
      phase,
      [s, phase, height]() -> Outcome<HeadMeasurement> {
        BottomEdge edges[2];
        if (MaybeEnd lost = MeasureCuboidEdges(*s->t, *s->peg, s->M, phase, edges, s->corner_from_tcp)) return *lost;
        return s->last = CuboidMeasurement(s->goal, s->M, edges, height);
      },
      [s] {
        const Eigen::Isometry3d X = s->t->arm().ToolPose();
        Eigen::Vector4d Sv;
        Sv << X.translation(), HandYaw(X.linear(), s->t->R_down());
        return Eigen::VectorXd(Sv);
      },
      // the measurement model from M: the peg's edge corners carried by the hand
      [s](const Eigen::VectorXd& Sv) {
        return Eigen::MatrixXd(CuboidEdgeJacobian(s->M, s->corner_from_tcp, Sv.head<4>()));
      },
      [s](const Eigen::VectorXd& Sv, const Eigen::VectorXd& C) {
        // the commanded turn on the fingers-down pose: no tilt creeps in
        return s->t->Move(Sv.head<3>() + C.head<3>(), RotZ(Sv[3] + C[3]) * s->t->R_down());
      },
      {false, false, false, true},
      [s, phase, i](int cycles) {
        s->t->Metric("cycles_" + phase, cycles);
        return ServoCuboid(s, i + 1);
      },
      // where the alignment left the peg, however it ended
      i == 1 ? std::function<void()>([s] { JudgeCuboidAlignment(*s->t, *s->peg, s->X_WH, s->last); }) : nullptr);
}

Next RunCuboidInsertion(HeadTask& t, const std::string& hole) {
  auto s = std::make_shared<CuboidInsertion>();
  s->t = &t;
  s->peg = &FindPeg("cuboid");
  s->hole = hole;
  const Outcome<RectangleGoal> hole_seen = MeasureRectangleHole(t, hole);
  if (!hole_seen.ok()) return Stop(hole_seen.end());
  s->goal = hole_seen.value();
  for (int c = 0; c < 2; ++c) s->M[c] = t.calibration().cameras[c].M;
  const Outcome<Eigen::Isometry3d> started = StartAboveHole(t, *s->peg, hole, t.task().insert_start_yaw_deg);
  if (!started.ok()) return Stop(started.end());
  s->X_WH = started.value();
  return ServoCuboid(s, 0);
}

// make_board.py builds the walls the clearance moves
void SetHoleClearance(World& world, double clearance_mm) {
  const double inwards = (kBoardClearanceMm - clearance_mm) / 1e3;
  if (inwards == 0) return;
  auto grow = [&](const std::string& geom, const Eigen::Vector3d& towards_hole_B, int size_axis) {
    const int g = world.GeomId(geom);
    Eigen::Vector3d size = world.GeomSize(g);
    size[size_axis] += inwards / 2;
    world.SetGeomPlacement(g, world.GeomLocalPosition(g) + towards_hole_B * (inwards / 2), size);
  };
  // the round hole: 24 boxes, each turned so that its x axis points away from the centre
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int k = 0; k < 24; ++k) centre += world.GeomLocalPosition(world.GeomId(CircleWall(k))) / 24;
  for (int k = 0; k < 24; ++k) {
    Eigen::Vector3d out = world.GeomLocalPosition(world.GeomId(CircleWall(k))) - centre;
    out.z() = 0;
    grow(CircleWall(k), -out.normalized(), 0);
  }
  grow("hole_rectangle_ypos", -Eigen::Vector3d::UnitY(), 1);
  grow("hole_rectangle_yneg", Eigen::Vector3d::UnitY(), 1);
  grow("hole_rectangle_xpos", -Eigen::Vector3d::UnitX(), 0);
  grow("hole_rectangle_xneg", Eigen::Vector3d::UnitX(), 0);
  world.Forward();
}

// The peg aligned over its hole and inserted, once the hole is known.
Next InsertIntoHole(HeadTask& t, const std::string& hole) {
  t.Label("hole", hole);
  // the hand as it will be servoed, fingers down, over the board
  if (MaybeEnd failed = t.Calibrate(t.R_down(), Eigen::Vector3d(0.62, 0, 0.34), Eigen::Vector3d(0.07, 0.17, 0.07))) {
    return Stop(*failed);
  }
  return t.task().peg == "cylinder" ? RunCylinderInsertion(t, hole) : RunCuboidInsertion(t, hole);
}

Next RunPegInHole(HeadTask& t) {
  const HeadTaskConfig& task = t.task();
  SetHoleClearance(t.world(), task.hole_clearance_mm);
  // the hole: given, or chosen by inspecting the peg
  if (!task.hole.empty()) return InsertIntoHole(t, task.hole);
  return RunInspection(t, [task_context = &t](const std::string& hole) { return InsertIntoHole(*task_context, hole); });
}

}  // namespace servobench::head_task

namespace servobench {
namespace {

std::vector<MetricSpec> PegInHoleMetrics() {
  using head_task::Concat;
  using head_task::PerSide;
  std::vector<MetricSpec> m = {
      HigherIsBetter("inserted", "1", "1 when the peg's bottom is deep enough in its own hole"),
      Measured("jammed", "1", "1 when the walls stopped the peg with its bottom inside a hole"),
      HigherIsBetter("insert_depth_mm", "mm", "how far the peg's bottom went below the board's top"),
      LowerIsBetter("insert_peak_force_n", "N", "largest contact force on the peg while inserting"),
      LowerIsBetter("lateral_misalignment_mm", "mm", "the peg's distance from the hole's axis after inserting")
          .Gate(0.2, 0.3),
      LowerIsBetter("angular_misalignment_deg", "deg", "the peg's tilt from the vertical after inserting"),
      LowerIsBetter("yaw_misalignment_deg", "deg", "the cuboid's turn against the hole, modulo 180°").Gate(0.1, 0.3),
      LowerIsBetter("cycles_approach", "cycles", "cycles of the servo to the approach height"),
      LowerIsBetter("cycles_align", "cycles", "cycles of the servo to the align height"),
      LowerIsBetter("cycles_insert", "cycles", "2 mm steps of the insertion"),
      LowerIsBetter("aligned_lateral_mm", "mm", "the peg's bottom from the hole's axis after aligning"),
      Measured("aligned_height_mm", "mm", "the peg's bottom above the hole's centre after aligning")};
  m = Concat(m, PerSide(Measured("hole_tangent_u", "px", "the hole rim's tangent point, u")));
  m = Concat(m, PerSide(Measured("hole_tangent_v", "px", "the hole rim's tangent point, v")));
  m = Concat(m, PerSide(LowerIsBetter("peg_tangent_error_px", "px", "measured against true tangent point of the cylinder")));
  m = Concat(m, PerSide(LowerIsBetter("peg_edge_error_px", "px", "measured against true near bottom edge of the cuboid")));
  m = Concat(m, PerSide(LowerIsBetter("goal_error_px", "px", "measured goal against the true centred one")));
  return Concat(Concat(head_task::HeadCalibrationMetrics(), head_task::InspectionMetrics()), m);
}

ScenarioEntry PegInHoleEntry() {
  ScenarioEntry e = ScenarioEntryFor<head_task::HeadScenario<head_task::RunPegInHole>>(
      "peg_in_hole", "Pauli et al. §6, §7: cylinder and cuboid aligned over their hole and inserted", PegInHoleMetrics());
  // the paper's result: inserted, and how well aligned before the descent
  e.headline_metrics = {"task.inserted", "task.insert_depth_mm", "task.lateral_misalignment_mm",
                        "task.angular_misalignment_deg"};
  return e;
}

[[maybe_unused]] const bool kRegistered = Scenarios().Register(PegInHoleEntry());

}  // namespace

}  // namespace servobench
