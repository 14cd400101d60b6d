#include "datnav/env/environment.h"

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "datnav/base/random.h"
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

// The poses and truths of a fixed walk (random actions, a reset every 60
// steps), one line per step.
std::vector<std::string> walk(EnvironmentInterface& env, std::uint64_t seed, int steps) {
  std::vector<std::string> lines;
  const int bowl = *target_category_index("Bowl");
  std::uint64_t k = seed;
  for (int i = 0; i < steps; ++i) {
    if (i % 60 == 0) {
      k = splitmix64(k);
      env.reset(env.state_pose(static_cast<int>(k % std::uint64_t(env.state_count()))), bowl, k);
    }
    k = splitmix64(k);
    env.step(static_cast<Action>(k % 5));
    const AgentPose& p = env.pose();
    const StepTruth& t = env.truth();
    lines.push_back(std::to_string(p.ix) + "," + std::to_string(p.iz) + "," +
                    std::to_string(p.rotation) + "," + std::to_string(p.horizon) + " " +
                    std::to_string(t.collided) + std::to_string(t.success_action) +
                    std::to_string(t.target_visible) + std::to_string(t.done));
  }
  return lines;
}

// Two environments on one World, stepped from two threads at once, walk as an
// environment on a World of its own does: the shared model's collision and
// visibility queries do not interfere.
TEST(Environment, EnvironmentsSharingAWorldAcrossThreadsWalkAsSeparateOnes) {
  EnvironmentConfig config;
  config.render = false;
  auto own_world = make_world(testing::make_hand_room());
  ASSERT_TRUE(own_world.ok());
  auto alone =
      open_live_environment(std::shared_ptr<const World>(std::move(own_world).value()), config);
  ASSERT_TRUE(alone.ok()) << alone.error().message;
  constexpr int kSteps = 3000;
  const auto expected_a = walk(**alone, 11, kSteps);
  const auto expected_b = walk(**alone, 12, kSteps);
  ASSERT_NE(expected_a, expected_b);

  auto made = make_world(testing::make_hand_room());
  ASSERT_TRUE(made.ok());
  const std::shared_ptr<const World> world = std::move(made).value();
  auto a = open_live_environment(world, config);
  auto b = open_live_environment(world, config);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(world.use_count(), 3);
  std::vector<std::string> got_a, got_b;
  std::thread ta([&] { got_a = walk(**a, 11, kSteps); });
  std::thread tb([&] { got_b = walk(**b, 12, kSteps); });
  ta.join();
  tb.join();
  EXPECT_EQ(got_a, expected_a);
  EXPECT_EQ(got_b, expected_b);
}

}  // namespace
}  // namespace datnav
