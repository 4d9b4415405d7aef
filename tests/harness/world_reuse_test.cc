// World::Compiled: a scene's model compiled once per process; each world given out has the
// pristine model and fresh data, whatever the last episode changed in its own.

#include <mujoco/mujoco.h>

#include <gtest/gtest.h>

#include "harness/errors.h"
#include "harness/scenes.h"
#include "harness/world.h"

namespace servobench {
namespace {

TEST(WorldReuseTest, AWorldTakenBackHasThePristineModelAndFreshData) {
  const std::string path = ModelPath(FindScene("poster_free_camera"));
  const std::unique_ptr<World> fresh = World::Load(path);
  const int poster = fresh->GeomId("poster");
  const World* first_address = nullptr;
  long serial = 0;
  {
    const std::shared_ptr<World> world = World::Compiled(path);
    first_address = world.get();
    serial = world->serial();
    // what an episode may change: a geom's placement, the lights, the time
    world->SetGeomPlacement(poster, world->GeomLocalPosition(poster) + Eigen::Vector3d(0.1, 0, 0),
                            2 * world->GeomSize(poster));
    world->ScaleLighting(0.25);
    world->Step(30);
    ASSERT_NE(world->GeomSize(poster), fresh->GeomSize(poster));
    ASSERT_GT(world->time(), 0);
  }
  const std::shared_ptr<World> again = World::Compiled(path);
  EXPECT_EQ(again.get(), first_address);   // the idle one, taken back
  EXPECT_EQ(again->serial(), serial);      // the renderer keeps its GL resources for it
  EXPECT_EQ(again->GeomSize(poster), fresh->GeomSize(poster));
  EXPECT_EQ(again->GeomLocalPosition(poster), fresh->GeomLocalPosition(poster));
  EXPECT_EQ(again->time(), 0);
  const mjModel* a = again->model();
  const mjModel* b = fresh->model();
  for (int i = 0; i < 3 * a->nlight; ++i) EXPECT_EQ(a->light_diffuse[i], b->light_diffuse[i]) << i;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a->vis.headlight.diffuse[i], b->vis.headlight.diffuse[i]);
  for (int i = 0; i < a->nq; ++i) EXPECT_EQ(again->data()->qpos[i], fresh->data()->qpos[i]) << i;
  // one held, a second is another world (two episodes at once in one process)
  const std::shared_ptr<World> second = World::Compiled(path);
  EXPECT_NE(second.get(), again.get());
  EXPECT_NE(second->serial(), again->serial());
  EXPECT_EQ(second->GeomSize(poster), fresh->GeomSize(poster));
}

TEST(WorldReuseTest, AMissingModelIsRefusedEveryTime) {
  for (int i = 0; i < 2; ++i) EXPECT_THROW(World::Compiled("/nonexistent/scene.xml"), EnvironmentError);
}

}  // namespace
}  // namespace servobench
