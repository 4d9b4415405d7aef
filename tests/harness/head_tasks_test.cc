// The scenarios of Pauli et al. on rendered images, judged against the scene's truth: the
// optical axis within 1° of the camera's, inspection's choice of hole, and short insertion
// episodes of both pegs into their holes in the contact simulation.

#include "harness/head_tasks.h"

#include <gtest/gtest.h>

#include "harness/renderer.h"
#include "tests/harness/shared_renderer.h"

namespace servobench {
namespace {

Renderer& HeadRenderer(const EpisodeConfig& c) {
  return testing::SharedRenderer({c.width, c.height, false, c.multisamples});
}

double Task(const EpisodeRecord& r, const std::string& name) {
  const auto it = r.metrics.task.find(name);
  return it == r.metrics.task.end() ? NAN : it->second;
}

TEST(HeadTasksTest, TheOpticalAxisIsEstimatedWithinADegree) {
  EpisodeConfig c = ScenarioDefaults("optical_axis");
  c.width = 640;   // enough for the axis, and quicker
  c.height = 480;
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  for (const char* side : {"left", "right"}) {
    EXPECT_LT(Task(r, std::string("axis_angle_deg_") + side), 1.0) << side;
    // the true camera centre lies within a few millimetres of the estimated line
    EXPECT_LT(Task(r, std::string("axis_distance_mm_") + side), 5.0) << side;
    // the servo did move the tip: from its start 10 cm off the axis in each plane
    EXPECT_GT(Task(r, std::string("cycles_") + side + "_near"), 4) << side;
    // the DLT from 27 hand-tip sightings reprojects them within a pixel
    EXPECT_LT(Task(r, std::string("calibration_rms_px_") + side), 1.0) << side;
  }
  ASSERT_TRUE(r.has_head_projection);
  // every cycle's measurement in the trace, ending at the image centre
  const CycleRecord& last = r.trace.back();
  EXPECT_EQ(last.phase, "right_far");
  EXPECT_LT((last.image_features - Eigen::Vector2d(319.5, 239.5)).norm(), 1.0);
}

TEST(HeadTasksTest, ACylinderIsInsertedIntoTheRoundHole) {
  EpisodeConfig c = ScenarioDefaults("peg_in_hole");
  c.head_task.peg = "cylinder";
  c.head_task.hole = "circle";   // no inspection: a short episode
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_EQ(Task(r, "inserted"), 1);
  EXPECT_GE(Task(r, "insert_depth_mm"), 1e3 * c.head_task.insert_depth_m - 1);
  EXPECT_LT(Task(r, "lateral_misalignment_mm"), 1.5);   // 2 mm clearance a side
  EXPECT_LT(Task(r, "angular_misalignment_deg"), 2.0);
  EXPECT_EQ(r.metrics.task_labels.at("peg_in_hole"), "circle");
  // the tangent points the servo used agree with the projected true circles
  EXPECT_LT(Task(r, "peg_tangent_error_px_left"), 1.0);
  EXPECT_LT(Task(r, "goal_error_px_left"), 1.0);
}

TEST(HeadTasksTest, ACuboidIsTurnedAndInsertedIntoTheRectangularHole) {
  EpisodeConfig c = ScenarioDefaults("peg_in_hole");
  c.head_task.peg = "cuboid";
  c.head_task.hole = "rectangle";
  c.head_task.insert_start_yaw_deg = 12;
  const EpisodeRecord r = RunEpisode(c, HeadRenderer(c));
  ASSERT_EQ(r.metrics.reason, "converged") << r.metrics.reason_detail;
  EXPECT_EQ(Task(r, "inserted"), 1);
  EXPECT_LT(Task(r, "yaw_misalignment_deg"), 2.0);      // from 12°
  EXPECT_LT(Task(r, "lateral_misalignment_mm"), 2.0);
}

TEST(HeadTasksTest, InspectionPicksTheRectangleForTheCuboid) {
  EpisodeConfig c = ScenarioDefaults("inspection");
  c.head_task.peg = "cuboid";
  c.start.sampled = true;   // another start on the axis and another roll
  c.start.seed = 3;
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
  EpisodeConfig c = ScenarioDefaults("peg_in_hole");
  c.head_task.peg = "sphere";
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = ScenarioDefaults("peg_in_hole");
  c.head_task.servo.name = "newton";
  try {
    c.Validate();
    FAIL() << "an unknown law passed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("newton"), std::string::npos);
  }
  c = ScenarioDefaults("optical_axis");
  c.perception = "ideal";
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  EXPECT_THROW(ScenarioDefaults("juggling"), std::invalid_argument);
}

}  // namespace
}  // namespace servobench
