// The episode as a state machine (harness/episode.h): Reset, then one Step a cycle, is the
// episode RunEpisode runs; between Steps the phase's law is due except on a lost frame and
// in a scripted phase; Abort ends it with the judge still run; a scenario's chain of
// phases runs each in turn.

#include <gtest/gtest.h>

#include "harness/episode.h"
#include "harness/scenario.h"
#include "harness/servo_loop.h"

namespace servobench {
namespace {

EpisodeConfig IdealFreeCamera(const Json& perturbation = Json::object()) {
  return EpisodeConfigFromJson({{"scenario", "free_camera"},
                                {"seed", 5},
                                {"episode", {{"perception", "ideal"}, {"perturbation", perturbation}}}});
}

// the metrics and the trace's poses: what an episode did, timings left out
void ExpectSameEpisode(const EpisodeRecord& a, const EpisodeRecord& b) {
  EXPECT_EQ(a.metrics.reason, b.metrics.reason);
  EXPECT_EQ(a.metrics.iterations, b.metrics.iterations);
  EXPECT_EQ(a.metrics.values, b.metrics.values);
  EXPECT_EQ(a.metrics.task, b.metrics.task);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (size_t k = 0; k < a.trace.size(); ++k) {
    EXPECT_EQ(a.trace[k].p_WE, b.trace[k].p_WE) << "cycle " << k;
    EXPECT_EQ(a.trace[k].twist_E, b.trace[k].twist_E) << "cycle " << k;
  }
}

TEST(EpisodeStepsTest, EachStepIsOneCycleOfTheEpisodeRunEpisodeRuns) {
  const EpisodeConfig config = IdealFreeCamera();
  Episode episode(config, nullptr);
  episode.Reset();
  int steps = 0;
  while (!episode.done()) {
    ASSERT_TRUE(episode.law_due());   // every cycle of a servo asks its law, with nothing lost
    ASSERT_NE(episode.phase(), nullptr);
    episode.Step();
    ++steps;
    EXPECT_EQ(static_cast<int>(episode.loop().record().trace.size()), steps);
  }
  EXPECT_EQ(episode.phase(), nullptr);
  const EpisodeRecord stepped = episode.Finish();
  EXPECT_EQ(stepped.metrics.reason, "converged");
  EXPECT_EQ(stepped.metrics.iterations, steps);
  ExpectSameEpisode(stepped, RunEpisode(config, nullptr));
  EXPECT_THROW(episode.Step(), std::logic_error);     // not running any more
  EXPECT_THROW(episode.Finish(), std::logic_error);   // finished once
}

TEST(EpisodeStepsTest, ALostFrameAsksNoLaw) {
  Episode episode(IdealFreeCamera({{"dropout", 0.4}}), nullptr);
  episode.Reset();
  int due = 0, not_due = 0;
  while (!episode.done()) {
    (episode.law_due() ? due : not_due) += 1;
    episode.Step();
  }
  const EpisodeRecord r = episode.Finish();
  EXPECT_GT(not_due, 0);
  EXPECT_EQ(not_due, static_cast<int>(r.metrics.values.at("dropped_frames")));
  EXPECT_EQ(due + not_due, r.metrics.iterations);
}

TEST(EpisodeStepsTest, AbortEndsTheEpisodeWithItsReasonAndTheJudgeStillRuns) {
  Episode episode(IdealFreeCamera(), nullptr);
  episode.Reset();
  for (int k = 0; k < 3; ++k) episode.Step();
  episode.Abort({"controller_error", "stopped from outside"});
  EXPECT_TRUE(episode.done());
  episode.Abort({"error", "a second time"});   // no-op once ended
  const EpisodeRecord r = episode.Finish();
  EXPECT_EQ(r.metrics.reason, "controller_error");
  EXPECT_EQ(r.metrics.reason_detail, "stopped from outside");
  EXPECT_EQ(r.trace.size(), 3u);
  // the dots' judge measured the three cycles it had
  EXPECT_TRUE(r.metrics.values.count("final_position_error_mm"));
}

// two scripted phases of a few cycles each, then a metric from the second's continuation:
// each phase runs in turn, asks no law, and hands its cycles on
class TwoPhaseScenario : public Scenario {
 public:
  struct Params {
    template <typename V>
    void Describe(V&) {}
  };
  static constexpr CommandKind kCommand = CommandKind::kTcpIncrement;
  static constexpr const char* kDefaultController = "projection_jacobian";
  static constexpr bool kIdealPerception = true;
  static void LoopDefaults(LoopConfig* loop) { loop->perception = "ideal"; }
  static std::string GroupLabel(const Params&) { return ""; }
  static std::set<std::string> Labelled() { return {}; }
  static std::vector<SpecAxis> SpecAxes() { return {}; }
  static bool DrawsFromSeed(const Params&) { return false; }
  TwoPhaseScenario(const EpisodeConfig&, const Params&) {}

  // counts down `cycles` cycles, then its goal holds
  class Countdown : public ServoPhase {
   public:
    Countdown(std::string name, int cycles) : ServoPhase(std::move(name)), left_(cycles) {}
    Outcome<Measurement> Observe() override {
      Measurement m;
      m.features = m.error = Eigen::VectorXd::Constant(1, left_);
      m.units = {FeatureUnit::kOther};
      return m;
    }
    LawStep Control(const Measurement&) override {
      LawStep s;
      s.has_law = false;
      s.at_goal = --left_ <= 0;
      s.tcp_step = Eigen::VectorXd::Zero(1);
      return s;
    }
    ArmCommand Apply(const LawStep&) override { return ArmCommand{}; }
    double divergence_floor() const override { return 1; }
    int goal_cycles(const LoopConfig&) const override { return 1; }
    bool asks_law() const override { return false; }

   private:
    int left_;
  };

  Next Initialize(ServoLoop& loop) override {
    loop.LoadScene("free_camera");
    loop.UseToolPose([] { return Eigen::Isometry3d::Identity(); });
    return Then(std::make_unique<Countdown>("first", 3), [loop = &loop](int first) {
      return Then(std::make_unique<Countdown>("second", 2), [loop, first](int second) {
        loop->TaskMetric("cycles_both", first + second);
        return Done();
      });
    });
  }
};

TEST(EpisodeStepsTest, AScenariosPhasesRunInTurnThroughTheirContinuations) {
  if (!Scenarios().Has("test_two_phases")) {
    Scenarios().Register(ScenarioEntryFor<TwoPhaseScenario>(
        "test_two_phases", "test only", {Measured("cycles_both", "cycles", "both phases' cycles")}));
  }
  Episode episode(DefaultEpisodeConfig("test_two_phases"), nullptr);
  episode.Reset();
  std::vector<std::string> phases;
  while (!episode.done()) {
    EXPECT_FALSE(episode.law_due());   // scripted: no law
    phases.push_back(episode.phase()->name());
    episode.Step();
  }
  const EpisodeRecord r = episode.Finish();
  EXPECT_EQ(phases, (std::vector<std::string>{"first", "first", "first", "second", "second"}));
  EXPECT_EQ(r.metrics.reason, "converged");
  EXPECT_EQ(r.metrics.task.at("cycles_both"), 5);
  ExpectSameEpisode(r, RunEpisode(DefaultEpisodeConfig("test_two_phases"), nullptr));
}

// one countdown phase with a judge: it measures the phase as it ends, before the
// continuation when the goal is reached, and when the phase ends the episode (a timeout)
class JudgedPhaseScenario : public TwoPhaseScenario {
 public:
  JudgedPhaseScenario(const EpisodeConfig& c, const Params& p) : TwoPhaseScenario(c, p) {}
  Next Initialize(ServoLoop& loop) override {
    loop.LoadScene("free_camera");
    loop.UseToolPose([] { return Eigen::Isometry3d::Identity(); });
    return Then(
        std::make_unique<Countdown>("counted", 5),
        [loop = &loop](int) {
          // the judge ran first
          loop->TaskMetric("judged_before_then", loop->record().metrics.task.count("judged_cycles") ? 1 : 0);
          return Done();
        },
        [loop = &loop] { loop->TaskMetric("judged_cycles", loop->phase_cycles()); });
  }
};

TEST(EpisodeStepsTest, APhasesJudgeMeasuresItHoweverItEnds) {
  if (!Scenarios().Has("test_judged_phase")) {
    Scenarios().Register(ScenarioEntryFor<JudgedPhaseScenario>(
        "test_judged_phase", "test only",
        {Measured("judged_cycles", "cycles", "the phase's cycles when it ended"),
         Measured("judged_before_then", "1", "1 when the judge ran before the continuation")}));
  }
  const EpisodeRecord done = RunEpisode(DefaultEpisodeConfig("test_judged_phase"), nullptr);
  EXPECT_EQ(done.metrics.reason, "converged");
  EXPECT_EQ(done.metrics.task.at("judged_cycles"), 5);
  EXPECT_EQ(done.metrics.task.at("judged_before_then"), 1);
  EpisodeConfig short_of_cycles = DefaultEpisodeConfig("test_judged_phase");
  short_of_cycles.episode.max_cycles_per_phase = 3;
  const EpisodeRecord cut = RunEpisode(short_of_cycles, nullptr);
  EXPECT_EQ(cut.metrics.reason, "timeout");
  EXPECT_EQ(cut.metrics.task.at("judged_cycles"), 3);
  EXPECT_EQ(cut.metrics.task.count("judged_before_then"), 0u);
  // and an abort from outside judges the running phase too
  Episode aborted(DefaultEpisodeConfig("test_judged_phase"), nullptr);
  aborted.Reset();
  aborted.Step();
  aborted.Abort({"controller_error", "stopped"});
  EXPECT_EQ(aborted.Finish().metrics.task.at("judged_cycles"), 1);
}

}  // namespace
}  // namespace servobench
