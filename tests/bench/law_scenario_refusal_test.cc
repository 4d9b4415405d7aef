// A law and scenario that cannot work together are refused before any episode runs, with
// one line naming both and why (controllers/observables.h): a stereo law or stereo depth on
// one camera, a pose from three dots, point laws on the pliers' two blobs, blob laws on
// discs that have no axis. What can work is not refused. From the command line: exit 2,
// one line, nothing written.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "harness/episode.h"
#include "tests/bench/cli.h"

namespace servobench {
namespace {

using servobench_test::ScratchDir;
using servobench_test::Servobench;

// "" when accepted, else the refusal
std::string Refusal(const std::string& scenario, const Json& controller, const Json& params = Json::object()) {
  try {
    EpisodeConfigFromJson({{"scenario", scenario}, {"controller", controller}, {"scenario_params", params}});
    return "";
  } catch (const ConfigError& e) {
    return e.what();
  }
}

TEST(LawScenarioRefusalTest, WhatCannotWorkIsRefusedNamingTheLawTheScenarioAndWhy) {
  const Json mono = {{"camera", "mono"}}, stereo = {{"camera", "stereo"}};
  struct Case {
    std::string scenario;
    Json controller, params;
    std::string why;
  };
  const Case cases[] = {
      {"free_camera", {{"name", "point_ibvs"}, {"cameras", "stereo"}}, mono, "cameras=stereo needs two cameras"},
      {"free_camera", {{"name", "point_ibvs"}, {"depth", "stereo"}}, mono, "depth=stereo needs two cameras"},
      {"free_camera", {{"name", "partitioned"}, {"depth", "stereo"}}, mono, "depth=stereo needs two cameras"},
      {"free_camera", {{"name", "pbvs"}, {"cameras", "stereo"}}, mono, "cameras=stereo needs two cameras"},
      {"dots", {{"name", "pbvs"}}, {{"target", {{"count", 3}}}}, "needs 4 or more points; the scenario gives 3"},
      {"free_camera", {{"name", "blob3d"}}, mono, "blob3d is a stereo law"},
      {"free_camera", {{"name", "blob2d"}}, stereo, "blob2d needs oriented blobs"},
      {"pliers", {{"name", "point_ibvs"}}, Json::object(), "needs 3 or more image points; the scenario gives 2"},
      {"pliers", {{"name", "pbvs"}}, Json::object(), "needs the target's model"},
      {"pliers", {{"name", "point_ibvs"}, {"depth", "truth"}}, Json::object(), "needs 3 or more image points"},
      {"poster", {{"name", "photometric"}, {"cameras", "stereo"}}, mono, "cameras=stereo needs two cameras"},
      {"poster", {{"name", "feature_ibvs"}, {"cameras", "stereo"}}, mono, "cameras=stereo needs two cameras"},
      {"pliers", {{"name", "feature_ibvs"}}, Json::object(), "model=homography needs a planar target"},
      {"clutter", {{"name", "feature_ibvs"}}, Json::object(), "model=homography needs a planar target"},
      {"free_camera", {{"name", "moments_ibvs"}}, mono, "the dots lie on a regular polygon"},
      {"poster", {{"name", "moments_ibvs"}}, mono, "use target.layout irregular"},
      {"pliers", {{"name", "moments_ibvs"}}, Json::object(), "image moments of fewer than 3 dots"},
      {"free_camera", {{"name", "moments_ibvs"}, {"cameras", "stereo"}}, {{"camera", "mono"}, {"target", {{"layout", "irregular"}}}},
       "cameras=stereo needs two cameras"},
  };
  for (const Case& c : cases) {
    const std::string refusal = Refusal(c.scenario, c.controller, c.params);
    const std::string name = c.controller["name"];
    EXPECT_NE(refusal.find(name + " cannot work on scenario " + c.scenario), std::string::npos)
        << c.scenario << " " << c.controller.dump() << ": " << refusal;
    EXPECT_NE(refusal.find(c.why), std::string::npos) << c.scenario << " " << c.controller.dump() << ": " << refusal;
  }
}

TEST(LawScenarioRefusalTest, WhatCanWorkIsNotRefused) {
  EXPECT_EQ(Refusal("free_camera", {{"name", "point_ibvs"}, {"cameras", "stereo"}}, {{"camera", "stereo"}}), "");
  EXPECT_EQ(Refusal("free_camera", {{"name", "pbvs"}}), "");
  EXPECT_EQ(Refusal("free_camera", {{"name", "pbvs"}, {"cameras", "stereo"}}, {{"camera", "stereo"}}), "");
  EXPECT_EQ(Refusal("dots", {{"name", "point_ibvs"}}, {{"target", {{"count", 3}}}}), "");
  EXPECT_EQ(Refusal("dots", {{"name", "partitioned"}, {"depth", "stereo"}}), "");
  EXPECT_EQ(Refusal("pliers", {{"name", "blob2d"}}), "");
  EXPECT_EQ(Refusal("pliers", {{"name", "blob3d"}}), "");
  EXPECT_EQ(Refusal("pliers", {{"name", "feature_ibvs"}, {"model", "fundamental"}}), "");
  EXPECT_EQ(Refusal("clutter", {{"name", "feature_ibvs"}, {"model", "fundamental"}}), "");
  EXPECT_EQ(Refusal("poster", {{"name", "feature_ibvs"}}), "");
  EXPECT_EQ(Refusal("poster", {{"name", "feature_ibvs"}, {"cameras", "stereo"}, {"depth", "stereo"}},
                    {{"camera", "stereo"}}),
            "");
  EXPECT_EQ(Refusal("poster", {{"name", "photometric"}, {"cameras", "stereo"}}, {{"camera", "stereo"}}), "");
  const Json irregular = {{"layout", "irregular"}};
  EXPECT_EQ(Refusal("free_camera", {{"name", "moments_ibvs"}}, {{"target", irregular}}), "");
  EXPECT_EQ(Refusal("dots", {{"name", "moments_ibvs"}, {"cameras", "stereo"}, {"moments", "regions"}}, {{"target", irregular}}), "");
  EXPECT_EQ(Refusal("poster", {{"name", "moments_ibvs"}, {"depth", "truth"}}, {{"target", irregular}}), "");
  // a law in another process states nothing: it is never refused
  EXPECT_EQ(Refusal("free_camera", {{"name", "external"}, {"command", "/bin/true"}}, {{"camera", "mono"}}), "");
}

TEST(LawScenarioRefusalTest, TheCommandLineRefusesInOneLineAndWritesNothing) {
  const std::filesystem::path dir = ScratchDir("refusal");
  const auto run = Servobench("run --scenario free_camera --controller blob3d --out " + (dir / "run.json").string());
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find("blob3d cannot work on scenario free_camera"), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "run.json"));

  // a sweep: refused before any episode runs, no folder made
  const std::filesystem::path spec = dir / "spec.json";
  std::ofstream(spec) << R"({"format": 1, "scenario": "dots", "controllers": [{"name": "point_ibvs", "gains": [0.5]},
      {"name": "pbvs", "gains": [0.5]}], "target": {"count": 3}, "episode": {"perception": "ideal"}})";
  const auto sweep = Servobench("sweep " + spec.string() + " --out " + (dir / "sweep").string());
  EXPECT_EQ(sweep.exit_code, 2) << sweep.err;
  EXPECT_NE(sweep.err.find("pbvs cannot work on scenario dots"), std::string::npos) << sweep.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "sweep"));
}

// an image law needs images, and an image perturbation an image: ideal perception renders none
TEST(LawScenarioRefusalTest, ImagesAreRefusedWhereNothingIsRendered) {
  auto refusal = [](const Json& controller, const Json& episode) {
    try {
      EpisodeConfigFromJson({{"scenario", "poster"}, {"controller", controller}, {"episode", episode}});
      return std::string();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
  };
  const Json ideal = {{"perception", "ideal"}};
  EXPECT_NE(refusal({{"name", "photometric"}}, ideal).find("photometric sees images, and ideal perception renders none"),
            std::string::npos);
  EXPECT_NE(refusal({{"name", "feature_ibvs"}}, ideal).find("ideal perception renders none"), std::string::npos);
  EXPECT_NE(refusal({{"name", "point_ibvs"}}, {{"perception", "ideal"}, {"perturbation", {{"image", {{"jpeg_quality", 50}}}}}})
                .find("perturbation.image: ideal perception renders no image"),
            std::string::npos);
  EXPECT_EQ(refusal({{"name", "point_ibvs"}}, ideal), "");
  // the regions' moments are measured on the rendered image; the points' centroids are
  // what ideal perception projects
  auto moments = [&](const char* which) {
    try {
      EpisodeConfigFromJson({{"scenario", "free_camera"},
                             {"controller", {{"name", "moments_ibvs"}, {"moments", which}}},
                             {"episode", ideal},
                             {"scenario_params", {{"target", {{"layout", "irregular"}}}}}});
      return std::string();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_NE(moments("regions").find("moments_ibvs sees the blobs' rendered regions, and ideal perception renders none"),
            std::string::npos)
      << moments("regions");
  EXPECT_EQ(moments("points"), "");
}

}  // namespace
}  // namespace servobench
