// Whole episodes on rendered images: a short converging one for each controller, and
// failures that end with their reason; the scenario interface and the one loop.

#include "harness/episode.h"

#include <cmath>

#include <gtest/gtest.h>

#include "config/json_archive.h"
#include "harness/calibration.h"
#include "harness/scenario.h"
#include "harness/servo_loop.h"
#include "tests/harness/refused.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

EpisodeConfig Short(const std::string& controller) {
  return EpisodeConfigFromJson({{"scenario", "pliers"},
                                {"controller", {{"name", controller}, {"gains", std::vector<double>(6, 0.1)}}},
                                {"episode", {{"timeout_s", 20}}},
                                {"scenario_params",
                                 {{"calibration", "exact"},
                                  {"calibration_noise", ToJson(CalibrationPreset("exact"))},
                                  {"start", {{"rotation_deg", 15}, {"offset_E", {0.01, 0, -0.02}}}}}}});
}

// the configuration with one field changed, by its JSON path, re-resolved
EpisodeConfig With(const EpisodeConfig& c, const std::string& path, const std::string& value) {
  Json j = EpisodeConfigToJson(c);
  SetJsonPath(&j, path, value);
  return EpisodeConfigFromJson(j);
}

double Metric(const EpisodeRecord& r, const std::string& name) {
  const auto it = r.metrics.values.find(name);
  return it == r.metrics.values.end() ? NAN : it->second;
}

TEST(EpisodeTest, Blob2dConvergesOnRenderedImages) {
  const EpisodeRecord r = RunEpisode(Short("blob2d"), testing::SharedRenderer());
  const EpisodeMetrics& m = r.metrics;
  EXPECT_EQ(m.reason, "converged") << m.reason_detail;
  EXPECT_TRUE(m.converged);
  EXPECT_LT(Metric(r, "final_feature_error_px"), 1.0);
  EXPECT_LT(Metric(r, "final_position_error_mm"), 5.0);
  EXPECT_LT(Metric(r, "final_rotation_error_deg"), 1.0);
  EXPECT_GT(Metric(r, "initial_feature_error_px"), 10.0);
  EXPECT_EQ(static_cast<int>(r.trace.size()), m.iterations);
  EXPECT_EQ(Metric(r, "min_rank"), 6);
  EXPECT_GT(Metric(r, "path_length_m"), 0.01);
  // the trace ends at the goal images, pixels and degrees as the metrics say
  Eigen::VectorXd e = r.trace.back().image_error;
  double px = 0, deg = 0;
  for (int i = 0; i < e.size(); ++i) (i % 3 == 2 ? deg : px) = std::max(i % 3 == 2 ? deg : px, std::abs(e[i]));
  EXPECT_NEAR(px, Metric(r, "final_feature_error_px"), 1e-9);
  EXPECT_NEAR(deg, Metric(r, "final_feature_error_deg"), 1e-9);
  // blob2d's own error has θ in degrees too (its default angle unit): one unit per feature
  EXPECT_NEAR(r.trace.front().error[2], r.trace.front().image_error[2], 1e-9);
}

TEST(EpisodeTest, Blob3dConvergesOnRenderedImages) {
  const EpisodeConfig c = With(Short("blob3d"), "controller.gains", "[0.1, 0.1, 0.1, 0.05, 0.05, 0.05]");
  const EpisodeRecord r = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_LT(Metric(r, "final_position_error_mm"), 5.0);
}

TEST(EpisodeTest, SameConfigAndSeedGiveTheSameMetrics) {
  EpisodeConfig c = With(Short("blob2d"), "scenario_params.calibration_noise", ToJson(CalibrationPreset("coarse")).dump());
  c = With(c, "scenario_params.start.rotation_deg", "10");
  c = With(c, "episode.timeout_s", "3");
  const EpisodeRecord a = RunEpisode(c, testing::SharedRenderer());
  const EpisodeRecord b = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(a.metrics.iterations, b.metrics.iterations);
  EXPECT_EQ(a.metrics.values, b.metrics.values);
}

TEST(EpisodeTest, TargetOutOfViewEndsWithFeaturesLost) {
  const EpisodeConfig c = With(Short("blob2d"), "scenario_params.start.offset_E", "[0.25, 0, 0]");
  const EpisodeRecord r = RunEpisode(c, testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "features_lost");
  EXPECT_FALSE(r.metrics.converged);
  EXPECT_FALSE(r.metrics.reason_detail.empty());
}

TEST(EpisodeTest, TimeoutIsRecorded) {
  const EpisodeRecord r = RunEpisode(With(Short("blob2d"), "episode.timeout_s", "0.1"), testing::SharedRenderer());
  EXPECT_EQ(r.metrics.reason, "timeout");
  EXPECT_GE(r.metrics.sim_time_s, 0.1);
}

// ideal perception needs no renderer, converges like the rendered loop, and its goal
// features are the ground truth that rendered perception must match
TEST(EpisodeTest, IdealPerceptionIsTheGroundTruthOfRenderedPerception) {
  const EpisodeConfig c = With(Short("blob2d"), "episode.perception", "ideal");
  const EpisodeRecord ideal = RunEpisode(c, nullptr);
  EXPECT_EQ(ideal.metrics.reason, "converged") << ideal.metrics.reason_detail;
  EXPECT_LT(Metric(ideal, "final_position_error_mm"), 5.0);
  // only the goal images are needed
  const EpisodeConfig r = With(With(c, "episode.perception", "rendered"), "episode.timeout_s", "0.05");
  const EpisodeRecord rendered = RunEpisode(r, testing::SharedRenderer());
  const Json& a = rendered.details["desired"]["image_features"];
  const Json& b = ideal.details["desired"]["image_features"];
  ASSERT_EQ(a.size(), 12u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_LT(std::abs(a[i].get<double>() - b[i].get<double>()), 1.0) << i;   // px, and θ in degrees
  }
  EXPECT_THROW(With(c, "episode.perception", "psychic"), ConfigError);
  EXPECT_THROW(RunEpisode(With(c, "episode.perception", "rendered"), nullptr), ConfigError);
}

TEST(EpisodeTest, BadConfigurationsAreRefusedWithTheirPath) {
  const auto refused = testing::ExpectRefused;
  refused({{"scenario", "kitchen"}}, "$.scenario: unknown scenario 'kitchen'");
  refused({{"scenario", "pliers"}}, "$.controller.name: scenario pliers needs a twist law");
  refused({{"controller", {{"name", "pid"}}}}, "unknown controller 'pid' (known: blob2d, blob3d");
  refused({{"controller", {{"name", "blob2d"}}}, {"scenario_params", {{"start", {{"rotation_deg", 120}}}}}},
          "$.scenario_params.start.rotation_deg: 120 is out of range [0, 90]");
  refused({{"controller", {{"name", "blob2d"}}}, {"scenario_params", {{"start", {{"rotation_deg", "x"}}}}}},
          "$.scenario_params.start.rotation_deg: expected a number");
  refused({{"controller", {{"name", "blob2d"}}}, {"episode", {{"colour", 1}}}}, "$.episode.colour: unknown key");
  refused({{"scenario", "optical_axis"}, {"episode", {{"perception", "ideal"}}}}, "has no ideal perception");
  // the renderer is 320x240
  EXPECT_THROW(RunEpisode(With(Short("blob2d"), "episode.width", "640"), testing::SharedRenderer()), ConfigError);
}

TEST(EpisodeTest, TheConfigurationRoundTripsThroughItsJson) {
  const EpisodeConfig c = With(Short("blob2d"), "controller.angle_unit", "rad");
  const EpisodeConfig back = EpisodeConfigFromJson(EpisodeConfigToJson(c));
  EXPECT_EQ(EpisodeConfigToJson(back), EpisodeConfigToJson(c));
  EXPECT_EQ(back.controller.params["angle_unit"], "rad");
}

TEST(EpisodeTest, GroupKeysNameTheLawItsNonDefaultParametersAndTheScenariosGroup) {
  EXPECT_EQ(GroupKey(Short("blob2d")), "blob2d gains=0.1 calibration=exact");
  EXPECT_EQ(GroupKey(With(Short("blob2d"), "controller.angle_unit", "rad")),
            "blob2d[angle_unit=rad] gains=0.1 calibration=exact");
  EXPECT_EQ(GroupKey(With(Short("blob3d"), "controller.gains", "[0.1, 0.1, 0.1, 0.05, 0.05, 0.05]")),
            "blob3d gains=0.1,0.1,0.1,0.05,0.05,0.05 calibration=exact");
  // any other parameter that differs from its default splits the group; a preset's name
  // over other noise says how the noise differs
  EXPECT_EQ(GroupKey(With(Short("blob2d"), "scenario_params.goal_distance_m", "0.25")),
            "blob2d gains=0.1 calibration=exact goal_distance_m=0.25");
  EXPECT_EQ(GroupKey(With(Short("blob2d"), "scenario_params.calibration_noise.principal_px", "4")),
            "blob2d gains=0.1 calibration=exact[principal_px=4]");
  // the start is not part of the group: episodes of one group differ by their starts
  EXPECT_EQ(GroupKey(With(Short("blob2d"), "scenario_params.start.rotation_deg", "30")), GroupKey(Short("blob2d")));
  EXPECT_EQ(GroupKey(DefaultEpisodeConfig("peg_in_hole")),
            "projection_jacobian[s=0.5,eta=0.5] peg=cylinder head=0,0.684,0.085,1");
  EXPECT_EQ(GroupKey(With(DefaultEpisodeConfig("optical_axis"), "controller.max_step_m", "0.01")),
            "projection_jacobian[s=0.5,eta=0.5,max_step_m=0.01] peg=cylinder head=0,0.684,0.085,1");
}

// a scenario whose measurement throws what ProjectWithMatrix throws for a point behind
// the camera: the loop ends the episode with a reason instead of letting it escape
class ThrowingScenario : public Scenario {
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
  ThrowingScenario(const EpisodeConfig& config, const Params&) : config_(config) {}
  Next Initialize(ServoLoop& loop) override {
    loop.LoadScene("pliers");
    ArmConfig arm;
    arm.tool_site = "eye_in_hand_E";
    loop.MakeArm(arm);
    TcpPhaseHooks hooks;
    hooks.measure = [this](Eigen::VectorXd* Q_star) -> Outcome<Measurement> {
      if (!nan_) throw std::domain_error("projection: the point is not in front of the camera");
      // a measurement that came out NaN: the loop must end the episode, not command it
      *Q_star = Eigen::Vector2d::Zero();
      Measurement m;
      m.features = Eigen::Vector2d(NAN, 1);
      m.units = {FeatureUnit::kPixel, FeatureUnit::kPixel};
      return m;
    };
    hooks.state = [] { return Eigen::VectorXd(Eigen::Vector2d::Zero()); };
    hooks.jacobian = [](const Eigen::VectorXd&) { return Eigen::MatrixXd(Eigen::Matrix2d::Identity()); };
    hooks.apply = [](const Eigen::VectorXd&, const Eigen::VectorXd&) { return ArmCommand{}; };
    return Then(std::make_unique<TcpIncrementPhase>("measure", loop, hooks), [](int) { return Done(); });
  }

  static inline bool nan_ = false;

 private:
  const EpisodeConfig& config_;
};

TEST(EpisodeTest, AnExceptionInsideAMeasurementEndsTheEpisodeWithAReason) {
  if (!Scenarios().Has("test_throwing")) {
    Scenarios().Register(ScenarioEntryFor<ThrowingScenario>("test_throwing", "test only"));
  }
  const EpisodeRecord r = RunEpisode(DefaultEpisodeConfig("test_throwing"), nullptr);
  EXPECT_EQ(r.metrics.reason, "features_lost");
  EXPECT_NE(r.metrics.reason_detail.find("measure: projection: the point is not in front"), std::string::npos)
      << r.metrics.reason_detail;
  // nothing was measured: no feature metrics, not zeros
  EXPECT_EQ(r.metrics.values.count("final_feature_error_px"), 0u);
  // a NaN measurement ends it as diverged, its cycle in the trace
  ThrowingScenario::nan_ = true;
  const EpisodeRecord n = RunEpisode(DefaultEpisodeConfig("test_throwing"), nullptr);
  ThrowingScenario::nan_ = false;
  EXPECT_EQ(n.metrics.reason, "diverged");
  EXPECT_NE(n.metrics.reason_detail.find("NaN"), std::string::npos) << n.metrics.reason_detail;
  EXPECT_EQ(n.trace.size(), 1u);
}

}  // namespace
}  // namespace servobench
