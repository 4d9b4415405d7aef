// Every model compiles, starts in its home keyframe, and survives 1 s of random in-range
// controls without a single MuJoCo warning.

#include <mujoco/mujoco.h>

#include <random>

#include <gtest/gtest.h>

#include "harness/scenes.h"
#include "harness/world.h"
#include "tests/test_util.h"

namespace servobench {
namespace {

using testing::ModelsDir;
using testing::TestModelsDir;

class EveryModelTest : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryModelTest, StepsOneSecondOfRandomControlsWithoutWarnings) {
  std::unique_ptr<World> world = World::Load(GetParam());
  EXPECT_EQ(world->load_warning(), "");
  world->ResetToKeyframe("home");
  const mjModel* m = world->model();
  mjData* d = world->mutable_data();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(0, 1);
  const int steps_per_draw = static_cast<int>(0.05 / m->opt.timestep);
  const int steps = static_cast<int>(1.0 / m->opt.timestep);
  for (int i = 0; i < steps; i += steps_per_draw) {
    for (int a = 0; a < m->nu; ++a) {
      const double lo = m->actuator_ctrlrange[2 * a], hi = m->actuator_ctrlrange[2 * a + 1];
      ASSERT_TRUE(m->actuator_ctrllimited[a]) << mj_id2name(m, mjOBJ_ACTUATOR, a);
      d->ctrl[a] = lo + (hi - lo) * unit(rng);
    }
    world->Step(steps_per_draw);
    ASSERT_TRUE(world->Warnings().empty())
        << "at t = " << world->time() << ": " << world->Warnings().front();
  }
  for (int i = 0; i < m->nq; ++i) ASSERT_TRUE(std::isfinite(d->qpos[i]));
}

std::vector<std::string> AllModels() {
  std::vector<std::string> paths = {ModelsDir() + "/pa10/pa10.xml",
                                    ModelsDir() + "/pa10/gripper/pa10_gripper.xml",
                                    TestModelsDir() + "/markers_eye_in_hand/scene.xml",
                                    TestModelsDir() + "/markers_head/scene.xml"};
  for (const SceneInfo& scene : Scenes()) paths.push_back(ModelPath(scene));
  return paths;
}

INSTANTIATE_TEST_SUITE_P(Models, EveryModelTest, ::testing::ValuesIn(AllModels()),
                         [](const auto& info) {
                           std::string name = info.param.substr(info.param.rfind("models/") + 7);
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

// the arm's numbers as the issue states them: standard-DH lengths along the straight arm,
// link masses, joint ranges and speed limits
TEST(Pa10ModelTest, KinematicLengthsMassesAndLimits) {
  std::unique_ptr<World> world = World::Load(ModelsDir() + "/pa10/pa10.xml");
  const mjModel* m = world->model();
  mjData* d = world->mutable_data();
  mj_resetData(m, d);
  mj_forward(m, d);
  const auto joint_height = [&](const char* name) {
    return d->xanchor[3 * mj_name2id(m, mjOBJ_JOINT, name) + 2];
  };
  EXPECT_NEAR(joint_height("S2"), 0.317, 1e-9);
  EXPECT_NEAR(joint_height("E1") - joint_height("S2"), 0.450, 1e-9);
  EXPECT_NEAR(joint_height("W1") - joint_height("E1"), 0.480, 1e-9);
  EXPECT_NEAR(world->SitePose(world->SiteId("flange")).translation().z() - joint_height("W1"),
              0.070, 1e-9);

  const char* links[] = {"link1", "link2", "link3", "link4", "link5", "link6", "link7"};
  const double masses[] = {9.78, 8.41, 3.52, 4.31, 3.45, 1.46, 0.24};
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(m->body_mass[world->BodyId(links[i])], masses[i], 1e-9) << links[i];
  }
  const char* joints[] = {"S1", "S2", "S3", "E1", "E2", "W1", "W2"};
  const double range_deg[] = {177, 94, 174, 137, 255, 165, 255};
  const double speed[] = {1, 1, 2, 2, 2, 2 * M_PI, 2 * M_PI};
  const char* axes = "zyzyzyz";
  for (int i = 0; i < 7; ++i) {
    const int j = world->JointId(joints[i]);
    EXPECT_NEAR(m->jnt_range[2 * j + 1], range_deg[i] * M_PI / 180, 1e-4) << joints[i];
    EXPECT_NEAR(m->jnt_range[2 * j], -range_deg[i] * M_PI / 180, 1e-4) << joints[i];
    EXPECT_EQ(m->jnt_axis[3 * j + (axes[i] - 'x')], 1.0) << joints[i];
    const int a = world->ActuatorId(joints[i]);
    EXPECT_NEAR(m->actuator_ctrlrange[2 * a + 1], speed[i], 1e-4) << joints[i];
  }
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.002);
}

TEST(WorldTest, MissingOrBrokenModelNamesTheProblem) {
  try {
    World::Load("/nonexistent/model.xml");
    FAIL() << "no exception";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.xml"), std::string::npos);
  }
  const std::string broken = ::testing::TempDir() + "/broken.xml";
  FILE* f = std::fopen(broken.c_str(), "w");
  std::fputs("<mujoco><worldbody><geom type='sphere'/></worldbody>", f);  // unclosed
  std::fclose(f);
  try {
    World::Load(broken);
    FAIL() << "no exception";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("broken.xml"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(WorldTest, UnknownNamesListTheKnownOnes) {
  std::unique_ptr<World> world = World::Load(ModelsDir() + "/pa10/pa10.xml");
  try {
    world->JointId("S9");
    FAIL() << "no exception";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("S1, S2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace servobench
