#pragma once
// What the head scenarios of Pauli, Schmidt and Sommer share: the arm with the
// parallel-jaw gripper under the external stereo head, calibrated against the arm by
// projection matrices (head_calibration.h) and moved by TCP increments (tcp_servo.h).
//   optical_axis.cc  §4: servo the hand tip to the image centre in two planes X = X1, X2;
//                    the two end points estimate the camera's optical axis
//   inspection.cc    §5: carry the grasped peg onto that axis, approach and turn it by
//                    servoing finger width and tilt, segment its face and pick the hole
//                    whose shape descriptor is nearest
//   peg_in_hole.cc   §6, §7: align the peg's bottom face with the hole rim in both images
//                    and insert it in the contact simulation; inspection chooses the hole
//                    unless one is given. Also the pegs, their grasp and the board.
// Every servo of a task is a TcpIncrementPhase run by the one loop (HeadTask::Servo).

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "harness/arm.h"
#include "harness/camera.h"
#include "harness/episode_config.h"
#include "harness/episode_record.h"
#include "harness/head.h"
#include "harness/head_calibration.h"
#include "harness/scenario.h"
#include "harness/servo_loop.h"
#include "harness/world.h"
#include "perception/blobs.h"
#include "perception/board.h"

namespace servobench {

/// The head scenarios' parameters (one struct for all three: each uses what it needs).
struct HeadTaskConfig {
  HeadState head{0, 0.684, 0.085, 0.085, 1};   // the keyframe's: fixating the board
  HeadCalibrationConfig calibration;           // the hand-tip grid for the projection matrices
  // optical axis: the planes X = X1 (near the head) and X = X2 the tip is servoed in, and
  // where in each plane it starts, relative to where M says the axis crosses it (Y, Z)
  double axis_near_x_m = 0.90, axis_far_x_m = 0.68;
  Eigen::Vector2d axis_start_offset_m{0.10, -0.06};
  // which camera's axis: "left", "right" or "both"
  std::string axis_camera = "both";
  // the peg ("cylinder" or "cuboid") and its hole; an empty hole lets inspection choose
  std::string peg = "cylinder";
  std::string hole;
  // insertion: how high above the board the peg is aligned before it descends, how deep
  // it must go (its bottom below the board's top face), and where the hand starts
  // relative to the hole (sampled around this with the start seed when start.sampled)
  double approach_height_m = 0.04;
  // then aligned hovering this high (at 0 the peg's bottom would touch the board wherever
  // it is off, and friction would hold a cuboid against turning)
  double align_height_m = 0.003;
  double insert_depth_m = 0.015;
  // the gap between each peg and the walls of its hole, per side: the board is built
  // with 2 mm (a fit the insertions never touch); narrower, the walls move in
  double hole_clearance_mm = 2;
  Eigen::Vector3d insert_start_offset_m{0.05, -0.06, 0.12};
  double insert_start_yaw_deg = 10;            // cuboid: the hand's turn about the vertical
  // inspection: the camera whose axis the peg is carried along, where on the axis it starts
  // (distance from the camera), the finger width (fraction of the image width) the approach
  // servoes to, and the hand's roll about the axis at the start
  std::string inspection_camera = "left";
  double inspection_start_distance_m = 0.70;
  double inspection_finger_width = 0.10;
  double inspection_start_roll_deg = 15;
  // sampled starts: each start offset drawn uniform in ±offset_spread_m (and turns by up
  // to half their nominal value) from seed
  struct Start {
    bool sampled = false;
    uint64_t seed = 1;
    double offset_spread_m = 0.03;
    template <typename V>
    void Describe(V& v) {
      v("sampled", sampled, "draw each start offset (and turn) around its nominal one from seed");
      v("seed", seed, "seed of the sampled starts; [0, inf)");
      v("offset_spread_m", offset_spread_m, "sampled: each offset uniform in ± this per axis (turns by up to half "
                                            "their nominal value), m; [0, 0.1]");
    }
  } start;

  template <typename V>
  void Describe(V& v) {
    v("head", head);
    v("head_calibration", calibration);
    v("axis_near_x_m", axis_near_x_m, "optical axis: the plane X = X1 near the head, world, m; "
                                      "(0.35, 1.2], more than axis_far_x_m + 0.05");
    v("axis_far_x_m", axis_far_x_m, "optical axis: the plane X = X2 farther from the head, world, m; "
                                    "[0.3, 1.15), less than axis_near_x_m - 0.05");
    v("axis_start_offset_m", axis_start_offset_m, "optical axis: the tip's start (Y, Z) in each plane from where M "
                                                  "says the axis crosses it, m; [-0.2, 0.2], norm at most 0.2");
    v("axis_camera", axis_camera, "whose optical axis is estimated; left | right | both");
    v("peg", peg, "the peg in the hand; cylinder | cuboid");
    v("hole", hole, "the peg's hole; circle | square | rectangle | cross, or empty: chosen by inspection");
    v("approach_height_m", approach_height_m, "insertion: the peg aligned this high above the board before it "
                                              "descends, m; [0.01, 0.2], at most insert_start_offset_m's z");
    v("align_height_m", align_height_m, "insertion: then aligned hovering this high, m; [0, 0.2), below approach_height_m");
    v("insert_depth_m", insert_depth_m, "insertion: the peg's bottom this far below the board's top face, m; [0.002, 0.025]");
    v("hole_clearance_mm", hole_clearance_mm, "gap between each peg and its hole's walls, per side, mm (the board "
                                              "is built with 2); [0.1, 2]");
    v("insert_start_offset_m", insert_start_offset_m, "insertion: the hand's start from the hole, world, m; "
                                                      "[-0.3, 0.3], norm at most 0.3, z at least approach_height_m");
    v("insert_start_yaw_deg", insert_start_yaw_deg, "insertion, cuboid: the hand's start turn about the vertical, deg; "
                                                    "[-30, 30]");
    v("inspection_camera", inspection_camera, "inspection: the camera whose axis the peg is carried along; left | right");
    v("inspection_start_distance_m", inspection_start_distance_m, "inspection: the peg's start on the axis, "
                                                                  "distance from the camera, m; [0.3, 1.2]");
    v("inspection_finger_width", inspection_finger_width, "inspection: the finger width the approach servoes to, "
                                                          "fraction of the image width; (0.02, 0.5)");
    v("inspection_start_roll_deg", inspection_start_roll_deg, "inspection: the hand's start roll about the axis, deg; "
                                                              "[-45, 45]");
    v("start", start);
  }
  void Validate() const;   // throws ConfigError naming the field
};

/// What the three head scenarios' entries share.
struct HeadScenarioTraits {
  using Params = HeadTaskConfig;
  static constexpr CommandKind kCommand = CommandKind::kTcpIncrement;
  static constexpr const char* kDefaultController = "projection_jacobian";
  static constexpr bool kIdealPerception = false;
  /// 1280 x 960 with 4x MSAA (their servos need sub-pixel edges: stereo depth at 0.85 m
  /// with the head's 0.16 m baseline turns one pixel of disparity at 640 x 480 into ~5 mm),
  /// 600 s simulated, 200 cycles a servo.
  static void LoopDefaults(LoopConfig* loop);
  static std::string GroupLabel(const HeadTaskConfig& p);
  static std::set<std::string> Labelled() { return {"peg", "head"}; }
  /// "head": a list of {pan, tilt, verge, zoom} head settings.
  static std::vector<SpecAxis> SpecAxes();
  /// --peg, --hole, --head, --hole-clearance, the sampled start's.
  static std::vector<FlagAlias> Flags();
  /// They estimate their calibration: the episode's seed draws nothing (a sampled start
  /// has a seed of its own).
  static bool DrawsFromSeed(const HeadTaskConfig&) { return false; }
  /// per phase, the measured points' course towards their goal
  static std::vector<std::string> Figures() { return {"head_phases"}; }
};

}  // namespace servobench

namespace servobench::head_task {

inline const char* kCameraNames[2] = {"head_left", "head_right"};
inline const char* kSideNames[2] = {"left", "right"};

// One cycle's measurements of a head servo: Q, Q* and what the video draws per camera.
struct HeadMeasurement {
  Eigen::VectorXd Q, Q_star;
  std::vector<Eigen::Vector2d> points[2], goals[2];
  std::vector<FeatureUnit> units;   // per component of Q; empty: all pixels
};

// What every head task shares: the world, arm, head and calibration of the loop's
// episode, and each servo as a phase of the one loop.
class HeadTask {
 public:
  HeadTask(const HeadTaskConfig& task, ServoLoop& loop) : task_(task), loop_(loop) {
    World& world = loop_.LoadScene("peg_in_hole");
    ArmConfig arm_config;
    arm_config.tool_site = "tcp";
    Arm& arm = loop_.MakeArm(arm_config);
    head_ = std::make_unique<StereoHead>(world);
    head_->Set(task_.head);
    world.Forward();
    for (int c = 0; c < 2; ++c) camera_ids_[c] = world.CameraId(kCameraNames[c]);
    R_down_ = arm.ToolPose().linear();   // the keyframe's: fingers down, opening along y
    // pointing at the head (+x), fingers opening along y
    R_forward_ << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  }

  World& world() { return loop_.world(); }
  Arm& arm() { return loop_.arm(); }
  ServoLoop& loop() { return loop_; }
  const HeadTaskConfig& task() const { return task_; }
  const HeadCalibration& calibration() const { return calibration_; }
  const Eigen::Matrix3d& R_down() const { return R_down_; }
  const Eigen::Matrix3d& R_forward() const { return R_forward_; }
  int width() const { return loop_.width(); }
  int height() const { return loop_.height(); }

  CameraModel TrueCamera(int c) { return ReadCamera(world(), kCameraNames[c], width(), height()); }

  // Calibrates both head cameras with the hand at R_WE over the task's working volume
  // (unless the configuration gives one); calibration_failed when the DLT cannot.
  MaybeEnd Calibrate(const Eigen::Matrix3d& R_WE, const Eigen::Vector3d& centre_W,
                 const Eigen::Vector3d& half_extent_m);

  // Renders head camera c (a cycle's render time when inside one).
  cv::Mat Render(int c) {
    cv::Mat view = loop_.Render(camera_ids_[c]);
    last_views_[c] = view;
    ++views_.whole;
    return view;
  }
  // measure(view, &trusted) in the window of camera c's image around where its believed
  // M puts the world points, grown by margin_px, and again on the whole image where the
  // window's result cannot be trusted (MeasureInWindow): the servos measure the hand where
  // the arm's kinematics and the calibration say it is.
  template <typename Measure>
  auto MeasureAround(int c, const std::vector<Eigen::Vector3d>& points_W, double margin_px, Measure measure) {
    const cv::Size image(width(), height());
    return MeasureInWindow(RenderFor(), c, WindowAround(calibration_.cameras[c].M, points_W, margin_px, image), image,
                           views_, measure);
  }

  // The hand tip in camera c (full-image pixels), measured in the window around the
  // finger-tip markers (servobench::MeasureHandTip).
  HandTip MeasureHandTip(int c);

  // How many views the task rendered whole and as windows, and how often a window's
  // result had to be measured again on the whole image.
  const ViewCounts& views() const { return views_; }

  // Shows this cycle's images to the video sink (if any), rendering those the task did not
  // need, with the measured points and their goals.
  void Show(const std::vector<Eigen::Vector2d> points[2], const std::vector<Eigen::Vector2d> goals[2]);

  // Places the arm at a TCP pose at rest (no physics: where an episode or phase starts);
  // unreachable when no joint configuration does.
  MaybeEnd PlaceTcp(const Eigen::Vector3d& p_W, const Eigen::Matrix3d& R_WE);

  // Moves the TCP towards a pose over one control period, in a few re-aimed chunks, then
  // stops and lets the arm settle for the period's last quarter: the paper's stop-and-go
  // cycle of measure, compute, move, so that the next image sees the hand at rest.
  ArmCommand Move(const Eigen::Vector3d& p_target, const Eigen::Matrix3d& R_target);

  // One servo of the task, as a phase of the loop: measure Q and Q*, take the Jacobian at
  // the state Sv, step the law, apply C, until the law's η test holds for converged_cycles
  // cycles; then `then`, with its cycles (an end, measure's included, ends the episode);
  // `judge` measures the servo as it ends, however it ends (Next::judge).
  // The functions are kept by the phase: what they capture must outlive it (the task's
  // state in a shared_ptr, never a local by reference).
  Next Servo(const std::string& phase, std::function<Outcome<HeadMeasurement>()> measure,
             std::function<Eigen::VectorXd()> state, std::function<Eigen::MatrixXd(const Eigen::VectorXd&)> jacobian,
             std::function<ArmCommand(const Eigen::VectorXd&, const Eigen::VectorXd&)> apply,
             std::vector<bool> rotational, std::function<Next(int cycles)> then,
             std::function<void()> judge = nullptr);
  // The task is done: the record's detail of its success.
  Next Succeed(const std::string& detail) {
    loop_.record().metrics.reason_detail = detail;
    return Done();
  }

  void Metric(const std::string& name, double value) { loop_.TaskMetric(name, value); }
  void Label(const std::string& name, const std::string& value) { loop_.Label(name, value); }

  // uniform in [-1, 1], from the start seed (a stream of its own)
  double StartNoise() {
    if (!rng_) {
      std::seed_seq seq{static_cast<uint32_t>(task_.start.seed),
                        static_cast<uint32_t>(task_.start.seed >> 32), 0x9a01u};
      rng_ = std::make_unique<std::mt19937_64>(seq);
    }
    return std::uniform_real_distribution<double>(-1, 1)(*rng_);
  }

  static std::string Format(const Eigen::Vector3d& p) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "%.3f, %.3f, %.3f", p.x(), p.y(), p.z());
    return buf;
  }

 private:
  const HeadTaskConfig& task_;
  ServoLoop& loop_;
  std::unique_ptr<StereoHead> head_;
  int camera_ids_[2];
  Eigen::Matrix3d R_down_, R_forward_;
  HeadCalibration calibration_;
  std::unique_ptr<std::mt19937_64> rng_;
  // head camera c's image, or a window of it, for MeasureInWindow (which counts them)
  HeadRender RenderFor();

  cv::Mat last_views_[2];   // this cycle's whole images (the video shows them)
  ViewCounts views_;
};


// §4 (optical_axis.cc)
struct AxisEstimate {
  Eigen::Vector3d p_near = Eigen::Vector3d::Zero();   // hand-tip points at the image centre,
  Eigen::Vector3d p_far = Eigen::Vector3d::Zero();    // world frame
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();   // from near to far, unit
};
/// Servoes the hand tip to camera c's image centre in X = x1, then X = x2, then hands
/// the estimate to `then`.
Next EstimateOpticalAxis(HeadTask& t, int c, std::function<Next(const AxisEstimate&)> then);
Next RunOpticalAxis(HeadTask& t);

// §5 (inspection.cc): calibrate, estimate the inspecting camera's axis, inspect; then
// `then` with the chosen hole
Next RunInspection(HeadTask& t, std::function<Next(const std::string& hole)> then);

// §6, §7 (peg_in_hole.cc)
struct PegInfo {
  std::string name;            // "cylinder" | "cuboid"
  std::string body, weld;      // MJCF names
  ColorThresholds colour;      // its paint, for the region its edges are sought in
  double grasp_half_width;     // half the width the fingers close on (m)
  double half_length;          // along its axis (m)
  std::string hole;            // the hole it fits
};
const PegInfo& FindPeg(const std::string& name);
/// Narrows the pegs' holes (circle, rectangle) from the board's 2 mm a side to
/// clearance_mm: each wall grows inwards, its outer face kept (the distractors stay).
void SetHoleClearance(World& world, double clearance_mm);
/// The board's holes from left to right in the head's images (the board's layout).
const std::vector<std::string>& HoleNames();
/// A metric per head camera: NAME_left and NAME_right.
std::vector<MetricSpec> PerSide(const MetricSpec& metric);
/// The task metrics every head scenario records (its calibration, head_task.cc) and those
/// of the peg's inspection (inspection.cc), which peg_in_hole runs too when it chooses.
std::vector<MetricSpec> HeadCalibrationMetrics();
std::vector<MetricSpec> InspectionMetrics();
/// The cycles of the hand-tip servos that estimate an optical axis (optical_axis.cc),
/// which the inspection runs too.
std::vector<MetricSpec> AxisEstimationMetrics();
/// a + b
std::vector<MetricSpec> Concat(std::vector<MetricSpec> a, const std::vector<MetricSpec>& b);
/// How far the peg's bottom sits below the TCP in the grasp (along the tool's z).
constexpr double kGraspDepth = 0.04;
/// The cuboid's measurement model (§7): per camera the image midpoint (px) and angle (deg)
/// of its near bottom edge, whose corners sit at corner_from_tcp[i] from the TCP when the
/// state (TCP x, y, z, yaw) is at Sv_ref, carried rigidly by the hand to the state s.
Eigen::Matrix<double, 6, 1> CuboidEdgeModel(const Matrix34d M[2], const Eigen::Vector3d corner_from_tcp[2],
                                            const Eigen::Vector4d& Sv_ref, const Eigen::Vector4d& s);
/// Its Jacobian ∂h/∂s (6×4) at s = Sv_ref, by the chain rule through eq. 6.
Eigen::Matrix<double, 6, 4> CuboidEdgeJacobian(const Matrix34d M[2], const Eigen::Vector3d corner_from_tcp[2],
                                               const Eigen::Vector4d& Sv_ref);
/// Puts the peg in the hand (see peg_in_hole.cc).
void GraspPeg(HeadTask& t, const PegInfo& peg, double yaw_in_hand_rad = 0);
/// The hand out of the head's view.
MaybeEnd ParkHand(HeadTask& t);
/// The board in both cameras with the hand parked, each with its four holes.
struct BoardImages {
  cv::Mat view[2];
  BoardView board[2];
};
Outcome<BoardImages> SeeBoard(HeadTask& t);
Next RunPegInHole(HeadTask& t);

/// A head scenario: the shared task context around the task's function, which returns
/// its first phase and what follows (ending with HeadTask::Succeed), or the end that
/// stopped it.
template <Next (*kTask)(HeadTask&)>
class HeadScenario : public Scenario, public HeadScenarioTraits {
 public:
  HeadScenario(const EpisodeConfig&, const HeadTaskConfig& params) : params_(params) {}
  Next Initialize(ServoLoop& loop) override {
    task_ = std::make_unique<HeadTask>(params_, loop);
    return kTask(*task_);
  }
  /// What was rendered, however the task ended.
  void Judge(ServoLoop& loop) override {
    if (!task_) return;
    const ViewCounts& v = task_->views();
    loop.record().details["views"] = {{"whole", v.whole}, {"windows", v.windows}, {"window_fallbacks", v.fallbacks}};
  }

 private:
  HeadTaskConfig params_;
  std::unique_ptr<HeadTask> task_;
};

}  // namespace servobench::head_task
