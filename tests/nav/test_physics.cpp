#include "datnav/nav/physics.h"

#include <gtest/gtest.h>

#include "hand_room.h"

namespace datnav {
namespace {

class Physics : public ::testing::Test {
 protected:
  Scene scene_ = testing::make_hand_room();
  AgentBody body_;
};

TEST_F(Physics, CapsuleFitsWhereTheHandRoomSaysSo) {
  auto world = PhysicsWorld::build(scene_, body_);
  ASSERT_TRUE(world.ok()) << world.error().message;
  EXPECT_TRUE(world->capsule_fits({1.0f, 0, 1.0f}));
  EXPECT_TRUE(world->capsule_fits({0.25f, 0, 0.25f}));  // 0.25 m from two walls
  EXPECT_FALSE(world->capsule_fits({0.15f, 0, 1.0f}));  // 0.15 m from the west wall
  EXPECT_FALSE(world->capsule_fits({2.0f, 0, 2.0f}));   // inside the box
  EXPECT_FALSE(world->capsule_fits({1.6f, 0, 2.0f}));   // 0.15 m from the box
  EXPECT_TRUE(world->capsule_fits({1.5f, 0, 2.0f}));    // 0.25 m from the box
  EXPECT_FALSE(world->capsule_fits({2.0f, 0, 2.6f}));   // 0.1 m from the can
  EXPECT_TRUE(world->capsule_fits({2.0f, 0, 2.75f}));   // 0.25 m from the can
}

TEST_F(Physics, SweepsAndRays) {
  auto world = PhysicsWorld::build(scene_, body_);
  ASSERT_TRUE(world.ok());
  EXPECT_TRUE(world->capsule_sweep_free({1.0f, 0, 1.0f}, {1.0f, 0, 1.25f}));
  EXPECT_FALSE(world->capsule_sweep_free({2.0f, 0, 1.25f}, {2.0f, 0, 1.75f}));  // into the box
  EXPECT_FALSE(world->capsule_sweep_free({0.25f, 0, 1.0f}, {0.0f, 0, 1.0f}));   // into the wall
  // Straight down onto the floor: y = 0, normal +y, architecture (-1).
  auto floor = world->ray_cast({1, 1, 1}, {1, -1, 1});
  ASSERT_TRUE(floor.has_value());
  EXPECT_NEAR(floor->point.y(), 0.0f, 1e-5f);
  EXPECT_NEAR(floor->normal.y(), 1.0f, 1e-5f);
  EXPECT_EQ(floor->object, -1);
  // Onto the bowl on top of the box: the bowl (object 1) at y = 1.1.
  auto bowl = world->ray_cast({2, 2, 2}, {2, -1, 2});
  ASSERT_TRUE(bowl.has_value());
  EXPECT_EQ(bowl->object, 1);
  EXPECT_NEAR(bowl->point.y(), 1.1f, 0.005f);  // hull margin is 2 mm
  // All hits along the same ray: bowl top, then box top, then floor ...
  auto all = world->ray_cast_all({2, 2, 2}, {2, -1, 2});
  ASSERT_GE(all.size(), 3u);
  EXPECT_EQ(all[0].object, 1);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_GE(all[i].fraction, all[i - 1].fraction);
  EXPECT_FALSE(world->ray_cast({1, 1, 1}, {1, 0.5f, 1}).has_value());
  EXPECT_TRUE(world->bounds().isApprox(scene_.bounds, 1e-5f));
}

TEST_F(Physics, DynamicObjectsSettleWithoutPenetration) {
  // Lift the bowl 0.05 m above the box and let it fall.
  scene_.objects[1].transform = Eigen::Translation3f(0, 0.05f, 0);
  scene_.compute_bounds();
  auto world = PhysicsWorld::build(scene_, body_);
  ASSERT_TRUE(world.ok());
  world->simulate(2.0f);
  const Eigen::Affine3f t = world->object_transform(1);
  // The bowl model spans y 1.0..1.1 in its own frame; resting on the box top (y = 1) means no
  // offset.
  EXPECT_NEAR(t.translation().y(), 0.0f, 0.01f);
  // Still on the box: its centre within 0.15 m (box half-width 0.25 - bowl half-width 0.1).
  EXPECT_LT(std::abs(t.translation().x()), 0.15f);
  EXPECT_LT(std::abs(t.translation().z()), 0.15f);
  EXPECT_LT(world->max_dynamic_speed(), 0.01f);
  EXPECT_EQ(world->count_penetrations(0.005f), 0);
  // Static objects never move.
  EXPECT_TRUE(world->object_transform(0).isApprox(scene_.objects[0].transform));
}

TEST_F(Physics, DegenerateGeometryIsAnError) {
  Scene scene;
  scene.source = "flat.json";
  MeshPart part;
  part.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};  // collinear: zero area
  part.normals.assign(3, Eigen::Vector3f::UnitY());
  part.indices = {0, 1, 2};
  Model model;
  model.parts.push_back(part);
  scene.models.push_back(model);
  scene.architecture.push_back({0, Eigen::Affine3f::Identity()});
  auto world = PhysicsWorld::build(scene, body_);
  ASSERT_FALSE(world.ok());
  EXPECT_NE(world.error().message.find("flat.json"), std::string::npos);
}

}  // namespace
}  // namespace datnav
