#include "datnav/env/environment.h"

#include <gtest/gtest.h>

#include "hand_room.h"

namespace datnav {
namespace {

AgentPose at(int ix, int iz, int rotation, int horizon = 0) {
  AgentPose p;
  p.ix = ix;
  p.iz = iz;
  p.rotation = rotation;
  p.horizon = horizon;
  return p;
}

TEST(RelativePose, WorkedOutByHand) {
  const ProtocolConfig c;
  // Start facing +x (yaw 90); moving 2 cells along +x is 0.5 m straight ahead.
  RelativePose r = relative_pose(at(0, 0, 90), at(2, 0, 90, 30), c);
  EXPECT_NEAR(r.z, 0.5f, 1e-6f);
  EXPECT_NEAR(r.x, 0.0f, 1e-6f);
  EXPECT_EQ(r.rotation, 0);
  EXPECT_EQ(r.horizon, 30);
  // Start facing +z: one cell along +x is 0.25 m to the left (yaw grows to the left).
  r = relative_pose(at(0, 0, 0), at(1, 0, 315), c);
  EXPECT_NEAR(r.x, 0.25f, 1e-6f);
  EXPECT_NEAR(r.z, 0.0f, 1e-6f);
  EXPECT_EQ(r.rotation, 315);
}

class EnvironmentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok());
    EnvironmentConfig config;
    config.render = false;  // truth and motion only; rendering has its own tests
    auto env = Environment::create(std::move(world).value(), config);
    ASSERT_TRUE(env.ok()) << env.error().message;
    env_.emplace(std::move(env).value());
  }
  std::optional<Environment> env_;
};

TEST_F(EnvironmentTest, TruthFollowsTheHandRoom) {
  // Bowl (target index 2) from (2.0, 1.25) facing -z: not visible; turning round makes it visible.
  AgentPose start = at(8, 5, 180);
  const Observation& o = env_->reset(start, *target_category_index("Bowl"), 1);
  EXPECT_EQ(o.target_name, "Bowl");
  EXPECT_EQ(o.rgb, nullptr);
  EXPECT_FALSE(env_->truth().target_visible);
  for (int i = 0; i < 4; ++i) env_->step(Action::RotateLeft);
  EXPECT_EQ(env_->pose().rotation, 0);
  EXPECT_TRUE(env_->truth().target_visible);
  EXPECT_EQ(env_->step(Action::MoveAhead).step, 5);
  EXPECT_TRUE(env_->truth().success_action);
  // Into the box: blocked, reported as a collision and a failed action.
  const Observation& blocked = env_->step(Action::MoveAhead);
  EXPECT_FALSE(blocked.last_action_success);
  EXPECT_TRUE(env_->truth().collided);
  // One cell along +z is 0.25 m behind the start, which faced -z; heading turned by 180.
  EXPECT_NEAR(blocked.pose.z, -0.25f, 1e-6f);
  EXPECT_NEAR(blocked.pose.x, 0.0f, 1e-6f);
  EXPECT_EQ(blocked.pose.rotation, 180);
  env_->step(Action::Done);
  EXPECT_TRUE(env_->truth().done);
  // Goal states are cached per category and agree with the oracle.
  const auto& goal = env_->goal_states("Bowl");
  EXPECT_EQ(&goal, &env_->goal_states("Bowl"));
  EXPECT_EQ(goal[env_->state()], 1);
}

}  // namespace
}  // namespace datnav
