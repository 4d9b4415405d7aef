#pragma once
// The one servo loop. A scenario hands it one servo phase at a time (its Initialize and
// the continuations it returns, scenario.h); the episode (episode.h) steps the phase's
// cycles in two halves around its law:
//   ObserveCycle: timeout (simulated time, or cycles per phase) → observe (render, perceive)
//   ActCycle:     control → NaN, goal reached for converged_cycles, divergence → apply
//                 (physics) → MuJoCo warnings, joint-limit guard
// with the perturbations of episode.perturbation: a lost frame skips observe and control
// (the last command held, or none), and latency carries out the command of k cycles ago;
// and keeps the trace, the per-stage timings and the generic metrics. Between the halves
// an environment stepped from outside (python/module.cc) reads what the law is about to
// see and gives it its action. Phases take the two kinds of command as they are: a twist
// (TwistPhase) or a TCP increment (TcpIncrementPhase).

#include <chrono>
#include <deque>
#include <optional>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "controllers/controller.h"
#include "controllers/tcp_servo.h"
#include "harness/arm.h"
#include "harness/episode_config.h"
#include "harness/episode_record.h"
#include "harness/perturbation.h"
#include "harness/scenario.h"
#include "harness/termination.h"
#include "harness/world.h"

namespace servobench {

class Renderer;

enum class FeatureUnit { kPixel, kDegree, kOther };

/// One cycle's perception.
struct Measurement {
  Eigen::VectorXd features;          // the trace's image_features
  Eigen::VectorXd error;             // against the goal images, angles wrapped
  std::vector<FeatureUnit> units;    // per component of features
};

/// What the law decided this cycle.
struct LawStep {
  Eigen::VectorXd error;             // the law's own error
  Vector6d twist_E = Vector6d::Zero();
  Eigen::VectorXd tcp_step;
  int rank = 0;
  double condition = 0;
  bool at_goal = false;              // the law's goal test holds this cycle
  double error_norm = 0;             // what the divergence test watches
  bool has_law = true;               // false: a scripted phase (the insertion) or a law whose L
                                     // the harness does not know (external): no rank, no condition
};

class ServoPhase {
 public:
  explicit ServoPhase(std::string name) : name_(std::move(name)) {}
  virtual ~ServoPhase() = default;
  const std::string& name() const { return name_; }

  /// Renders (through ServoLoop::Render) and measures, or returns the end (features_lost)
  /// when it cannot.
  virtual Outcome<Measurement> Observe() = 0;
  /// The law's step on this cycle's measurement.
  virtual LawStep Control(const Measurement& m) = 0;
  /// Carries the step out over one control period, physics included.
  virtual ArmCommand Apply(const LawStep& step) = 0;
  /// The divergence test compares the error norm with factor × max(initial, this).
  virtual double divergence_floor() const = 0;
  /// Cycles the goal test must hold to end the phase (a servo: converged_cycles).
  virtual int goal_cycles(const LoopConfig& loop) const { return loop.converged_cycles; }
  /// Whether Control asks the episode's law (false: a scripted phase, the insertion).
  virtual bool asks_law() const { return true; }

 private:
  std::string name_;
};

/// What a scenario does next (scenario.h): run a phase through the loop and then go on
/// with `then`, called with the phase's cycles once its goal is reached (any other end of a
/// phase ends the episode); or stop, the task done (no end) or the end that stopped it.
/// A scenario's Initialize returns the first; each `then` the next: the episode's phases
/// as a chain of continuations, so that the episode can be stepped a cycle at a time.
struct Next {
  std::unique_ptr<ServoPhase> phase;
  std::function<Next(int cycles)> then;
  MaybeEnd end;   // with no phase: nullopt, done; else why the episode stopped
  // what the phase measures as it ends, however it ends: before `then` when its goal is
  // reached, and when it ends the episode (so that a phase that times out still says
  // where it left things); none: nothing of its own
  std::function<void()> judge;
};
/// The task is done (converged).
inline Next Done() { return Next{}; }
/// The episode stops with this end.
inline Next Stop(EpisodeEnd end) { return Next{nullptr, nullptr, std::move(end)}; }
/// Runs phase, then continues with then(cycles); judge (if any) measures the phase as it
/// ends, however it ends.
inline Next Then(std::unique_ptr<ServoPhase> phase, std::function<Next(int cycles)> then,
                 std::function<void()> judge = nullptr) {
  return Next{std::move(phase), std::move(then), std::nullopt, std::move(judge)};
}

class ServoLoop {
 public:
  ServoLoop(const EpisodeConfig& config, Renderer* renderer, const FrameSink& sink);

  const EpisodeConfig& config() const { return config_; }
  const LoopConfig& loop() const { return config_.episode; }
  bool rendered() const { return config_.episode.perception == "rendered"; }
  int width() const { return config_.episode.width; }
  int height() const { return config_.episode.height; }

  /// Loads a scene at its keyframe (the scenario's world for the episode): a fresh world
  /// of the scene's model, compiled once per process (World::Compiled).
  World& LoadScene(const std::string& scene);
  World& world() { return *world_; }
  const World& world() const { return *world_; }
  /// The arm whose tool pose the trace records.
  Arm& MakeArm(const ArmConfig& arm_config);
  /// Where the trace's tool pose comes from when there is no arm (a free camera): X_WE now.
  void UseToolPose(std::function<Eigen::Isometry3d()> X_WE) { tool_pose_ = std::move(X_WE); }
  Arm& arm() { return *arm_; }
  /// Physics steps in one control period: the rate rounded to whole steps of the loaded
  /// model's timestep (a period shorter than one step is refused).
  int substeps() const { return substeps_; }
  /// The control period actually run (s), once a scene is loaded.
  double control_period() const;
  /// The episode's twist law, built from the configuration on first use (after
  /// LoadScene: the law is given the period actually run). Twist scenarios only.
  const Controller& law();
  /// A fresh TCP-increment law of the configuration, for one phase (a Broyden or
  /// constant Jacobian starts from that phase's J). TCP-increment scenarios only.
  std::unique_ptr<TcpServoLaw> NewTcpLaw() const;

  /// What the episode's law declares it sees (observables.h): features only for a law
  /// that declares nothing and for TCP-increment laws.
  const ObservationNeeds& needs() const { return needs_; }

  /// Renders a camera of the world; the time counts as this cycle's render time. Inside a
  /// servo cycle the image is perturbed as episode.perturbation.image says, before anyone
  /// sees it; outside (the goal's images, a calibration) it is as rendered.
  cv::Mat Render(int camera_id);
  /// The same, and the camera's depth map (CV_32F, metres) into *depth_m when the law
  /// declares dense depth (left empty otherwise: nothing is rendered that no one asked for).
  cv::Mat Render(int camera_id, cv::Mat* depth_m);
  /// Renders only a window of a camera's image (Renderer::RenderWindow), as Render counts it.
  cv::Mat RenderWindow(int camera_id, const cv::Rect& window);
  /// Shows a frame to the video sink (if any and when rendered).
  void Show(const FrameView& frame) const;
  bool has_sink() const { return static_cast<bool>(sink_); }
  /// Null with ideal perception.
  Renderer* renderer() { return renderer_; }
  /// The episode's measurement perturbations: every phase's perception goes through it.
  FeaturePerturbation& perturbation() { return perturbation_; }

  /// Starts running a phase (one at a time: the episode's Step drives it). Its cycles then
  /// run in two halves, ObserveCycle and ActCycle, until its goal is reached for
  /// converged_cycles cycles or an end stops it (timeout, diverged, features_lost …).
  void BeginPhase(ServoPhase& phase);
  /// The cycle's first half: the time limits, the lighting change, the phase's observation
  /// (none on a lost frame). Returns the end that stops the phase, if any.
  MaybeEnd ObserveCycle();
  /// Whether the observed cycle's second half asks the phase's law: not on a lost frame,
  /// nor in a scripted phase.
  bool law_due() const;
  /// The cycle's second half: the law's step, the goal and divergence tests, the command
  /// carried out. Returns true once the goal has held (the phase is done, after
  /// phase_cycles() cycles), false while the phase goes on, or the end that stopped it.
  Outcome<bool> ActCycle();
  /// The phase is over (its object is about to go): the loop holds it no longer.
  void EndPhase() { run_ = PhaseRun(); }
  /// The cycles the current phase has run.
  int phase_cycles() const { return run_.k; }
  /// The phase being run (null before the first).
  ServoPhase* phase() const { return run_.phase; }
  /// Its name with ": " when it has one (what its ends' details begin with).
  std::string phase_prefix() const { return run_.prefix; }

  /// A metric the loop declares (LoopMetrics(): several scenarios share it), one of the
  /// scenario's own (its entry's metrics), a label. An undeclared name is a programming
  /// error (std::logic_error), so that no metric escapes summaries and compare.
  void Metric(const std::string& name, double value);
  void TaskMetric(const std::string& name, double value);
  void Label(const std::string& name, const std::string& value) {
    record_.metrics.task_labels[name] = value;
  }
  EpisodeRecord& record() { return record_; }
  /// The tool pose at the last observation.
  const Eigen::Isometry3d& last_observed_X_WE() const { return last_X_WE_; }
  /// For a scenario with a pose goal (from its Judge): the final pose errors and pose
  /// success as the image-based papers define it, loose (the final pose within 10% of
  /// target_distance_m, the goal's distance to the target, and 10°) and strict (each of
  /// the last kStrictCycles observed poses within 1 mm and 0.1°; absent when the trace
  /// is shorter: set converged_cycles to at least that to measure it).
  void JudgeGoalPose(const Eigen::Isometry3d& X_WE_goal, double target_distance_m);
  static constexpr int kStrictCycles = 50;

  /// The record with the generic metrics filled in, the reason given.
  EpisodeRecord Finish(const std::string& reason, const std::string& detail);

 private:
  using Clock = std::chrono::steady_clock;
  // the end when the phase has run out of simulated time or of cycles
  MaybeEnd CheckTime(const std::string& prefix, int k) const;
  // a phase's cycles so far: what the tests and the command queue carry from cycle to cycle
  struct PhaseRun {
    ServoPhase* phase = nullptr;
    std::string prefix;
    int k = 0;                   // cycles done
    int streak = 0;              // cycles the goal test has held
    int guard_streak = 0;        // cycles the joint-range guard has held the arm
    double initial_error = 0;
    // the law's commands not yet carried out (latency), one per cycle: none for a lost frame
    std::deque<std::optional<LawStep>> pending;
    LawStep last_carried;
    Measurement last_seen;
    CycleRecord cycle;           // the cycle between its halves
    bool dropped = false;        // its frame was lost
    bool observed = false;       // its first half has run
  };
  // the law's step on the observed cycle, the renders counted as this cycle's
  Outcome<LawStep> Control();
  // the command carried out this cycle: latency delays the law's, a lost frame holds or stops
  LawStep Command(const LawStep* computed, std::deque<std::optional<LawStep>>* pending,
                  const LawStep& last_carried) const;
  // carries the law's step out (physics included) and keeps its timing and peak twist
  ArmCommand Carry(ServoPhase& phase, const LawStep& step, CycleRecord* cycle);
  // a servo cycle's render, perturbed (episode.perturbation.image); goal renders are not
  cv::Mat Perturbed(int camera_id, cv::Mat view);
  // the principal point's image motion over the exposure, from the camera's velocity
  Eigen::Vector2d ImageMotion(int camera_id, double exposure_s) const;
  // the cycle's trace row and the metrics kept as the cycles go, from what it observed
  void Observed(const Measurement& m, const LawStep& step, CycleRecord* cycle);
  void Push(const CycleRecord& cycle);

  const EpisodeConfig& config_;
  const ScenarioEntry& scenario_;
  Renderer* renderer_;
  const FrameSink& sink_;
  FeaturePerturbation perturbation_;
  std::vector<std::unique_ptr<ImageEffect>> image_effects_;   // the active ones, in order
  Vector6d carried_twist_E_ = Vector6d::Zero();   // the twist carried out last (motion blur)
  std::shared_ptr<World> world_;   // the scene's, from the model compiled once (World::Compiled)
  std::unique_ptr<Controller> law_;
  ObservationNeeds needs_;
  std::unique_ptr<Arm> arm_;
  std::function<Eigen::Isometry3d()> tool_pose_;   // X_WE: the arm's tool, or a free camera
  int substeps_ = 1;
  EpisodeRecord record_;
  StageTimes sum_;
  StageTimes* cycle_times_ = nullptr;   // the cycle being run, for Render
  Eigen::Isometry3d last_X_WE_ = Eigen::Isometry3d::Identity();
  // the generic metrics as the cycles go
  bool has_initial_error_ = false;
  double peak_v_ = 0, peak_w_ = 0;
  bool twist_commands_ = false;
  Clock::time_point wall_start_;
  Clock::time_point cycle_start_;   // of the cycle being run
  PhaseRun run_;
};

/// What a twist phase's perception found in one cycle's images: each camera's blobs, in
/// the law's order, and the images themselves (for the video and for a law that declares
/// images; empty when ideal), with each camera's depth where the law declares it.
struct BlobSight {
  int cameras = 2;
  std::vector<Blob> blobs[2];
  cv::Mat views[2];
  cv::Mat depth_m[2];
};

/// Gives observation o what the loop's law declares besides features: the sight's images,
/// its depth maps, and the scalar depth prior (observables.h). A scenario calls it on its
/// desired observation at the goal; the twist phase on every cycle's.
/// Throws std::logic_error when a declared image is missing (a scenario that did not render).
void AttachDeclared(const ServoLoop& loop, const BlobSight& sight, double depth_prior_m, StereoBlobObservation* o);

/// A phase whose law is a twist law (Controllers()): each cycle the scenario's blob
/// observation and the believed calibration go to the law; its twist is carried out by
/// the arm. The goal is reached when every pixel error is below converged_px and every
/// angle error below converged_deg; divergence watches the RMS pixel error.
/// The scenario says what it sees (SeeBlobs) and what the law gets from it (Observation);
/// between the two the loop perturbs every blob (episode.perturbation), so that no
/// scenario can leave a perturbation out.
class TwistPhase : public ServoPhase {
 public:
  TwistPhase(std::string name, ServoLoop& loop, const Controller& law,
             const StereoBlobObservation& desired, const StereoCalibration& believed);
  /// This cycle's blobs as perception found them, or the end when it cannot.
  virtual MaybeEnd SeeBlobs(BlobSight* sight) = 0;
  /// The law's observation from the perturbed blobs, and the measurement the trace keeps.
  virtual StereoBlobObservation Observation(const BlobSight& sight, Measurement* m) = 0;

  Outcome<Measurement> Observe() final;
  LawStep Control(const Measurement& m) override;
  ArmCommand Apply(const LawStep& step) override;
  double divergence_floor() const override { return 1.0; }

  /// What the law sees on the observed cycle: the observation, the desired one, the
  /// believed calibration.
  const StereoBlobObservation& current() const { return current_; }
  const StereoBlobObservation& desired() const { return desired_; }
  const StereoCalibration& believed() const { return believed_; }

 protected:
  ServoLoop& loop_;
  const Controller& law_;
  const StereoBlobObservation& desired_;
  const StereoCalibration& believed_;
  StereoBlobObservation current_;
};

/// A phase whose law is a TCP-increment law (TcpServoLaws()): the scenario measures Q and
/// Q*, says the state Sv, the model Jacobian at Sv and how an increment moves the hand.
/// A fresh law each phase (a Broyden or constant Jacobian starts from this phase's J).
struct TcpPhaseHooks {
  std::function<Outcome<Measurement>(Eigen::VectorXd* Q_star)> measure;   // features = Q
  std::function<Eigen::VectorXd()> state;
  std::function<Eigen::MatrixXd(const Eigen::VectorXd& Sv)> jacobian;
  std::function<ArmCommand(const Eigen::VectorXd& Sv, const Eigen::VectorXd& C)> apply;
  std::vector<bool> rotational;   // which components of Sv are angles (for the clipping)
};

class TcpIncrementPhase : public ServoPhase {
 public:
  TcpIncrementPhase(std::string name, ServoLoop& loop, TcpPhaseHooks hooks);
  Outcome<Measurement> Observe() override;
  LawStep Control(const Measurement& m) override;
  ArmCommand Apply(const LawStep& step) override;
  double divergence_floor() const override { return 10.0; }

  /// What the law sees on the observed cycle: Q (perturbed), Q*, the state Sv, the model
  /// Jacobian at Sv, which components of Sv are angles.
  const Eigen::VectorXd& Q() const { return Q_; }
  const Eigen::VectorXd& Q_star() const { return Q_star_; }
  const Eigen::VectorXd& Sv() const { return Sv_; }
  const Eigen::MatrixXd& J_model() const { return J_model_; }
  const std::vector<bool>& rotational() const { return hooks_.rotational; }

 private:
  ServoLoop& loop_;
  TcpPhaseHooks hooks_;
  std::unique_ptr<TcpServoLaw> law_;
  Eigen::VectorXd Q_, Q_star_, Sv_;
  Eigen::MatrixXd J_model_;
};

/// Each image's (u, v) from the eye-in-hand rig's stacked blob features, with θ in
/// degrees: features (u, v, θ) per blob, left camera then right.
Measurement BlobMeasurement(const StereoBlobObservation& current, const Eigen::VectorXd& desired_image_features);

}  // namespace servobench
