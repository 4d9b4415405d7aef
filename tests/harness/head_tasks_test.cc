// The scenarios of Pauli et al. on rendered images, judged against the scene's truth: the
// optical axis within 1° of the camera's, inspection's choice of hole, and short insertion
// episodes of both pegs into their holes in the contact simulation.

#include "harness/episode.h"

#include <cmath>

#include <gtest/gtest.h>

#include "harness/renderer.h"
#include "tests/harness/refused.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

Renderer& HeadRenderer(const EpisodeConfig& c) {
  return testing::SharedRenderer({c.episode.width, c.episode.height, false, c.episode.multisamples});
}

// a head scenario at its defaults with scenario parameters and loop settings given
EpisodeConfig Head(const std::string& scenario, const Json& params = Json::object(),
                   const Json& episode = Json::object()) {
  return EpisodeConfigFromJson({{"scenario", scenario}, {"scenario_params", params}, {"episode", episode}});
}

double Task(const EpisodeRecord& r, const std::string& name) {
  const auto it = r.metrics.task.find(name);
  return it == r.metrics.task.end() ? NAN : it->second;
}

TEST(HeadTasksTest, TheOpticalAxisIsEstimatedWithinADegree) {
  // 640 x 480: enough for the axis, and quicker
  const EpisodeConfig c = Head("optical_axis", Json::object(), {{"width", 640}, {"height", 480}});
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  // what a head scenario does not measure is absent from its record, never 0
  for (const char* absent : {"final_position_error_mm", "final_rotation_error_deg", "image_straightness",
                             "peak_linear_velocity_mps", "final_feature_error_deg"}) {
    EXPECT_EQ(r.metrics.values.count(absent), 0u) << absent;
  }
  EXPECT_EQ(r.metrics.values.count("final_feature_error_px"), 1u);
  EXPECT_EQ(r.metrics.values.at("min_rank"), 2);   // the 2x2 Jacobian of §4
  for (const char* side : {"left", "right"}) {
    EXPECT_LT(Task(r, std::string("axis_angle_deg_") + side), 1.0) << side;
    // the true camera centre lies within a few millimetres of the estimated line
    EXPECT_LT(Task(r, std::string("axis_distance_mm_") + side), 5.0) << side;
    // the servo did move the tip: from its start 10 cm off the axis in each plane
    EXPECT_GT(Task(r, std::string("cycles_") + side + "_near"), 4) << side;
    // the DLT from 27 hand-tip sightings reprojects them within a pixel
    EXPECT_LT(Task(r, std::string("calibration_rms_px_") + side), 1.0) << side;
  }
  ASSERT_TRUE(r.details.contains("projection"));
  EXPECT_EQ(r.details["projection"]["left"]["estimated"].size(), 3u);
  // every cycle's measurement in the trace, ending at the image centre
  const CycleRecord& last = r.trace.back();
  EXPECT_EQ(last.phase, "right_far");
  EXPECT_LT((last.image_features - Eigen::Vector2d(319.5, 239.5)).norm(), 1.0);
}

TEST(HeadTasksTest, ACylinderIsInsertedIntoTheRoundHole) {
  // no inspection: a short episode
  const EpisodeConfig c = Head("peg_in_hole", {{"peg", "cylinder"}, {"hole", "circle"}});
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_EQ(Task(r, "inserted"), 1);
  EXPECT_GE(Task(r, "insert_depth_mm"), 1e3 * c.scenario_params["insert_depth_m"].get<double>() - 1);
  EXPECT_LT(Task(r, "lateral_misalignment_mm"), 1.5);   // 2 mm clearance a side
  EXPECT_EQ(Task(r, "insert_peak_force_n"), 0);          // a fit that never touches its walls
  EXPECT_EQ(Task(r, "jammed"), 0);
  EXPECT_LT(Task(r, "angular_misalignment_deg"), 2.0);
  EXPECT_EQ(r.metrics.task_labels.at("peg_in_hole"), "circle");
  // the tangent points the servo used agree with the projected true circles
  EXPECT_LT(Task(r, "peg_tangent_error_px_left"), 1.0);
  EXPECT_LT(Task(r, "goal_error_px_left"), 1.0);
  // each servo cycle measured both cameras in windows around the peg, none cut
  ASSERT_TRUE(r.details.contains("views"));
  EXPECT_GE(r.details["views"]["windows"].get<int>(), 2 * (Task(r, "cycles_approach") + Task(r, "cycles_align")));
  EXPECT_EQ(r.details["views"]["window_fallbacks"].get<int>(), 0);
  // the insertion is a phase of the loop: traced, 2 mm down a cycle, its depth in the trace
  std::vector<const CycleRecord*> insert;
  for (const CycleRecord& k : r.trace) {
    if (k.phase == "insert") insert.push_back(&k);
  }
  ASSERT_EQ(static_cast<int>(insert.size()), Task(r, "cycles_insert") + 1);   // the last observes only
  for (size_t i = 0; i < insert.size(); ++i) {
    EXPECT_NEAR(insert[i]->image_features[0], std::min(2.0 * i, 1e3 * c.scenario_params["insert_depth_m"].get<double>() + 4),
                1e-9);
  }
  EXPECT_LT(insert.back()->p_WE.z(), insert.front()->p_WE.z() - 0.015);   // the hand went down with it
  EXPECT_EQ(r.metrics.iterations, static_cast<int>(r.trace.size()));
}

// An alignment that runs out of time still says where it left the peg (its phase's judge,
// harness/servo_loop.h's Next::judge): the same metrics a converged alignment measures,
// taken when the episode ends in it
TEST(HeadTasksTest, AnAlignmentThatTimesOutStillMeasuresWhereItLeftThePeg) {
  const EpisodeConfig c = Head("peg_in_hole", {{"peg", "cylinder"}, {"hole", "circle"}});
  const EpisodeRecord full = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(full.metrics.reason, "converged") << full.metrics.reason_detail;
  // the simulated time of the alignment's third cycle: the episode's timeout
  double at = 0;
  int seen = 0;
  for (const CycleRecord& k : full.trace) {
    if (k.phase == "align" && ++seen == 3) at = k.t_s;
  }
  ASSERT_GT(at, 0);
  EpisodeConfig short_of_time = c;
  short_of_time.episode.timeout_s = at;
  const EpisodeRecord cut = RunEpisode(short_of_time, HeadRenderer(short_of_time));
  EXPECT_EQ(cut.metrics.reason, "timeout");
  EXPECT_EQ(cut.metrics.reason_detail.rfind("align: ", 0), 0u) << cut.metrics.reason_detail;
  for (const char* metric : {"aligned_lateral_mm", "aligned_height_mm", "peg_tangent_error_px_left", "goal_error_px_right"}) {
    EXPECT_TRUE(std::isfinite(Task(cut, metric))) << metric;
    EXPECT_TRUE(std::isfinite(Task(full, metric))) << metric;
  }
  // not yet aligned: higher above the hole than the converged alignment left it
  EXPECT_GT(Task(cut, "aligned_height_mm"), Task(full, "aligned_height_mm"));
  EXPECT_TRUE(std::isnan(Task(cut, "cycles_align")));   // it never finished
  EXPECT_TRUE(std::isnan(Task(cut, "inserted")));       // nor was the peg inserted
}

TEST(HeadTasksTest, ACuboidIsTurnedAndInsertedIntoTheRectangularHole) {
  const EpisodeConfig c = Head("peg_in_hole", {{"peg", "cuboid"}, {"hole", "rectangle"}, {"insert_start_yaw_deg", 12}});
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_EQ(Task(r, "inserted"), 1);
  EXPECT_LT(Task(r, "yaw_misalignment_deg"), 2.0);      // from 12°
  EXPECT_LT(Task(r, "lateral_misalignment_mm"), 2.0);
  ASSERT_TRUE(r.details.contains("views"));
  EXPECT_GT(r.details["views"]["windows"].get<int>(), r.details["views"]["whole"].get<int>());
}

TEST(HeadTasksTest, InspectionPicksTheRectangleForTheCuboid) {
  // another start on the axis and another roll
  const EpisodeConfig c = Head("inspection", {{"peg", "cuboid"}, {"start", {{"sampled", true}, {"seed", 3}}}});
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_EQ(r.metrics.task_labels.at("chosen_hole"), "rectangle");
  // nearer the rectangle than any other hole by a margin
  for (const char* other : {"circle", "square", "cross"}) {
    EXPECT_LT(Task(r, "shape_distance_rectangle"), 0.7 * Task(r, std::string("shape_distance_") + other)) << other;
  }
  // the servos left the face square to the camera and level
  EXPECT_LT(std::abs(Task(r, "inspection_tilt_deg")), 1.0);
  EXPECT_LT(Task(r, "face_tilt_deg"), 1.0);
}

TEST(HeadTasksTest, BadHeadConfigurationsAreRefusedByName) {
  const auto refused = testing::ExpectRefused;
  refused({{"scenario", "peg_in_hole"}, {"scenario_params", {{"peg", "sphere"}}}}, "$.scenario_params.peg: unknown value 'sphere'");
  refused({{"scenario", "peg_in_hole"}, {"controller", {{"name", "newton"}}}}, "unknown TCP servo law 'newton'");
  refused({{"scenario", "optical_axis"}, {"episode", {{"perception", "ideal"}}}}, "has no ideal perception");
  refused({{"scenario", "juggling"}}, "unknown scenario 'juggling'");
  refused({{"scenario", "inspection"}, {"scenario_params", {{"head", {{"zoom", 9}}}}}}, "$.scenario_params.head.zoom: 9 is out of range [0.5, 4]");
}

}  // namespace
}  // namespace servobench
