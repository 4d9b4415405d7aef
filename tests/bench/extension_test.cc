// A law registered from a test file (not the project's), with a parameter of its own, reaches sweep
// specs, records and summary group keys through its description alone: nothing else is
// edited. (Sweep workers are forked from this process, so they know the law too.)

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "bench/summary.h"
#include "bench/sweep.h"
#include "bench/sweep_spec.h"
#include "controllers/blob3d.h"
#include "controllers/registry.h"
#include "harness/errors.h"

namespace servobench {
namespace {
namespace fs = std::filesystem;

// blob3d with its twist scaled by a parameter of its own (L / scale ⇒ twist × scale)
class ScaledBlob3d : public Blob3dController {
 public:
  struct Params : TwistLawParams {
    double scale = 1;
    template <typename V>
    void Describe(V& v) {
      TwistLawParams::Describe(v);
      v("scale", scale, "the twist's scale factor (L divided by it); (0, 1]");
    }
  };
  ScaledBlob3d(const Params& p, double period) : Blob3dController(p, period), scale_(p.scale) {}
  Eigen::MatrixXd InteractionMatrix(const StereoBlobObservation& o, const StereoCalibration& c) const override {
    return Blob3dController::InteractionMatrix(o, c) / scale_;
  }

 private:
  double scale_;
};

void RegisterOnce() {
  if (!Controllers().Has("test_scaled_blob3d")) {
    Controllers().Register(LawEntryFor<ScaledBlob3d>("test_scaled_blob3d", "test only: blob3d, twist scaled"));
  }
}

constexpr const char* kSpec = R"({
  "format": 1, "name": "extension",
  "controllers": [{"name": "test_scaled_blob3d", "gains": [[0.1, 0.1, 0.1, 0.05, 0.05, 0.05]], "scale": [0.5, 1]}],
  "calibration": ["exact"],
  "start": {"poses": [{"rotation_deg": 15}]},
  "episode": {"timeout_s": 20, "perception": "ideal"}
})";

TEST(ExtensionTest, ATestOnlyLawsParameterReachesSpecsRecordsAndGroupKeys) {
  RegisterOnce();
  const fs::path dir = fs::path(::testing::TempDir()) / "extension";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "spec.json") << kSpec;

  const SweepSpec spec = LoadSweepSpec((dir / "spec.json").string(), CodeVersion());
  ASSERT_EQ(spec.episodes.size(), 2u);
  EXPECT_EQ(spec.episodes[0].config.controller.params["scale"], 0.5);
  EXPECT_EQ(GroupKey(spec.episodes[0].config), "test_scaled_blob3d[scale=0.5] gains=0.1,0.1,0.1,0.05,0.05,0.05 calibration=exact");
  EXPECT_EQ(GroupKey(spec.episodes[1].config), "test_scaled_blob3d gains=0.1,0.1,0.1,0.05,0.05,0.05 calibration=exact");

  SweepOptions options;
  options.spec = (dir / "spec.json").string();
  options.out_dir = (dir / "out").string();
  options.jobs = 1;
  options.quiet = true;
  RunSweep(options);
  std::ifstream in(dir / "out" / "summary.json");
  const Json summary = Json::parse(in);
  ASSERT_EQ(summary["groups"].size(), 2u);
  const Json& half = summary["groups"][0];
  const Json& full = summary["groups"][1];
  EXPECT_EQ(half["parameters"]["scale"], 0.5);
  EXPECT_EQ(half["converged"], 1);
  EXPECT_EQ(full["converged"], 1);
  // the parameter acted: half the twist takes about twice the cycles
  const double ratio = half["iterations"]["median"].get<double>() / full["iterations"]["median"].get<double>();
  EXPECT_GT(ratio, 1.6);
  EXPECT_LT(ratio, 2.4);
  // and its record carries it
  for (const auto& e : fs::directory_iterator(dir / "out" / "episodes")) {
    std::ifstream r(e.path());
    EXPECT_TRUE(Json::parse(r)["config"]["controller"].contains("scale"));
  }
}

TEST(ExtensionTest, ALawsParameterIsCheckedWhereTheSpecGivesIt) {
  RegisterOnce();
  Json j = Json::parse(kSpec);
  j["controllers"][0]["scale"] = {0.5, 3};
  try {
    ParseSweepSpec(j, CodeVersion());
    FAIL() << "scale 3 was taken";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("$.controllers[0].scale[1]: $.controller.scale: 3 is out of range (0, 1]"), std::string::npos)
        << e.what();
  }
}

// a spec's scenario parameters are checked together, as its episodes have them: the
// poster's side set to fit dots set larger than the default side allows is accepted; a law
// that can work only on some of the scenario's parameters (moments_ibvs, on the irregular
// dots) is checked on the spec's, and refused where a variant does not allow it
TEST(ExtensionTest, ScenarioParametersAreCheckedTogetherAndTheLawOnThem) {
  Json j = {{"format", 1},
            {"scenario", "poster"},
            {"controllers", {{{"name", "moments_ibvs"}, {"gains", {0.1}}}}},
            {"side_m", 0.5},
            {"target", {{"layout", "irregular"}, {"side_m", 0.25}, {"radius_m", 0.03}}}};
  EXPECT_EQ(ParseSweepSpec(j, CodeVersion()).episodes.size(), 1u);
  auto refusal = [](const Json& spec) {
    try {
      ParseSweepSpec(spec, CodeVersion());
      return std::string();
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
  };
  Json small = j;
  small["side_m"] = 0.4;   // alone valid, but not for these dots
  EXPECT_NE(refusal(small).find("smaller than the dots' extent"), std::string::npos) << refusal(small);
  Json both = j;
  both["target"] = Json::array({j["target"], {{"layout", "polygon"}}});
  EXPECT_NE(refusal(both).find("moments_ibvs cannot work on scenario poster"), std::string::npos) << refusal(both);
}

// the embedded default spec is a sweep spec, not only JSON: it expands into the 120
// distinct episodes docs/sweeps.md describes (144 in the product: 2 laws x 6 gains x 2
// calibrations x 2 perturbations x 3 seeds; the 24 repeats of exact calibration without
// perturbation under other seeds collapsed — the perturbation's noise draws from the seed)
TEST(ExtensionTest, TheDefaultSpecExpandsAsASweepSpec) {
  const SweepSpec spec = ParseSweepSpec(Json::parse(DefaultSweepSpec()), CodeVersion());
  EXPECT_EQ(spec.episodes.size(), 120u);
  EXPECT_EQ(spec.collapsed, 24);
  EXPECT_EQ(spec.name, "cervera-2d-vs-3d");
  std::set<std::string> groups, ids;
  for (const SweepEpisode& e : spec.episodes) {
    groups.insert(GroupKey(e.config));
    ids.insert(e.id);
  }
  EXPECT_EQ(groups.size(), 48u);   // 2 laws x 6 gains x 2 calibrations x 2 perturbations
  EXPECT_EQ(ids.size(), 120u);
}

// the perturbation axis multiplies the episodes, names its groups, pairs the laws' episodes
// under one perturbation, and refuses a bad entry by its path
TEST(ExtensionTest, ThePerturbationAxisSweepsEveryScenario) {
  Json j = {{"format", 1},
            {"scenario", "free_camera"},
            {"controllers", {{{"name", "point_ibvs"}, {"gains", {0.1}}}, {{"name", "pbvs"}, {"gains", {0.1}}}}},
            {"perturbation", {Json::object(), {{"latency_cycles", 2}}, {{"pixel_noise_px", 0.5}}}},
            {"repetitions", 2}};
  const SweepSpec spec = ParseSweepSpec(j, CodeVersion());
  // per law: none and latency draw nothing from the seed (one each), the noise two
  ASSERT_EQ(spec.episodes.size(), 8u);
  std::map<int, std::set<std::string>> by_setting;
  std::set<std::string> groups;
  for (const SweepEpisode& e : spec.episodes) {
    groups.insert(e.group_key);
    by_setting[e.setting].insert(e.config.controller.name + " " + ToJson(e.config.episode.perturbation).dump());
  }
  EXPECT_EQ(groups.size(), 6u);
  EXPECT_TRUE(groups.count("pbvs gains=0.1 camera=mono calibration=exact perturbation[latency_cycles=2]")) << *groups.begin();
  for (const auto& [setting, laws] : by_setting) {
    EXPECT_EQ(laws.size(), 2u) << setting;   // both laws, and the same perturbation
    std::set<std::string> perturbations;
    for (const std::string& l : laws) perturbations.insert(l.substr(l.find(' ')));
    EXPECT_EQ(perturbations.size(), 1u) << setting;
  }
  j["perturbation"][1] = {{"latency_cycles", -1}};
  try {
    ParseSweepSpec(j, CodeVersion());
    ADD_FAILURE() << "a negative latency was accepted";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("$.perturbation[1]"), std::string::npos) << e.what();
  }
}

// n counts distinct episodes: a repetition whose seed draws nothing is the same episode
TEST(ExtensionTest, RepeatsOfAnEpisodeAreCollapsedAndSharedNoiseIsSaid) {
  const Json twice = {{"format", 1},
                      {"controllers", {{{"name", "blob2d"}, {"gains", {0.1}}}}},
                      {"calibration", {"exact", "coarse"}},
                      {"start", {{"poses", {{{"rotation_deg", 10}}}}}},
                      {"repetitions", 3}};
  const SweepSpec spec = ParseSweepSpec(twice, CodeVersion());
  EXPECT_EQ(spec.episodes.size(), 4u);   // exact once, coarse under each of 3 seeds
  EXPECT_EQ(spec.collapsed, 2);
  ASSERT_EQ(spec.warnings.size(), 1u);
  EXPECT_NE(spec.warnings[0].find("2 of the spec's 6 episodes repeat another"), std::string::npos) << spec.warnings[0];
  // three sampled starts under one seed share one noise draw: said so
  Json sampled = twice;
  sampled["calibration"] = {"coarse"};
  sampled["start"] = {{"sampled", {{"count", 3}}}};
  sampled["repetitions"] = 1;
  const SweepSpec shared = ParseSweepSpec(sampled, CodeVersion());
  EXPECT_EQ(shared.episodes.size(), 3u);
  ASSERT_EQ(shared.warnings.size(), 1u);
  EXPECT_NE(shared.warnings[0].find("every sampled start shares one calibration-noise draw"), std::string::npos);
  // the head scenarios' seed draws nothing: repetitions of a fixed start are one episode
  const Json head = {{"format", 1}, {"scenario", "optical_axis"},
                     {"controllers", {{{"name", "projection_jacobian"}}}}, {"repetitions", 3}};
  EXPECT_EQ(ParseSweepSpec(head, CodeVersion()).episodes.size(), 1u);
  // with sampled starts each repetition is a start of its own
  Json head_sampled = head;
  head_sampled["start"] = {{"sampled", {{"count", 1}}}};
  EXPECT_EQ(ParseSweepSpec(head_sampled, CodeVersion()).episodes.size(), 3u);
}

}  // namespace
}  // namespace servobench
