#include "datnav/env/planning.h"

#include <gtest/gtest.h>

#include <optional>

#include "datnav/nav/world.h"
#include "hand_room.h"

namespace datnav {
namespace {

class PlanningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok());
    EnvironmentConfig config;
    config.render = false;
    auto env = Environment::create(std::move(world).value(), config);
    ASSERT_TRUE(env.ok()) << env.error().message;
    env_.emplace(std::move(env).value());
  }
  std::optional<Environment> env_;
};

// The rule checked state by state from its definition: Done exactly at the
// goal, else an action one closer with no earlier action (kAllActions order)
// one closer; the whole path reaches the goal in distance actions.
TEST_F(PlanningTest, EveryStateGetsTheFirstActionOneCloser) {
  for (const char* category : {"Bowl", "GarbageCan", "Shelf"}) {
    const auto& goal = env_->goal_states(category);
    const std::vector<int> d = distances_to_goal(*env_, goal);
    int reachable = 0, unreachable = 0;
    for (int s = 0; s < env_->state_count(); ++s) {
      const auto a = shortest_path_action(*env_, d, s);
      const auto path = shortest_path_actions(*env_, d, s);
      if (d[s] < 0) {
        EXPECT_FALSE(a) << category << " " << s;
        EXPECT_TRUE(path.empty());
        ++unreachable;
        continue;
      }
      ++reachable;
      ASSERT_TRUE(a) << category << " " << s;
      if (d[s] == 0) {
        EXPECT_TRUE(goal[s]);
        EXPECT_EQ(*a, Action::Done);
      } else {
        EXPECT_NE(*a, Action::Done);
        EXPECT_EQ(d[env_->next_state(s, *a)], d[s] - 1) << category << " " << s;
        for (Action earlier : kAllActions) {
          if (earlier == *a) break;
          if (earlier == Action::Done) continue;
          EXPECT_NE(d[env_->next_state(s, earlier)], d[s] - 1) << category << " " << s;
        }
      }
      // The path: d[s] moves, then Done, ending on a goal state.
      ASSERT_EQ(path.size(), std::size_t(d[s]) + 1) << category << " " << s;
      EXPECT_EQ(path.front(), *a);
      EXPECT_EQ(path.back(), Action::Done);
      int at = s;
      for (std::size_t k = 0; k + 1 < path.size(); ++k) at = env_->next_state(at, path[k]);
      EXPECT_TRUE(goal[at]) << category << " " << s;
    }
    EXPECT_GT(reachable, 0) << category;
    (void)unreachable;
  }
}

TEST_F(PlanningTest, AGoalNobodyCanReachAndStatesOutOfRange) {
  const std::vector<std::uint8_t> none(env_->state_count(), 0);
  const std::vector<int> d = distances_to_goal(*env_, none);
  for (int s = 0; s < env_->state_count(); ++s) EXPECT_EQ(d[s], -1);
  EXPECT_FALSE(shortest_path_action(*env_, d, 0));
  EXPECT_TRUE(shortest_path_actions(*env_, d, 0).empty());
  const std::vector<int> some = distances_to_goal(*env_, env_->goal_states("Bowl"));
  EXPECT_FALSE(shortest_path_action(*env_, some, -1));
  EXPECT_FALSE(shortest_path_action(*env_, some, env_->state_count()));
}

// A goal of one state, worked by hand: from the state just behind it along
// the facing direction, one MoveAhead; turned round, two turns first.
TEST_F(PlanningTest, OneGoalStateWorkedByHand) {
  AgentPose goal_pose;
  goal_pose.ix = 8;
  goal_pose.iz = 5;
  goal_pose.rotation = 180;
  const int goal_state = env_->state_index(goal_pose);
  ASSERT_GE(goal_state, 0);
  std::vector<std::uint8_t> goal(env_->state_count(), 0);
  goal[goal_state] = 1;
  const std::vector<int> d = distances_to_goal(*env_, goal);
  AgentPose behind = goal_pose;
  behind.iz = 6;  // facing -z (180): one cell ahead is iz 5
  const int s = env_->state_index(behind);
  ASSERT_GE(s, 0);
  EXPECT_EQ(d[s], 1);
  EXPECT_EQ(shortest_path_actions(*env_, d, s),
            (std::vector<Action>{Action::MoveAhead, Action::Done}));
  EXPECT_EQ(shortest_path_action(*env_, d, goal_state), Action::Done);
}

}  // namespace
}  // namespace datnav
